//! The peer filters dlkf is compared with, each behind one `step` closure: one sample in, its
//! orientation quaternion (w first) out. They are the published Rust crates, used as their
//! documentation shows, with their default parameters: VQF (`vqf-rs`, a port of VQF 2's C++
//! with its motion bias estimation; f64 only, since its f32 build is a crate feature), Madgwick
//! and Mahony (`ahrs`, nalgebra-generic), and x-io's Fusion (`imu-fusion`, f32 only, with its
//! gyroscope offset correction). dlkf's `update` bench times them on its record in the same run
//! (the ratios of the README's speed table); `crates/dlkf/tests/peers.rs` checks that each one
//! tracks that record, and `crates/dlkf-io/tests/broad_accuracy.rs` scores them on BROAD.
//!
//! All four take z-up body axes (FLU: the accelerometer reads +9.81 m/s² on z when level), as
//! BROAD's recordings are; [`to_flu`] turns dlkf's FRD record over (x, −y, −z).

use ahrs::Ahrs;
use core::ops::Neg;
use imu_fusion::{Fusion, FusionAhrsSettings, FusionVector};
use nalgebra_ahrs::{convert, RealField, UnitQuaternion, Vector3};
use vqf_rs::VQF;

/// One sample: (gyro rad/s, accelerometer m/s², magnetometer µT), body axes.
pub type Sample<T> = ([T; 3], [T; 3], [T; 3]);

/// The samples with their body axes turned from FRD to FLU or back (x, −y, −z).
pub fn to_flu<T: Copy + Neg<Output = T>>(data: &[Sample<T>]) -> Vec<Sample<T>> {
    let flu = |v: [T; 3]| [v[0], -v[1], -v[2]];
    data.iter()
        .map(|(g, a, m)| (flu(*g), flu(*a), flu(*m)))
        .collect()
}

/// VQF with its default parameters for samples `dt` seconds apart: 9D (`quat_9d`) or 6D
/// (`quat_6d`).
pub fn vqf(dt: f64, mag: bool) -> impl FnMut(&Sample<f64>) -> [f64; 4] {
    let mut f = VQF::new(dt, None, None, None);
    move |(g, a, m)| {
        f.update(*g, *a, mag.then_some(*m));
        let q = if mag { f.quat_9d() } else { f.quat_6d() };
        [q.0, q.1, q.2, q.3]
    }
}

fn vector<T: AhrsReal>(v: &[T; 3]) -> Vector3<T> {
    Vector3::new(v[0], v[1], v[2])
}

/// The scalars the `ahrs` crate's filters take (its own nalgebra's `RealField`).
pub trait AhrsReal: RealField + Copy {}
impl<T: RealField + Copy> AhrsReal for T {}

/// One `ahrs` filter step (9D when `mag`), then its quaternion (`quat`). A sample the filter
/// refuses (a zero vector) leaves its quaternion as it was.
fn ahrs_step<T: AhrsReal, F: Ahrs<T>>(
    f: &mut F,
    (g, a, m): &Sample<T>,
    mag: bool,
    quat: fn(&F) -> UnitQuaternion<T>,
) -> [T; 4] {
    // the result is the new quaternion or the reason of a refusal, which changes nothing
    let _ = if mag {
        f.update(&vector(g), &vector(a), &vector(m)).map(|_| ())
    } else {
        f.update_imu(&vector(g), &vector(a)).map(|_| ())
    };
    let q = quat(f);
    [q.w, q.i, q.j, q.k]
}

/// Madgwick's filter with the `ahrs` crate's default gain (β = 0.1), for samples `dt` seconds
/// apart.
pub fn madgwick<T: AhrsReal>(dt: f64, mag: bool) -> impl FnMut(&Sample<T>) -> [T; 4] {
    let mut f = ahrs::Madgwick::new(convert(dt), convert(0.1));
    move |s| ahrs_step(&mut f, s, mag, |f| f.quat)
}

/// Mahony's filter with the `ahrs` crate's default gains (kp = 0.5, ki = 0), for samples `dt`
/// seconds apart.
pub fn mahony<T: AhrsReal>(dt: f64, mag: bool) -> impl FnMut(&Sample<T>) -> [T; 4] {
    let mut f = ahrs::Mahony::new(convert(dt), convert(0.5), T::zero());
    move |s| ahrs_step(&mut f, s, mag, |f| f.quat)
}

/// A sample in Fusion's units: (gyro °/s, accelerometer in g, magnetometer).
pub type FusionSample = (FusionVector, FusionVector, FusionVector);

/// An FLU sample in Fusion's units.
pub fn fusion_sample((g, a, m): &Sample<f32>) -> FusionSample {
    let v = |x: [f32; 3], scale: f32| FusionVector::new(x[0] * scale, x[1] * scale, x[2] * scale);
    (
        v(*g, 180.0 / core::f32::consts::PI),
        v(*a, 1.0 / 9.80665),
        v(*m, 1.0),
    )
}

/// FLU samples in Fusion's units (converted before any timing).
pub fn fusion_samples(flu: &[Sample<f32>]) -> Vec<FusionSample> {
    flu.iter().map(fusion_sample).collect()
}

/// x-io's Fusion (AHRS with its gyroscope offset correction) with its default settings, for
/// samples `dt` seconds apart (its offset correction takes the rate rounded to a whole Hz).
pub fn fusion(dt: f64, mag: bool) -> impl FnMut(&FusionSample) -> [f32; 4] {
    let mut f = Fusion::new((1.0 / dt).round() as u32, FusionAhrsSettings::new());
    let step = dt as f32;
    move |(g, a, m)| {
        if mag {
            f.update_by_duration_seconds(*g, *a, *m, step);
        } else {
            f.update_no_mag_by_duration_seconds(*g, *a, step);
        }
        let q = f.quaternion();
        [q.w, q.x, q.y, q.z]
    }
}
