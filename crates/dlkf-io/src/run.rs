//! Feeding samples to a filter the way `dlkf filter` does, so every tool runs the filter alike.

use crate::ImuSample;
use dlkf::{OrientationFilter, Outcome, Rejection, Report};

/// Which measurements one [`step`] used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct Used {
    /// The accelerometer sample initialised or corrected the gravity stage.
    pub accel: bool,
    /// The magnetometer sample initialised or corrected the magnetic stage.
    pub mag: bool,
    /// Why the filter refused this row's gyro sample, when it did (a reading so large that its
    /// square overflows, a time step that is not positive after calibration…): the estimate was
    /// then not propagated over this row's time step. `None` when it was, and on rows before the
    /// filter is initialised, and at a gap ([`Self::gap`]).
    pub gyro_rejected: Option<Rejection>,
    /// This row's time step was longer than [`dlkf::Settings::max_time_step`]: the filter
    /// dropped its estimate there ([`Rejection::TimeGap`]) and started again from this row's
    /// accelerometer (and magnetometer) sample, when it had one.
    pub gap: bool,
    /// This row's accelerometer or magnetometer update failed numerically
    /// ([`Rejection::Numerical`]: it would have overflowed, or its innovation covariance could not
    /// be inverted). Never expected with real data and valid settings: a sign of values far out
    /// of range (a magnetometer reading of 1e150 units, say).
    pub numerical: bool,
    /// This row's accelerometer reading was above [`dlkf::Settings::accel_max_g`]: a glitch,
    /// skipped ([`Rejection::AccelerationRange`]).
    pub accel_glitch: bool,
    /// This row's magnetometer reading was more than [`dlkf::MagGate::glitch_ratio`] times the
    /// field, or less than the field divided by it: a glitch, skipped
    /// ([`Rejection::MagneticRange`]).
    pub mag_glitch: bool,
    /// This row's accelerometer reading, finite, was so large that its square overflows (beyond
    /// about 1e154): skipped ([`Rejection::NonFinite`]; a glitch too, whatever the limits).
    pub accel_too_large: bool,
    /// This row's magnetometer reading, finite, was so large that its square overflows: skipped
    /// ([`Rejection::NonFinite`]).
    pub mag_too_large: bool,
    /// This row's accelerometer or magnetometer sample lay so far from its stage's estimate that
    /// the stage started again from it ([`Outcome::Restarted`]): the sensor had turned over
    /// without the gyro reporting it. The orientation jumps at this row.
    pub restarted: bool,
}

/// Whether a measurement report is a numerical failure.
fn numerical(report: &Report<f64>) -> bool {
    report.outcome == Outcome::Rejected(Rejection::Numerical)
}

/// The reason of a gyro report's rejection, except "not initialised yet" (no data problem) and
/// a gap ([`Used::gap`]).
fn gyro_rejection(report: &Report<f64>) -> Option<Rejection> {
    match report.outcome {
        Outcome::Rejected(Rejection::NotInitialised | Rejection::TimeGap) => None,
        Outcome::Rejected(reason) => Some(reason),
        _ => None, // used: accepted, initialised or restarted
    }
}

/// One filter step for sample `s`. The first sample (no previous timestamp) only initialises the
/// filter (accelerometer, then magnetometer), since there is no time step before it; every later
/// sample is one full update with `dt = s.t − previous_t` (gyro, then the accelerometer and the
/// magnetometer when the row has them).
pub fn step(
    filter: &mut dyn OrientationFilter<f64>,
    s: &ImuSample,
    previous_t: Option<f64>,
) -> Used {
    let mag = |f: &mut dyn OrientationFilter<f64>| s.mag.map(|m| f.update_mag(m));
    let (gyro, accel, mag) = match (previous_t, s.accel) {
        (Some(p), Some(accel)) => {
            let r = filter.update(s.gyro, accel, s.mag, s.t - p);
            (Some(r.gyro), Some(r.accel), r.mag)
        }
        (Some(p), None) => {
            let gyro = filter.update_gyro(s.gyro, s.t - p);
            (Some(gyro), None, mag(filter))
        }
        (None, accel) => {
            let accel = accel.map(|a| filter.update_accel(a));
            (None, accel, mag(filter))
        }
    };
    Used {
        accel: accel.is_some_and(|r| r.used()),
        mag: mag.is_some_and(|r| r.used()),
        gyro_rejected: gyro.as_ref().and_then(gyro_rejection),
        gap: gyro.is_some_and(|r| r.outcome == Outcome::Rejected(Rejection::TimeGap)),
        numerical: accel.iter().chain(mag.iter()).any(numerical),
        accel_glitch: accel
            .is_some_and(|r| r.outcome == Outcome::Rejected(Rejection::AccelerationRange)),
        mag_glitch: mag.is_some_and(|r| r.outcome == Outcome::Rejected(Rejection::MagneticRange)),
        // the sample's values are finite (`ImuReader` skips the others): the square overflowed
        accel_too_large: accel
            .is_some_and(|r| r.outcome == Outcome::Rejected(Rejection::NonFinite)),
        mag_too_large: mag.is_some_and(|r| r.outcome == Outcome::Rejected(Rejection::NonFinite)),
        restarted: accel
            .iter()
            .chain(mag.iter())
            .any(|r| r.outcome == Outcome::Restarted),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlkf::{Dlkf, Settings};

    fn sample(t: f64, accel: Option<[f64; 3]>) -> ImuSample {
        ImuSample {
            t,
            gyro: [0.0, 0.0, 0.1],
            accel,
            mag: Some([20.0, 0.0, 40.0]),
        }
    }

    #[test]
    fn a_state_saved_before_the_far_side_timer_and_the_norm_gate_existed_still_loads() {
        let mut f = Dlkf::new(Settings::default()).unwrap();
        step(&mut f, &sample(0.0, Some([0.0, 0.0, -9.81])), None);
        step(&mut f, &sample(0.01, Some([0.0, 0.0, -9.81])), Some(0.0));
        let mut state = *f.state();
        let mut json = serde_json::to_value(state).unwrap();
        let gravity = json["gravity"].as_object_mut().unwrap();
        assert_eq!(gravity.remove("far_side_time"), Some(0.0.into()));
        for newer in ["lowpass_norm_deviation", "sustained_time", "rest_norm"] {
            assert!(gravity.remove(newer).is_some(), "{newer}");
        }
        let old: dlkf::State<f64> = serde_json::from_value(json).unwrap();
        let g = state.gravity.as_mut().unwrap();
        (g.lowpass_norm_deviation, g.sustained_time, g.rest_norm) = (0.0, 0.0, None);
        assert_eq!(old, state);
        assert!(f.set_state(&old).is_ok());
    }

    #[test]
    fn rows_without_accelerometer_propagate_and_use_the_magnetometer() {
        let mut f = Dlkf::new(Settings::paper()).unwrap();
        assert_eq!(
            step(&mut f, &sample(0.0, Some([0.0, 0.0, -9.81])), None),
            Used {
                accel: true,
                mag: true,
                ..Used::default()
            }
        );
        let u = step(&mut f, &sample(0.01, None), Some(0.0));
        assert_eq!(
            u,
            Used {
                accel: false,
                mag: true,
                ..Used::default()
            }
        );
        // the gyro still propagated: 0.1 rad/s about z for 10 ms turns the field estimate
        let h = dlkf::OrientationFilter::estimate(&f)
            .unwrap()
            .heading()
            .unwrap();
        assert!(h.abs() > 1e-4 && h.abs() < 2e-3, "heading {h}");
        // a first row without accelerometer initialises nothing
        let mut g = Dlkf::new(Settings::paper()).unwrap();
        assert_eq!(step(&mut g, &sample(0.0, None), None), Used::default());
    }

    /// A step beyond `max_time_step` is a gap, not a rejected gyro sample: the row's
    /// accelerometer and magnetometer samples initialise the filter again.
    #[test]
    fn a_gap_is_flagged_and_its_row_starts_the_filter_again() {
        let mut f = Dlkf::new(Settings::default()).unwrap();
        step(&mut f, &sample(0.0, Some([0.0, 0.0, -9.81])), None);
        let gap = Used {
            accel: true,
            mag: true,
            gap: true,
            ..Used::default()
        };
        assert_eq!(
            step(&mut f, &sample(5.0, Some([0.0, 0.0, -9.81])), Some(0.0)),
            gap
        );
        let next = step(&mut f, &sample(5.01, Some([0.0, 0.0, -9.81])), Some(5.0));
        assert!(!next.gap && next.gyro_rejected.is_none() && next.accel);
    }

    #[test]
    fn numerical_failures_of_the_measurement_updates_are_flagged() {
        // a magnetometer reading 1e150 units: its variance grows to ≈ 1e291 in one gyro step,
        // and the innovation covariance's determinant overflows, however it is scaled (the first
        // sample only initialises, so it is used)
        let huge = |t: f64| ImuSample {
            mag: Some([1e150, 0.0, 0.0]),
            ..sample(t, Some([0.0, 0.0, -9.81]))
        };
        let mut f = Dlkf::new(Settings::paper()).unwrap();
        let first = step(&mut f, &huge(0.0), None);
        assert!(first.accel && first.mag && !first.numerical);
        let later = step(&mut f, &huge(0.01), Some(0.0));
        assert!(later.accel && !later.mag && later.numerical, "{later:?}");
        // sensible settings: never
        let mut g = Dlkf::new(Settings::paper()).unwrap();
        for k in 0..100 {
            let t = f64::from(k) * 0.01;
            let u = step(
                &mut g,
                &sample(t, Some([0.0, 0.0, -9.81])),
                (k > 0).then_some(t - 0.01),
            );
            assert!(u.accel && !u.numerical, "{k}: {u:?}");
        }
    }
}
