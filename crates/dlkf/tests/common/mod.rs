//! Shared helpers of the core's integration tests: synthetic sensor readings from a known
//! orientation (no simulator dependency, so the core tests stand alone).
#![allow(dead_code)]

use dlkf::{EulerAngles, Quaternion};

/// Local gravity used by the tests, m/s².
pub const G: f64 = 9.80665;
/// The test field in NED, µT: 45° dip, no declination, 50 µT.
pub const FIELD_NED: [f64; 3] = [35.355_339_059_327_38, 0.0, 35.355_339_059_327_38];

/// The accelerometer reading (specific force, m/s²) of a sensor at rest with orientation `q`
/// (body → NED): `f = C_n^b (0 − g^n) = −C_n^b [0, 0, g]`.
pub fn accel_at_rest(q: &Quaternion<f64>) -> [f64; 3] {
    let g = q.conjugate().rotate([0.0, 0.0, G]);
    [-g[0], -g[1], -g[2]]
}

/// The magnetometer reading (µT) of a sensor with orientation `q` in [`FIELD_NED`].
pub fn mag_reading(q: &Quaternion<f64>) -> [f64; 3] {
    q.conjugate().rotate(FIELD_NED)
}

/// The orientation of ZYX angles given in degrees.
pub fn q_deg(roll: f64, pitch: f64, yaw: f64) -> Quaternion<f64> {
    Quaternion::from_euler(EulerAngles::from_degrees(roll, pitch, yaw))
}

/// Wraps an angle difference to (−180°, 180°], degrees.
pub fn wrap_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r > 180.0 {
        r - 360.0
    } else {
        r
    }
}

/// Seeded Gaussian noise for the tests (ChaCha8, so results are reproducible).
pub struct Rng(rand_chacha::ChaCha8Rng);

impl Rng {
    pub fn new(seed: u64) -> Self {
        use rand::SeedableRng;
        Self(rand_chacha::ChaCha8Rng::seed_from_u64(seed))
    }
    /// A standard normal value.
    pub fn gauss(&mut self) -> f64 {
        use rand::RngExt;
        self.0.sample(rand_distr::StandardNormal)
    }
    /// A uniform value in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        use rand::RngExt;
        self.0.random::<f64>()
    }
    pub fn gauss3(&mut self, sigma: f64) -> [f64; 3] {
        [
            self.gauss() * sigma,
            self.gauss() * sigma,
            self.gauss() * sigma,
        ]
    }
}

pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
