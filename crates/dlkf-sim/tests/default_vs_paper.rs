//! Issue 8's "the simulator's scenarios must not get worse": on every built-in scenario the
//! recommended `Settings::default()` estimates roll, pitch and heading at least as well as the
//! paper's filter `Settings::paper()`, whose noise settings are exactly the simulated sensors'.
//!
//! Heading RMSEs of a few hundredths of a degree vary by ±50 % from seed to seed (the gyro's
//! random walk between magnetometer corrections), so each figure is the mean RMSE over
//! `SEEDS` simulation seeds, and "not worse" allows 10 % plus 0.002° on that mean.

use dlkf::{Dlkf, OrientationFilter, Settings};
use dlkf_sim::{builtin_names, Scenario};

const SEEDS: u64 = 4;
const RELATIVE: f64 = 1.10;
const ABSOLUTE_DEG: f64 = 0.002;

/// Wraps an angle difference to (−180°, 180°], degrees.
fn wrapped_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).to_degrees().rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

/// RMSE of roll, pitch and heading (degrees) over the whole record; roll and heading leave out
/// samples within 10° of ±90° pitch, where they are not defined. A sample without a heading
/// output counts as a heading error of 180°.
fn rmse(scenario: &Scenario, settings: Settings<f64>, seed: u64) -> [f64; 3] {
    let mut filter = Dlkf::new(settings).expect("valid settings");
    let (mut sum, mut n_rh, mut n_p) = ([0.0; 3], 0.0, 0.0);
    let mut previous_t = None;
    for s in scenario.simulate(seed).expect("valid scenario") {
        let s = s.expect("finite");
        let dt = previous_t.map_or(0.01, |p| s.t - p);
        previous_t = Some(s.t);
        match s.accel {
            Some(a) => filter.update(s.gyro, a, s.mag, dt),
            None => {
                filter.update_gyro(s.gyro, dt);
                continue;
            }
        };
        let (Some(e), truth) = (filter.estimate(), s.truth.to_euler()) else {
            continue;
        };
        let pitch = wrapped_deg(e.pitch(), truth.pitch);
        sum[1] += pitch * pitch;
        n_p += 1.0;
        if truth.pitch.abs() < 80f64.to_radians() {
            let roll = wrapped_deg(e.roll(), truth.roll);
            let heading = e.heading().map_or(180.0, |h| wrapped_deg(h, truth.yaw));
            sum[0] += roll * roll;
            sum[2] += heading * heading;
            n_rh += 1.0;
        }
    }
    [
        (sum[0] / n_rh).sqrt(),
        (sum[1] / n_p).sqrt(),
        (sum[2] / n_rh).sqrt(),
    ]
}

/// The mean over the seeds of each RMSE, seeds run on two threads.
fn mean_rmse(scenario: &Scenario, settings: Settings<f64>) -> [f64; 3] {
    let runs: Vec<[f64; 3]> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..SEEDS)
            .map(|seed| scope.spawn(move || rmse(scenario, settings, seed)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("no panic"))
            .collect()
    });
    let mut mean = [0.0; 3];
    for r in &runs {
        for (m, v) in mean.iter_mut().zip(r) {
            *m += v / SEEDS as f64;
        }
    }
    mean
}

#[test]
fn the_default_is_no_worse_than_the_paper_filter_on_every_simulated_scenario() {
    let mut worse = Vec::new();
    for name in builtin_names() {
        let scenario = Scenario::builtin(name).expect("built-in scenarios parse");
        let paper = mean_rmse(&scenario, Settings::paper());
        let default = mean_rmse(&scenario, Settings::default());
        for (i, what) in ["roll", "pitch", "heading"].iter().enumerate() {
            println!(
                "{name:24} {what:8} paper {:.4}° default {:.4}°",
                paper[i], default[i]
            );
            if default[i] > paper[i] * RELATIVE + ABSOLUTE_DEG {
                worse.push(format!(
                    "{name} {what}: default {:.4}° vs paper {:.4}°",
                    default[i], paper[i]
                ));
            }
        }
    }
    assert!(worse.is_empty(), "worse than the paper filter: {worse:?}");
}
