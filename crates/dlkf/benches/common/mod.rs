//! The record and the loop shared by the update benches.

use dlkf::{OrientationFilter, Quaternion, Real};
use std::hint::black_box;

/// Samples in the record.
pub const N: usize = 10_000;

/// The record's sampling interval, s.
pub const DT: f64 = 0.01;

/// The Earth's field of the record in NED, µT.
pub const FIELD: [f64; 3] = [30.0, 0.0, 40.0];

/// One sample: (gyro rad/s, accelerometer m/s², magnetometer µT), body axes (the same tuple as
/// `dlkf_peers::Sample`; this file is also built without that crate, by scripts/ab.sh).
pub type Sample<T> = ([T; 3], [T; 3], [T; 3]);

/// A tumbling sensor at 100 Hz with small deterministic perturbations: (gyro, accel, mag).
pub fn record<T: Real>() -> Vec<Sample<T>> {
    tumble(FIELD)
        .into_iter()
        .map(|(_, sample)| sample)
        .collect()
}

/// [`record`] in the field `field` (NED, µT), with the true orientation (body FRD → NED) after
/// each sample.
pub fn tumble<T: Real>(field: [f64; 3]) -> Vec<(Quaternion<f64>, Sample<T>)> {
    let mut q = Quaternion::<f64>::identity();
    (0..N)
        .map(|k| {
            let t = k as f64 * DT;
            let w = [
                1.5 * (0.7 * t).sin(),
                1.0 * (0.4 * t).cos(),
                0.5 + 0.3 * (0.2 * t).sin(),
            ];
            let n = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            q = (q * Quaternion::from_axis_angle(w, n * DT)).normalized();
            let g = q.conjugate().rotate([0.0, 0.0, 9.80665]);
            let m = q.conjugate().rotate(field);
            let wiggle = 0.01 * ((k * 7919) % 13) as f64;
            let c = |v: [f64; 3], s: f64| [T::lit(v[0] + s), T::lit(v[1] - s), T::lit(v[2])];
            let sample = (
                c(w, 0.001 * wiggle),
                c([-g[0], -g[1], -g[2]], wiggle),
                c(m, 10.0 * wiggle),
            );
            (q, sample)
        })
        .collect()
}

/// Runs `filter` over `data` (with the magnetometer when `mag`), using every estimate.
pub fn run<T: Real, F: OrientationFilter<T> + ?Sized>(
    filter: &mut F,
    data: &[Sample<T>],
    mag: bool,
) -> T {
    let dt = T::lit(DT);
    let mut acc = T::zero();
    for (g, a, m) in data {
        filter.update(*g, *a, mag.then_some(*m), dt);
        if let Some(e) = filter.estimate() {
            // the whole quaternion is used, so none of it can be optimised away
            let q = black_box(e.best_quaternion());
            acc += q.w;
        }
    }
    acc
}
