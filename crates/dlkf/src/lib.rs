#![no_std]
#![forbid(unsafe_code)]
// The core never panics on any input: no unwrap/expect/panic outside tests (the only ones in
// this crate are in rustdoc examples and #[cfg(test)] modules).
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::unreachable,
        clippy::todo,
        clippy::unimplemented
    )
)]
#![warn(missing_docs)]
//! # dlkf — the dual-linear Kalman filter for orientation from low-cost MEMS sensors
//!
//! An implementation of Zhang, Yu, Liu, Yuan and Liu, *A Dual-Linear Kalman Filter for
//! Real-Time Orientation Determination System Using Low-Cost MEMS Sensors*, Sensors 16(2):264,
//! 2016, with the corrections of the project's method notes (Q needs a `dt²` factor, Eq 9/12 need
//! the gravity vector `= −specific force`, Eq 12 needs `atan2`).
//!
//! Two independent 3-state linear Kalman filters share one gyro propagation
//! `Φ = exp(−[ω×]·dt)` (Eq 11):
//! - the **gravity stage** tracks the gravity vector `g^b` in body axes, corrected by the
//!   accelerometer: roll and pitch;
//! - the **magnetic stage** tracks the geomagnetic vector `m^b`, corrected by the magnetometer:
//!   heading. It can be switched off, and a magnetic disturbance can never tilt the attitude.
//!
//! Method B of the paper's Table 2 (Zhu et al. 2007, one 6-state filter on `[m^b; g^b]`) is
//! [`Zhu`], behind the same [`OrientationFilter`] API.
//!
//! ## Conventions
//! - Quaternions: Hamilton, `w` first, rotating **body** coordinates into **navigation**
//!   coordinates (`C_b^n`).
//! - Navigation frame: NED by default, ENU on request ([`NavigationFrame`]). The body frame is
//!   whatever right-handed frame the sensor axes form (FRD in the paper).
//! - Euler angles: ZYX, `C_b^n = Rz(yaw)·Ry(pitch)·Rx(roll)`, radians.
//! - Inputs: gyro rad/s; accelerometer = specific force as reported, m/s² (about `+g` on the
//!   axis that points up at rest); magnetometer in any unit, the magnetometer settings in the same.
//!
//! ## Example
//! ```
//! use dlkf::{Dlkf, OrientationFilter, Settings};
//! let mut filter = Dlkf::<f32>::new(Settings::default()).expect("valid settings");
//! let report = filter.update([0.0, 0.0, 0.1], [0.0, 0.0, -9.81], Some([20.0, 0.0, 40.0]), 0.01);
//! assert!(report.accel.used());
//! let estimate = filter.estimate().expect("initialised by the accelerometer sample");
//! println!("roll {} pitch {} heading {:?}", estimate.roll(), estimate.pitch(), estimate.heading());
//! ```
//!
//! The crate is `no_std`, allocation-free, has no `unsafe` code and never panics on any input:
//! a non-finite or degenerate sample is rejected with a [`Rejection`] and leaves the state as it was.

mod calibration;
mod dual;
mod estimate;
mod euler;
mod filter;
mod frame;
mod magnetic;
mod motion;
mod quaternion;
mod real;
mod report;
mod rest;
mod settings;
mod stage;
mod state;
mod turn;
mod vector;
mod zhu;

pub use calibration::{
    Calibration, CalibrationEntry, CalibrationError, CalibrationSection, ImuCalibration,
    ImuCalibrationError,
};
pub use dual::{
    Coefficients, Dlkf, StateError, FAR_SIDE_MAX_RATE, FAR_SIDE_RESTART_TIME, MAX_OPPOSITE_TIME,
};
pub use estimate::Estimate;
pub use euler::EulerAngles;
pub use filter::OrientationFilter;
pub use frame::NavigationFrame;
pub use magnetic::MAG_GLITCH_RUN_TIME;
pub use quaternion::Quaternion;
pub use real::Real;
pub use report::{Outcome, Rejection, Report, UpdateReport};
pub use rest::BIAS_REOPEN_TIME;
pub use settings::{
    AccelAdaptation, AccelConsistency, AccelInnovationGate, FieldReference, GyroSample,
    HeadingModel, LowpassNormGate, MagGate, MagneticModel, MotionBias, ProcessNoiseModel, RestBias,
    Settings, SettingsError, Startup, SteadyTurn, STANDARD_GRAVITY,
};
pub use stage::StageState;
pub use state::{
    BiasState, FieldCandidate, FieldState, GravityState, MagneticState, RestState, State, TurnState,
};
pub use vector::{Mat3, Vec3};
pub use zhu::{Zhu, ZhuSettings, ZhuTransition};

/// The README's Rust example, compiled and run with the crate's doctests (`cargo test --doc`),
/// so that the first code a user copies cannot drift from the API. `crates/dlkf/README.md` is a
/// link to the workspace's README, so that the packaged crate holds it too.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeExample;
