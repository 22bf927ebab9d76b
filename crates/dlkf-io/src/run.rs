//! Feeding samples to a filter the way `dlkf filter` does, so every tool runs the filter alike.

use crate::ImuSample;
use dlkf::OrientationFilter;

/// Which measurements one [`step`] used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Used {
    /// The accelerometer sample initialised or corrected the gravity stage.
    pub accel: bool,
    /// The magnetometer sample initialised or corrected the magnetic stage.
    pub mag: bool,
}

/// One filter step for sample `s`. The first sample (no previous timestamp) only initialises the
/// filter (accelerometer, then magnetometer), since there is no time step before it; every later
/// sample is one full update with `dt = s.t − previous_t`.
pub fn step(
    filter: &mut dyn OrientationFilter<f64>,
    s: &ImuSample,
    previous_t: Option<f64>,
) -> Used {
    match previous_t {
        Some(p) => {
            let r = filter.update(s.gyro, s.accel, s.mag, s.t - p);
            Used {
                accel: r.accel.used(),
                mag: r.mag.is_some_and(|m| m.used()),
            }
        }
        None => {
            let accel = filter.update_accel(s.accel).used();
            let mag = s.mag.is_some_and(|m| filter.update_mag(m).used());
            Used { accel, mag }
        }
    }
}
