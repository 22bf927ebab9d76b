//! The update API shared by Method A ([`crate::Dlkf`]) and Method B ([`crate::Zhu`]).

use crate::{Estimate, Real, Report, UpdateReport, Vec3};

/// An orientation filter fed with separate gyro, accelerometer and magnetometer samples, so
/// sensors at different rates and non-uniform sampling work.
pub trait OrientationFilter<T: Real> {
    /// Propagates the estimate with one gyro sample `gyro` (rad/s, body axes), the mean rate
    /// over the interval of length `dt` (s, > 0) that ends now (Eq 11).
    ///
    /// After a gap in the data (dropped samples, a garbled timestamp), one reading cannot tell
    /// how the sensor turned: a `dt` above [`crate::Settings::max_time_step`] (1.5 s in
    /// `Settings::default()`; Method B takes its `base`'s, off in its default `paper()`) is
    /// rejected as [`crate::Rejection::TimeGap`], and the estimate starts again from the next
    /// measurements. With that setting off (the paper), every positive finite `dt` is taken as
    /// it is: the estimate is turned by this one reading over the whole gap, and the
    /// uncertainties do not know that the motion in between was not measured.
    fn update_gyro(&mut self, gyro: Vec3<T>, dt: T) -> Report<T>;

    /// Corrects the gravity estimate with one accelerometer sample: the specific force as the
    /// sensor reports it, m/s², body axes (about `+g` on the axis pointing up at rest).
    /// The first valid sample whose magnitude lies within `g/2` of `g` initialises the filter
    /// ([`crate::Settings::gravity`]).
    fn update_accel(&mut self, accel: Vec3<T>) -> Report<T>;

    /// Corrects the field (heading) estimate with one magnetometer sample, body axes, in the
    /// units of the magnetometer settings. Never changes roll or pitch in Method A.
    fn update_mag(&mut self, mag: Vec3<T>) -> Report<T>;

    /// One full step: gyro propagation over `dt`, then the accelerometer and, when given, the
    /// magnetometer update.
    fn update(
        &mut self,
        gyro: Vec3<T>,
        accel: Vec3<T>,
        mag: Option<Vec3<T>>,
        dt: T,
    ) -> UpdateReport<T> {
        let gyro = self.update_gyro(gyro, dt);
        sequential_measurements(self, gyro, accel, mag)
    }

    /// The current outputs, or `None` before the first valid accelerometer sample.
    fn estimate(&self) -> Option<Estimate<T>>;

    /// Switches the magnetic (heading) stage on or off at run time. Switched off, its state is
    /// discarded and heading is not reported; switched on again, the next magnetometer sample
    /// re-initialises it. Roll and pitch are not affected in Method A.
    fn set_magnetic_stage(&mut self, enabled: bool);
}

/// The accelerometer and then (when given) the magnetometer update after a gyro step whose report
/// is `gyro`: the body of [`OrientationFilter::update`], shared with filters that override it.
#[inline(always)]
pub(crate) fn sequential_measurements<T: Real, F: OrientationFilter<T> + ?Sized>(
    filter: &mut F,
    gyro: Report<T>,
    accel: Vec3<T>,
    mag: Option<Vec3<T>>,
) -> UpdateReport<T> {
    UpdateReport {
        gyro,
        accel: filter.update_accel(accel),
        mag: mag.map(|m| filter.update_mag(m)),
    }
}
