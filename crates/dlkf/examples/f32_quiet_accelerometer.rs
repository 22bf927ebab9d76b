//! Quiet sensors in `f32` (the README's paragraph of that name): the gravity stage's covariance
//! has no process noise along the gravity vector, so that variance shrinks like `r/n` while the
//! rounding of `ΦPΦᵀ` random-walks it. Before the floor that each prediction now adds
//! (`dlkf::Real::COVARIANCE_FLOOR`), a state that `set_state` refuses showed up here within 26–1,700 s
//! for `accel_noise_std` ≤ 5e-3 m/s², and the paper preset's roll diverged for ≤ 1e-4 m/s²
//! (the figures the README quotes, from commit a78c6f0); with it, no run shows either.
//!
//! `cargo run --release -p dlkf --example f32_quiet_accelerometer` runs the `f32` filter
//! (magnetometer off) for 2,000 s at 100 Hz, rotating about the body x axis at 0.2 and 1 rad/s
//! with noise-free readings, for several `accel_noise_std`, and prints for each run the first
//! time at which the filter's own state is refused by `set_state` (checked every 0.1 s) and the
//! largest roll error after the first 10 s. Then the same in `f64`, which has no floor, for
//! 2·10⁷ steps (55 h) with 1e-5 and 1e-3 m/s² (checked every 10 s).

use dlkf::{Dlkf, OrientationFilter, Real, Settings};
use std::f64::consts::PI;

const DT: f64 = 0.01;

fn main() {
    println!("type preset   rate (rad/s)  accel_noise_std (m/s²)  first invalid state  worst roll error (rad)");
    for (name, preset) in [
        ("paper", Settings::<f32>::paper()),
        ("default", Settings::default()),
    ] {
        for rate in [0.2, 1.0] {
            for std in [1e-5, 1e-4, 1e-3, 2e-3, 5e-3, 0.02] {
                report("f32", name, preset, rate, std, 200_000, 10);
            }
        }
    }
    for (name, preset) in [
        ("paper", Settings::<f64>::paper()),
        ("default", Settings::default()),
    ] {
        for rate in [0.2, 1.0] {
            for std in [1e-5, 1e-3] {
                report("f64", name, preset, rate, std, 20_000_000, 1000);
            }
        }
    }
}

/// Runs one case and prints its line.
fn report<T: Real>(
    kind: &str,
    name: &str,
    preset: Settings<T>,
    rate: f64,
    std: f64,
    steps: usize,
    every: usize,
) {
    let settings = Settings {
        accel_noise_std: T::lit(std),
        initial_gravity_std: T::lit(std),
        accel_adaptation: None,
        magnetic_stage: false,
        ..preset
    };
    let (invalid, worst) = run(settings, rate, steps, every);
    let invalid = invalid.map_or("none".to_string(), |t| format!("{t:.1} s"));
    println!("{kind} {name:8} {rate:12} {std:23e}  {invalid:>19}  {worst:.2e}");
}

/// The first time the state is refused (if any) and the largest roll error after 10 s, rad,
/// both checked every `every` steps.
fn run<T: Real>(
    settings: Settings<T>,
    rate: f64,
    steps: usize,
    every: usize,
) -> (Option<f64>, f64) {
    let mut filter = Dlkf::new(settings).expect("valid settings");
    let mut copy = Dlkf::new(settings).expect("valid settings");
    let (mut invalid, mut worst) = (None, 0.0_f64);
    let gyro = [T::lit(rate), T::zero(), T::zero()];
    for k in 1..=steps {
        let roll = rate * DT * k as f64;
        let accel = [
            T::zero(),
            T::lit(-9.81 * roll.sin()),
            T::lit(-9.81 * roll.cos()),
        ];
        filter.update(gyro, accel, None, T::lit(DT));
        if k % every != 0 {
            continue;
        }
        let estimate = filter.estimate().expect("initialised");
        let error = (estimate.roll().to_f64() - roll).rem_euclid(2.0 * PI);
        if k as f64 * DT > 10.0 {
            worst = worst.max(error.min(2.0 * PI - error));
        }
        if invalid.is_none() && copy.set_state(filter.state()).is_err() {
            invalid = Some(k as f64 * DT);
        }
    }
    (invalid, worst)
}
