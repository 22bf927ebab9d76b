#![forbid(unsafe_code)]
#![warn(missing_docs)]
// `!(x > y)` is deliberate throughout: it is also true when x or y is NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
//! Estimating sensor calibrations for dlkf (method-notes §4).
//!
//! Every fit returns the core's model [`dlkf::Calibration`] (`u_corrected = M·(u − b)`) with
//! quality figures ([`FitQuality`]: norm spread before/after, coverage of the sphere of
//! directions, condition number), or a typed [`CalibError`] that says what motion to record.
//!
//! - [`fit_mag`]: Li & Griffiths ellipsoid fit (or a sphere fit) refined by Levenberg–Marquardt on
//!   the geometric residual, then the magnetometer-to-accelerometer alignment from the constant
//!   dip angle over static poses; gives the field magnitude and the dip.
//! - [`fit_accel`]: multi-pose static calibration against the local gravity magnitude.
//! - [`fit_gyro`]: bias and its uncertainty from automatically detected static segments.
//! - [`file`](mod@file): writing the calibration file ([`dlkf::ImuCalibration<f64>`] as TOML) and merging
//!   a fit into it.

mod accel;
mod error;
pub mod file;
mod fit;
mod gyro;
mod mag;
mod quality;
mod static_detect;

pub use accel::{fit_accel, AccelFit, AccelModel, AccelSettings};
pub use error::{CalibError, Sensor};
pub use gyro::{fit_gyro, GyroFit, GyroSettings};
pub use mag::{
    dip_sign, fit_mag, Alignment, DipSign, Hemisphere, MagFit, MagModel, MagSettings, EQUATOR_DIP,
    MAX_FIT_RESIDUAL, MAX_RELATIVE_RESIDUAL,
};
pub use quality::{
    check_saturation, coverage, face_coverage, find_outlier, FitQuality, NormSpread,
    COVERAGE_BANDS, COVERAGE_SECTORS, OUTLIER_RATIO,
};
pub use static_detect::{Segment, Spike, StaticDetector};

use dlkf::Vec3;

/// One row of a recording, raw sensor units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Time, s (strictly increasing).
    pub t: f64,
    /// Angular rate, rad/s.
    pub gyro: Vec3<f64>,
    /// Specific force, m/s² (+g on the axis pointing up at rest).
    pub accel: Vec3<f64>,
    /// Magnetic field, raw units (µT in the CLI); `None` when the row has no reading.
    pub mag: Option<Vec3<f64>>,
}
