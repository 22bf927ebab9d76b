//! Gyro bias estimation in motion (`Settings::motion_bias`, docs/extensions.md §2b) on synthetic
//! motions with a gyro bias that appears after the initial rest, against the default without it
//! and VQF (`vqf-rs`, 9D, its defaults: VQF's motion bias estimation on).
//!
//! `cargo run --release -p dlkf --example bias_in_motion` prints, per motion and bias, the tilt
//! RMSE in degrees (angle between the estimated and the true gravity direction, after a 10 s rest
//! without bias) of `Settings::default()`, of the default with `motion_bias: None`, and of VQF.
//! Sensors at 100 Hz: gyro noise 1.7e-3 rad/s, accelerometer 0.02 m/s², magnetometer 0.5 µT; the
//! bias is `[b, −0.7b, 0.5b]` °/s. The motions: 300 s of random rotation (±30° of roll and pitch,
//! heading sweeps) with a few m/s² of translation, and a turntable whose axis is 30° from the
//! vertical, turning at 20 °/s for 120 s; and the same without any bias, for the cost.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{accel_at_rest, add, mag_reading, q_deg, Rng};
use dlkf::{Dlkf, OrientationFilter, Quaternion, Settings};

const DT: f64 = 0.01;
const REST: usize = 1000;

type Q = Quaternion<f64>;
type V = [f64; 3];

fn scale(v: V, s: f64) -> V {
    v.map(|x| x * s)
}

fn norm(v: V) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The angle between two vectors, degrees.
fn angle_deg(a: V, b: V) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    (dot / (norm(a) * norm(b)))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// Cubic smoothstep from 0 at `t = 0` to 1 at `t = 3` s (the motions start from rest).
fn ease(t: f64) -> f64 {
    let x = (t / 3.0).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The mean body rate (rad/s) that turns `q0` into `q1` in one step.
fn rate(q0: &Q, q1: &Q) -> V {
    let d = q0.conjugate() * *q1;
    let d = if d.w < 0.0 {
        Quaternion::new(-d.w, -d.x, -d.y, -d.z)
    } else {
        d
    };
    let v = [d.x, d.y, d.z];
    let n = norm(v);
    if n < 1e-15 {
        return scale(v, 2.0 / DT);
    }
    scale(v, 2.0 * n.atan2(d.w) / (n * DT))
}

/// A motion: the orientation (body FRD to NED) and the acceleration (NED, m/s²) at time `t`.
type Motion = fn(f64) -> (Q, V);

fn random_motion(t: f64) -> (Q, V) {
    let e = ease(t);
    let q = q_deg(
        e * 30.0 * (0.66 * (0.31 * t).sin() + 0.34 * (0.87 * t + 1.0).sin()),
        e * 30.0 * (0.7 * (0.23 * t + 2.0).sin() + 0.3 * (1.3 * t).sin()),
        30.0 + e * (40.0 * (0.05 * t).sin() + 60.0 * (0.13 * t).sin()),
    );
    // a position of a few metres, differentiated twice by a five-point stencil
    let position = |t: f64| {
        scale(
            [
                3.0 * (0.4 * t).sin() + (1.1 * t + 1.0).sin(),
                2.0 * (0.5 * t + 2.0).sin() + 0.5 * (1.7 * t).sin(),
                0.5 * (0.9 * t + 0.5).sin(),
            ],
            ease(t),
        )
    };
    let h = 1e-3;
    let p = [-2.0, -1.0, 0.0, 1.0, 2.0].map(|k| position(t + k * h));
    let w = [-1.0, 16.0, -30.0, 16.0, -1.0];
    let accel = std::array::from_fn(|i| {
        p.iter().zip(w).map(|(p, w)| p[i] * w).sum::<f64>() / (12.0 * h * h)
    });
    (q, accel)
}

fn turntable(t: f64) -> (Q, V) {
    let tilt = 30f64.to_radians();
    let axis = [tilt.sin(), 0.0, -tilt.cos()];
    // 20 °/s, reached over the first 2 s (the angle of a smoothstep ramp)
    let ramp = if t < 2.0 {
        let x = t / 2.0;
        2.0 * (x * x * x - x * x * x * x / 2.0)
    } else {
        1.0 + (t - 2.0)
    };
    let turn = Quaternion::from_axis_angle(axis, 20f64.to_radians() * ramp);
    (turn * q_deg(10.0, -5.0, 30.0), [0.0; 3])
}

/// The true orientations and the sensor samples (gyro, accelerometer, magnetometer; FRD): `REST`
/// samples at rest without bias, then `seconds` of `motion` with the gyro bias `bias` (rad/s).
fn record(motion: Motion, seconds: f64, bias: V) -> (Vec<Q>, Vec<(V, V, V)>) {
    let mut rng = Rng::new(7);
    let mut truth = vec![];
    let mut samples = vec![];
    let mut sense = |q: &Q, gyro: V, linear: V, rng: &mut Rng| {
        truth.push(*q);
        samples.push((
            add(gyro, rng.gauss3(1.7e-3)),
            add(
                add(accel_at_rest(q), q.conjugate().rotate(linear)),
                rng.gauss3(0.02),
            ),
            add(mag_reading(q), rng.gauss3(0.5)),
        ));
    };
    let (q0, _) = motion(0.0);
    for _ in 0..REST {
        sense(&q0, [0.0; 3], [0.0; 3], &mut rng);
    }
    let mut previous = q0;
    for k in 1..=(seconds / DT).round() as usize {
        let (q, linear) = motion(k as f64 * DT);
        sense(&q, add(rate(&previous, &q), bias), linear, &mut rng);
        previous = q;
    }
    (truth, samples)
}

/// The true gravity direction in the body frame.
fn down(q: &Q) -> V {
    q.conjugate().rotate([0.0, 0.0, 1.0])
}

/// Root mean square of the tilt errors after the rest, degrees.
fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = errors.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (sum / n as f64).sqrt()
}

fn dlkf_tilt(settings: Settings<f64>, truth: &[Q], samples: &[(V, V, V)]) -> f64 {
    let mut f = Dlkf::new(settings).expect("valid settings");
    let errors = samples
        .iter()
        .zip(truth)
        .enumerate()
        .filter_map(|(k, (s, q))| {
            f.update(s.0, s.1, Some(s.2), DT);
            let g = f.estimate()?.gravity();
            (k >= REST).then(|| angle_deg(g, down(q)))
        });
    rms(errors.collect::<Vec<_>>().into_iter())
}

fn vqf_tilt(truth: &[Q], samples: &[(V, V, V)]) -> f64 {
    let mut step = dlkf_peers::vqf(DT, true);
    let flu = dlkf_peers::to_flu(samples);
    let errors = flu.iter().zip(truth).enumerate().map(|(k, (s, q))| {
        let [w, x, y, z] = step(s);
        // VQF's quaternion is body (FLU) to ENU: its up vector in FLU, turned into FRD's down
        let up = Quaternion::new(w, x, y, z)
            .conjugate()
            .rotate([0.0, 0.0, 1.0]);
        (k, angle_deg([-up[0], up[1], up[2]], down(q)))
    });
    rms(errors.filter(|(k, _)| *k >= REST).map(|(_, e)| e))
}

fn main() {
    println!("| motion | bias (°/s) | default | default, motion_bias: None | VQF 9D |");
    println!("|---|---|---|---|---|");
    let motions: [(&str, Motion, f64); 2] = [
        ("random motion, 300 s", random_motion, 300.0),
        ("turntable 30°, 20 °/s, 120 s", turntable, 120.0),
    ];
    for (name, motion, seconds) in motions {
        for b in [0.0, 1.0, 2.0, 3.0] {
            let bias = [b, -0.7 * b, 0.5 * b].map(f64::to_radians);
            let (truth, samples) = record(motion, seconds, bias);
            let without = Settings {
                motion_bias: None,
                ..Settings::default()
            };
            println!(
                "| {name} | {b} | {:.2} | {:.2} | {:.2} |",
                dlkf_tilt(Settings::default(), &truth, &samples),
                dlkf_tilt(without, &truth, &samples),
                vqf_tilt(&truth, &samples)
            );
        }
    }
}
