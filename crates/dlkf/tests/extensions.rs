//! The extensions beyond the paper (docs/extensions.md), each checked against known truth.

mod common;
use common::*;
use dlkf::{
    AccelConsistency, AccelInnovationGate, Dlkf, LowpassNormGate, OrientationFilter, Outcome,
    Quaternion, Rejection, RestBias, Settings, UpdateReport,
};
use std::f64::consts::TAU;

const DT: f64 = 0.01;

/// A sensor at rest at orientation `q` with gyro bias `bias` and noise, for `steps` samples.
fn feed_rest(f: &mut Dlkf<f64>, q: &Quaternion<f64>, bias: [f64; 3], steps: usize, rng: &mut Rng) {
    for _ in 0..steps {
        let gyro = add(bias, rng.gauss3(1.7e-3));
        let accel = add(accel_at_rest(q), rng.gauss3(0.05));
        let mag = add(mag_reading(q), rng.gauss3(0.5));
        f.update(gyro, accel, Some(mag), DT);
    }
}

#[test]
fn gyro_bias_is_estimated_at_rest_and_can_be_saved() {
    // true bias 0.4 °/s on x, −0.3 on y, 0.2 on z; 20 s at rest
    let bias = [
        0.4f64.to_radians(),
        -0.3f64.to_radians(),
        0.2f64.to_radians(),
    ];
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(1);
    let q = q_deg(10.0, 5.0, 30.0);
    feed_rest(&mut f, &q, bias, 2000, &mut rng);
    assert!(f.at_rest());
    let est = f.bias();
    // after ~18 s of rest (≥1800 samples) σ ≈ 1.7e-3/√1800 = 4e-5 rad/s: allow 5σ
    for i in 0..3 {
        assert!(
            (est[i] - bias[i]).abs() < 2e-4,
            "axis {i}: {} vs {}",
            est[i],
            bias[i]
        );
    }
    // steady state of the bias random walk q = 1e-8 (rad/s)²/s against R = 0.005²:
    // σ = (q·dt·R)^¼ = 2.2e-4 rad/s
    assert!(f.bias_std() < 2.5e-4, "bias σ {}", f.bias_std());
    // save and restore across runs
    let (b, s) = (f.bias(), f.bias_std());
    let mut g = Dlkf::new(Settings::default()).unwrap();
    g.set_bias(b, s).unwrap();
    assert_eq!(g.bias(), b);
    assert!(g.set_bias([f64::NAN, 0.0, 0.0], 0.1).is_err());
}

/// A bias within the clip (2 °/s) on every axis is learned: 1.5 °/s on each axis is 2.6 °/s
/// long, which the bias filter's gate, when it allowed for the estimate's uncertainty once
/// (`16(p_b + R)`: 2.06 °/s with the initial 0.5 °/s), never let through: the estimate stayed at
/// zero through every rest.
#[test]
fn a_bias_longer_than_the_initial_uncertainty_allows_is_learned() {
    let bias = [1.5f64.to_radians(); 3];
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(4);
    feed_rest(&mut f, &q_deg(10.0, 5.0, 30.0), bias, 2000, &mut rng);
    assert!(f.at_rest());
    for (i, (est, truth)) in f.bias().into_iter().zip(bias).enumerate() {
        assert!((est - truth).abs() < 2e-4, "axis {i}: {est} vs {truth}");
    }
}

/// The start of a move that the detector, lagging by its low-pass, still calls rest is not
/// learned as bias: after 1.6 s at rest (the bias filter's first updates, gain near 1), a turn
/// about the vertical speeding up at 10 °/s² (the accelerometer unchanged). Measured over 20
/// seeds: the estimate moves by at most 0.17 °/s (0.15 with the gate before, which did not allow
/// for the estimate's uncertainty on every axis), 0.9–1.1 °/s without a gate.
#[test]
fn the_start_of_a_move_is_not_learned_as_bias() {
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(6);
    let q = Quaternion::identity();
    feed_rest(&mut f, &q, [0.0; 3], 160, &mut rng);
    assert!(f.at_rest());
    let before = f.bias()[2];
    let mut moved = 0.0_f64;
    for k in 1..=100 {
        let rate = (10.0 * k as f64 * DT).to_radians();
        let gyro = add([0.0, 0.0, rate], rng.gauss3(1.7e-3));
        f.update(gyro, add(accel_at_rest(&q), rng.gauss3(0.05)), None, DT);
        moved = moved.max((f.bias()[2] - before).abs());
    }
    let moved = moved.to_degrees();
    assert!(moved < 0.3, "the bias moved by {moved:.3} °/s");
}

/// A bias that changes after the estimate has converged (a shock, a stale `set_bias`) is
/// rejected by the tight gate at first, and learned once the rest has disagreed with the estimate
/// steadily for [`dlkf::BIAS_REOPEN_TIME`]: a step of 1.5 °/s per axis after 20 s at rest. (It was
/// not learned within 60 s; the random walk would have reopened the gate after about an hour.)
#[test]
fn a_bias_that_changes_is_learned_again() {
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(1);
    let q = q_deg(10.0, 5.0, 30.0);
    feed_rest(&mut f, &q, [0.0; 3], 2000, &mut rng);
    let step = [
        1.5f64.to_radians(),
        -1.5f64.to_radians(),
        1.5f64.to_radians(),
    ];
    let error = |f: &Dlkf<f64>| {
        (0..3)
            .map(|i| (f.bias()[i] - step[i]).abs())
            .fold(0.0, f64::max)
    };
    feed_rest(&mut f, &q, step, 2500, &mut rng);
    assert!(
        error(&f) > 1f64.to_radians(),
        "learned before {} s",
        dlkf::BIAS_REOPEN_TIME
    );
    feed_rest(&mut f, &q, step, 1000, &mut rng);
    assert!(error(&f) < 0.05f64.to_radians(), "{:?}", f.bias());
}

/// A slow swing that the rest detector calls rest (10° about x with a 40 s period: up to
/// 1.57 °/s) keeps its rate within the noise near its sine's peak for 12 s: not long enough to be
/// taken for a new bias ([`dlkf::BIAS_REOPEN_TIME`]). With 10 s it was, and the estimate moved
/// by 1.5 °/s (the tilt 5.6° off); the tight gate alone lets it move by 0.6 °/s.
#[test]
fn a_slow_swing_is_not_learned_as_a_new_bias() {
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(2);
    let q0 = q_deg(20.0, 20.0, 0.0);
    feed_rest(&mut f, &q0, [0.0; 3], 2000, &mut rng);
    let before = f.bias();
    let w = TAU / 40.0;
    let mut moved = 0.0_f64;
    for k in 1..=12000 {
        let t = k as f64 * DT;
        let q =
            q0 * Quaternion::from_axis_angle([1.0, 0.0, 0.0], 10f64.to_radians() * (w * t).sin());
        let rate = 10f64.to_radians() * w * (w * t).cos();
        let gyro = add([rate, 0.0, 0.0], rng.gauss3(1.7e-3));
        f.update(
            gyro,
            add(accel_at_rest(&q), rng.gauss3(0.05)),
            Some(mag_reading(&q)),
            DT,
        );
        let b = f.bias();
        moved = moved.max((0..3).map(|i| (b[i] - before[i]).abs()).fold(0.0, f64::max));
    }
    let moved = moved.to_degrees();
    assert!(moved < 1.0, "the bias moved by {moved:.2} °/s");
}

#[test]
fn bias_estimate_is_clipped_to_the_plausible_range() {
    // a 5 °/s "bias" (beyond the 2 °/s clip) at rest, with a detector and a prior that let
    // it through (the default gate, 3.5 °/s from the initial 0.5 °/s, would keep it out)
    let rest = RestBias {
        max_rate: 10f64.to_radians(),
        initial_std: 2f64.to_radians(),
        ..RestBias::default()
    };
    let mut f = Dlkf::new(Settings {
        rest_bias: Some(rest),
        ..Settings::default()
    })
    .unwrap();
    let mut rng = Rng::new(2);
    feed_rest(
        &mut f,
        &Quaternion::identity(),
        [5f64.to_radians(), 0.0, 0.0],
        2000,
        &mut rng,
    );
    // learned, and clipped
    assert!(
        (f.bias()[0] - 2f64.to_radians()).abs() < 1e-12,
        "{:?}",
        f.bias()
    );
}

#[test]
fn bias_estimation_removes_the_tilt_drift_of_a_biased_gyro() {
    // rest, then a long gyro-only stretch (accelerometer absent): with the bias estimated at
    // rest the tilt stays put; without it the 0.5 °/s bias tilts the estimate by ~5° in 10 s.
    let bias = [0.5f64.to_radians(), 0.0, 0.0];
    let drift = |settings: Settings<f64>| {
        let mut f = Dlkf::new(settings).unwrap();
        let mut rng = Rng::new(3);
        let q = Quaternion::identity();
        feed_rest(&mut f, &q, bias, 1500, &mut rng);
        for _ in 0..1000 {
            f.update_gyro(add(bias, rng.gauss3(1.7e-3)), DT);
        }
        f.estimate()
            .unwrap()
            .tilt_quaternion()
            .angle_to(&q)
            .to_degrees()
    };
    let with = drift(Settings::default());
    let without = drift(Settings {
        rest_bias: None,
        ..Settings::default()
    });
    assert!(with < 0.3, "with bias estimation: {with}°");
    assert!(without > 3.0, "without: {without}°");
}

#[test]
fn roll_and_pitch_never_depend_on_the_magnetometer_even_through_the_bias() {
    // rest with a biased gyro (bias estimation active), then motion; a wildly disturbed
    // magnetometer in one run, none at all in the other: roll/pitch and bias bit-identical.
    let run = |mag_mode: u8| {
        let mut f = Dlkf::new(Settings::default()).unwrap();
        let mut rng = Rng::new(4);
        let mut truth = q_deg(5.0, -3.0, 20.0);
        let bias = [
            0.3f64.to_radians(),
            -0.2f64.to_radians(),
            0.4f64.to_radians(),
        ];
        let mut out = Vec::new();
        for k in 0..6000 {
            let t = k as f64 * DT;
            let omega = if t < 20.0 {
                [0.0; 3]
            } else {
                [0.4 * (0.5 * t).sin(), 0.3 * (0.3 * t).cos(), 0.2]
            };
            let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
            truth = truth * Quaternion::from_axis_angle(omega, w * DT);
            let gyro = add(add(omega, bias), rng.gauss3(1.7e-3));
            let accel = add(accel_at_rest(&truth), rng.gauss3(0.05));
            let noise = rng.gauss3(0.5);
            let mag = match mag_mode {
                0 => None,
                _ => Some(add([60.0 * (0.1 * t).sin(), 10.0, -30.0], noise)),
            };
            f.update(gyro, accel, mag, DT);
            let e = f.estimate().unwrap();
            out.push((
                e.roll().to_bits(),
                e.pitch().to_bits(),
                f.bias().map(f64::to_bits),
            ));
        }
        out
    };
    assert_eq!(run(0), run(1));
}

#[test]
fn a_turned_field_is_rejected_by_the_heading_gate_then_accepted_after_the_timeout() {
    let q = Quaternion::identity();
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(5);
    feed_rest(&mut f, &q, [0.0; 3], 1000, &mut rng);
    // the field turns by 60° about the vertical, keeping norm and dip
    let turn = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 60f64.to_radians());
    let mut first_reject = None;
    let mut accepted_again = None;
    for k in 0..3000 {
        let m = add(turn.rotate(mag_reading(&q)), rng.gauss3(0.5));
        let r = f.update([0.0; 3], accel_at_rest(&q), Some(m), DT);
        match r.mag.unwrap().outcome {
            Outcome::Rejected(Rejection::HeadingInnovation) if first_reject.is_none() => {
                first_reject = Some(k)
            }
            Outcome::Accepted if first_reject.is_some() && accepted_again.is_none() => {
                accepted_again = Some(k)
            }
            _ => {}
        }
    }
    let first = first_reject.expect("the turned field is caught by the heading gate");
    assert!(
        first < 50,
        "caught within 0.5 s (the 0.3 s field low-pass), at sample {first}"
    );
    let again = accepted_again.expect("accepted again after max_gyro_only_time");
    let waited = (again - first) as f64 * DT;
    assert!(
        (waited - 20.0).abs() < 0.5,
        "heading ran on the gyro alone for {waited} s (setting: 20 s)"
    );
}

#[test]
fn a_new_steady_field_is_accepted_after_the_documented_time() {
    // the user walks into another room: the field magnitude drops by 30 % and stays there
    let q = q_deg(0.0, 0.0, 40.0);
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(6);
    feed_rest(&mut f, &q, [0.0; 3], 1000, &mut rng);
    let (mut rejected_at, mut accepted_at) = (None, None);
    for k in 0..6000 {
        let m = add(mag_reading(&q).map(|v| 0.7 * v), rng.gauss3(0.5));
        let r = f.update([0.0; 3], accel_at_rest(&q), Some(m), DT);
        let t = k as f64 * DT;
        match (r.mag.unwrap().outcome, rejected_at) {
            (Outcome::Rejected(Rejection::MagneticNorm), None) => rejected_at = Some(t),
            (Outcome::Accepted, Some(_)) if accepted_at.is_none() => accepted_at = Some(t),
            _ => {}
        }
    }
    let r = rejected_at.expect("the weaker field is first rejected by the norm gate");
    assert!(r < 1.0, "rejected once the 0.3 s low-pass has moved: {r} s");
    let t = accepted_at.expect("new field accepted");
    assert!(
        (30.0..40.0).contains(&t),
        "accepted after {t} s (new_field_time 30 s)"
    );
    let h = f.estimate().unwrap().heading().unwrap().to_degrees();
    assert!((h - 40.0).abs() < 1.0, "heading in the new room: {h}°");
}

#[test]
fn repeated_magnetometer_samples_are_skipped() {
    let q = Quaternion::identity();
    let mut f = Dlkf::new(Settings::default()).unwrap();
    f.update([0.0; 3], accel_at_rest(&q), Some(mag_reading(&q)), DT);
    f.update([0.0; 3], accel_at_rest(&q), Some([20.0, 1.0, 40.0]), DT);
    let r = f.update([0.0; 3], accel_at_rest(&q), Some([20.0, 1.0, 40.0]), DT);
    assert_eq!(
        r.mag.unwrap().outcome,
        Outcome::Rejected(Rejection::RepeatedSample)
    );
}

#[test]
fn start_up_converges_fast_and_says_so() {
    // start 1 s into a steady rotation: the first sample initialises; within the 5 s start-up
    // the heading converges from the first field sample's error, the flag is set, then cleared
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(7);
    let mut truth = q_deg(20.0, -10.0, 100.0);
    let omega = [0.0, 0.0, 0.3];
    let mut flags = Vec::new();
    for _ in 0..800 {
        truth = truth * Quaternion::from_axis_angle(omega, 0.3 * DT);
        let accel = add(accel_at_rest(&truth), rng.gauss3(0.05));
        let mag = add(mag_reading(&truth), rng.gauss3(0.5));
        f.update(add(omega, rng.gauss3(1.7e-3)), accel, Some(mag), DT);
        flags.push(f.in_startup());
    }
    assert!(flags[10] && flags[450] && !flags[550] && !flags[799]);
    let err = f
        .estimate()
        .unwrap()
        .quaternion()
        .unwrap()
        .angle_to(&truth)
        .to_degrees();
    assert!(err < 1.0, "error after 8 s: {err}°");
}

#[test]
fn the_innovation_gate_skips_accelerations_for_a_bounded_time() {
    let gate = AccelInnovationGate {
        max_angle: 10f64.to_radians(),
        max_gyro_only_time: 2.0,
    };
    let mut f = Dlkf::new(Settings {
        accel_innovation_gate: Some(gate),
        startup: None,
        ..Settings::paper()
    })
    .unwrap();
    let q = Quaternion::identity();
    for _ in 0..100 {
        f.update([0.0; 3], accel_at_rest(&q), None, DT);
    }
    // a sustained horizontal acceleration of 0.4 g (22° off the vertical, |a| far from g): with
    // the paper's norm rule off, only the innovation gate catches it, for at most 2 s
    let mut f = Dlkf::new(Settings {
        accel_adaptation: None,
        ..*f.settings()
    })
    .unwrap();
    f.update([0.0; 3], accel_at_rest(&q), None, DT);
    let mut skipped = 0;
    for _ in 0..400 {
        let r = f.update([0.0; 3], [4.0, 0.0, -9.80665], None, DT);
        if r.accel.outcome == Outcome::Rejected(Rejection::AccelerationInnovation) {
            skipped += 1;
        }
    }
    assert!(
        (199..=202).contains(&skipped),
        "skipped {skipped} samples (2 s at 100 Hz), then recovered"
    );
}

#[test]
fn after_a_consistent_phase_strong_accelerations_are_skipped_for_the_gate_time() {
    let c = AccelConsistency::<f64>::default();
    let mut f = Dlkf::new(Settings {
        startup: None,
        rest_bias: None,
        ..Settings::default()
    })
    .unwrap();
    let q = Quaternion::identity();
    // 1 s at rest, noise-free: consistent after min_duration (0.1 s)
    for _ in 0..100 {
        f.update([0.0; 3], accel_at_rest(&q), None, DT);
    }
    // then a vertical acceleration of 3 m/s² (norm deviation 3 ≥ reject_above 1.5) for 2 s:
    // skipped for norm_gate_time (1 s = 100 samples), then used through the low-pass
    let mut skipped = 0;
    for _ in 0..200 {
        let r = f.update([0.0; 3], [0.0, 0.0, -9.80665 - 3.0], None, DT);
        if r.accel.outcome == Outcome::Rejected(Rejection::AccelerationNorm) {
            skipped += 1;
        }
    }
    let expected = (c.norm_gate_time / DT).round() as i32;
    assert!(
        (expected - 1..=expected + 1).contains(&skipped),
        "skipped {skipped} samples, expected {expected}"
    );
    // a vertical acceleration never tilts the estimate
    let e = f.estimate().unwrap();
    assert!(e.roll().abs() < 1e-9 && e.pitch().abs() < 1e-9);
}

/// Motion for [`worst_tilt_error`]: at time `t` (s), the orientation, the body rate (rad/s) and
/// the acceleration in NED (m/s²).
type Motion = dyn Fn(f64) -> (Quaternion<f64>, [f64; 3], [f64; 3]);

/// The largest tilt error (°) of a filter with `settings` over `seconds` of `motion` after 10 s
/// at rest, with sensor noise, and how many accelerometer samples were skipped as
/// [`Rejection::SustainedAcceleration`].
fn worst_tilt_error(settings: Settings<f64>, motion: &Motion, seconds: f64) -> (f64, usize) {
    let mut f = Dlkf::new(settings).unwrap();
    let mut rng = Rng::new(3);
    let noisy = |v: [f64; 3], sigma: f64, rng: &mut Rng| add(v, rng.gauss3(sigma));
    let (start, _, _) = motion(0.0);
    feed_rest(&mut f, &start, [0.0; 3], 1000, &mut rng);
    let (mut worst, mut skipped) = (0.0_f64, 0);
    for k in 1..=(seconds / DT) as usize {
        let (q, rate, a) = motion(k as f64 * DT);
        let accel = add(accel_at_rest(&q), q.conjugate().rotate(a));
        let r = f.update(
            noisy(rate, 1.7e-3, &mut rng),
            noisy(accel, 0.02, &mut rng),
            Some(noisy(mag_reading(&q), 0.5, &mut rng)),
            DT,
        );
        skipped += skipped_as_sustained(&r);
        let g = f.estimate().unwrap().gravity();
        let truth = accel_at_rest(&q);
        let cos = -(0..3).map(|i| g[i] * truth[i]).sum::<f64>()
            / (G * (0..3).map(|i| g[i] * g[i]).sum::<f64>().sqrt());
        worst = worst.max(cos.clamp(-1.0, 1.0).acos().to_degrees());
    }
    (worst, skipped)
}

/// In a loop or a coordinated turn the linear acceleration lasts longer than the low-pass
/// averages: the low-passed vector is tens of degrees (slow loops: up to 180°) off gravity and
/// its norm off `g`. The default's norm gate skips it and the gyro carries the attitude; the
/// same settings without the gate show what it prevents, `paper()` what its norm rule on the raw
/// sample does. Gentle turns, whose low-passed norm stays within `max_deviation`, are not
/// caught (docs/extensions.md §1b): bounded here so that they cannot get worse unseen. The worst
/// error of a turn is at its entry, before `steady_turn` takes gravity along its axis (then the
/// tilt goes, tests/steady_turn.rs); the settings without the gate leave that out too, to show
/// the gate alone.
#[test]
fn the_low_pass_norm_gate_holds_the_tilt_through_loops_and_turns() {
    let without = Settings {
        accel_lowpass_norm_gate: None,
        steady_turn: None,
        ..Settings::default()
    };
    // vertical loops: pitching up at a constant rate, the centripetal acceleration (c g) constant
    // in body axes, towards −z; two turns of each
    let vertical_loop = |c: f64, period: f64| {
        let rate = TAU / period;
        let level = q_deg(0.0, 0.0, 30.0);
        move |t: f64| {
            let q = level * Quaternion::from_axis_angle([0.0, 1.0, 0.0], rate * t);
            (q, [0.0, rate, 0.0], q.rotate([0.0, 0.0, -c * G]))
        }
    };
    // level coordinated turns with bank φ (°) at speed v (m/s): rate ω = g·tan φ / v about the
    // vertical, centripetal acceleration v·ω, the specific force along the body's −z
    let coordinated_turn = |bank: f64, v: f64| {
        let omega = G * bank.to_radians().tan() / v;
        move |t: f64| {
            let heading = omega * t;
            let q = q_deg(bank, 0.0, heading.to_degrees());
            let a = [-v * omega * heading.sin(), v * omega * heading.cos(), 0.0];
            (q, q.conjugate().rotate([0.0, 0.0, omega]), a)
        }
    };
    // name, motion, seconds, and worst tilt error bounds (°): the default below, without the
    // gate above, paper() below
    let cases: [(&str, Box<Motion>, f64, [f64; 3]); 9] = [
        (
            "1.5 g loop of 10 s",
            Box::new(vertical_loop(1.5, 10.0)),
            20.0,
            [1.0, 40.0, 17.0],
        ),
        (
            "2 g loop of 25 s",
            Box::new(vertical_loop(2.0, 25.0)),
            50.0,
            [1.0, 170.0, 13.0],
        ),
        (
            "3 g loop of 10 s",
            Box::new(vertical_loop(3.0, 10.0)),
            20.0,
            [1.0, 100.0, 1.0],
        ),
        // slow: the low-passed vector passes through a norm of about g while pointing nearly
        // opposite gravity (the norm alone let it through: 97° off); paper() restarts at the top
        // (§6), where its raw samples have the norm g and point opposite gravity
        (
            "2 g loop of 40 s",
            Box::new(vertical_loop(2.0, 40.0)),
            80.0,
            [1.0, 170.0, 170.0],
        ),
        (
            "45° turn, 25 m/s",
            Box::new(coordinated_turn(45.0, 25.0)),
            50.0,
            [14.0, 30.0, 1.0],
        ),
        (
            "45° turn, 25 m/s, 120 s",
            Box::new(coordinated_turn(45.0, 25.0)),
            120.0,
            [14.0, 30.0, 1.0],
        ),
        (
            "60° turn, 30 m/s",
            Box::new(coordinated_turn(60.0, 30.0)),
            50.0,
            [13.0, 40.0, 1.0],
        ),
        (
            "15° turn, 15 m/s",
            Box::new(coordinated_turn(15.0, 15.0)),
            50.0,
            [15.0, 12.0, 6.0],
        ),
        (
            "30° turn, 20 m/s",
            Box::new(coordinated_turn(30.0, 20.0)),
            50.0,
            [19.0, 20.0, 1.0],
        ),
    ];
    for (name, motion, seconds, [default, before, paper]) in cases {
        let (worst, skipped) = worst_tilt_error(Settings::default(), &*motion, seconds);
        assert!(worst < default, "{name}: {worst:.1}° ({skipped} skipped)");
        let (worst, _) = worst_tilt_error(without, &*motion, seconds);
        assert!(worst > before, "{name} without the gate: {worst:.1}°");
        let (worst, _) = worst_tilt_error(Settings::paper(), &*motion, seconds);
        assert!(worst < paper, "{name}, paper(): {worst:.1}°");
    }
}

/// An accelerometer whose norm is 10 % high (uncalibrated) keeps the averaged deviation against
/// `gravity` above `max_deviation`. With rest detection the norm at rest becomes the gate's
/// reference, so a tilt the gyro missed is corrected at once; without
/// it the low-passed vector is skipped for `max_skip_time` (counted from when the average reached
/// `max_deviation`, 1.7 s after the start), then used.
#[test]
fn the_low_pass_norm_gate_lets_a_miscalibrated_accelerometer_through() {
    let gate = LowpassNormGate::<f64>::default();
    for (rest_bias, skips, within) in [
        (Some(RestBias::default()), 0..=300, 40.0),
        (None, 5_600..=5_800, 100.0),
    ] {
        // the low-pass always (no consistent phases, whose samples are not gated)
        let mut f = Dlkf::new(Settings {
            rest_bias,
            startup: None,
            accel_consistency: None,
            ..Settings::default()
        })
        .unwrap();
        let mut rng = Rng::new(5);
        let level = Quaternion::identity();
        let scaled = |q: &Quaternion<f64>, rng: &mut Rng| {
            add(accel_at_rest(q).map(|a| 1.1 * a), rng.gauss3(0.05))
        };
        for _ in 0..500 {
            f.update(rng.gauss3(1.7e-3), scaled(&level, &mut rng), None, DT);
        }
        // tilted by 10° while the gyro reported nothing, then at rest
        let tilted = q_deg(10.0, 0.0, 0.0);
        let mut skipped = 0;
        for _ in 0..(within / DT) as usize {
            let r = f.update(rng.gauss3(1.7e-3), scaled(&tilted, &mut rng), None, DT);
            skipped += skipped_as_sustained(&r);
        }
        let error = f.estimate().unwrap().roll().to_degrees() - 10.0;
        assert!(
            skips.contains(&skipped),
            "rest {}: skipped {skipped} ({} s gate)",
            rest_bias.is_some(),
            gate.max_skip_time
        );
        assert!(
            error.abs() < 1.0,
            "rest {}: roll {error:.2}° off after {within} s",
            rest_bias.is_some()
        );
    }
}

/// The norm gate measures the low-passed vector against the accelerometer's own norm at the last
/// rest: a sensor reading 10 % high, turning after a rest phase (the gyro reports the turn, no
/// linear acceleration), is never skipped, where against `gravity` every sample of the turn
/// would have been.
#[test]
fn a_miscalibrated_accelerometer_is_measured_against_its_norm_at_rest() {
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(7);
    let reading = |q: &Quaternion<f64>, rng: &mut Rng| {
        add(accel_at_rest(q).map(|a| 1.1 * a), rng.gauss3(0.05))
    };
    let level = Quaternion::identity();
    for _ in 0..500 {
        f.update(rng.gauss3(1.7e-3), reading(&level, &mut rng), None, DT);
    }
    let rest_norm = f.state().gravity.unwrap().rest_norm.unwrap();
    assert!((rest_norm - 1.1 * G).abs() < 0.05, "{rest_norm} m/s²");
    let (skipped, worst, _) = turn_about_x(&mut f, &mut rng, reading, 1500);
    assert_eq!(skipped, 0);
    assert!(worst < 2.0, "{worst:.2}°");
}

/// The rest detector also takes a steady acceleration for rest (here 6 m/s² forward for 10 s with
/// a quiet gyro), and learns its norm: the gate measures against the nearer of that norm and
/// `gravity`, so the good samples after it are not skipped.
#[test]
fn a_norm_learned_during_a_steady_acceleration_blocks_nothing_after_it() {
    let mut f = Dlkf::new(Settings::default()).unwrap();
    let mut rng = Rng::new(9);
    let level = Quaternion::identity();
    let noisy = |a: [f64; 3], rng: &mut Rng| add(a, rng.gauss3(0.02));
    for _ in 0..500 {
        f.update(
            rng.gauss3(1.7e-3),
            noisy(accel_at_rest(&level), &mut rng),
            None,
            DT,
        );
    }
    for _ in 0..1000 {
        let accel = add(accel_at_rest(&level), [6.0, 0.0, 0.0]);
        f.update(rng.gauss3(1.7e-3), noisy(accel, &mut rng), None, DT);
    }
    let learned = f.state().gravity.unwrap().rest_norm.unwrap();
    assert!(
        learned > 11.0,
        "the steady acceleration was not taken for rest: {learned} m/s²"
    );
    let reading = |q: &Quaternion<f64>, rng: &mut Rng| noisy(accel_at_rest(q), rng);
    let (skipped, _, error) = turn_about_x(&mut f, &mut rng, reading, 3000);
    assert_eq!(skipped, 0);
    assert!(error < 1.0, "{error:.2}°");
}

/// 1 when the accelerometer sample of `report` was skipped by the low-pass norm gate, else 0.
fn skipped_as_sustained(report: &UpdateReport<f64>) -> usize {
    usize::from(report.accel.outcome == Outcome::Rejected(Rejection::SustainedAcceleration))
}

/// Turns the sensor about x at 20°/s for `steps` samples, the gyro reporting it (with noise),
/// the accelerometer reading `reading` of each orientation: how many samples the norm gate
/// skipped, and the worst and the final tilt error (°).
fn turn_about_x(
    f: &mut Dlkf<f64>,
    rng: &mut Rng,
    reading: impl Fn(&Quaternion<f64>, &mut Rng) -> [f64; 3],
    steps: usize,
) -> (usize, f64, f64) {
    let rate = 20f64.to_radians();
    let (mut skipped, mut worst, mut last) = (0, 0.0_f64, 0.0);
    for k in 1..=steps {
        let q = Quaternion::from_axis_angle([1.0, 0.0, 0.0], rate * k as f64 * DT);
        let gyro = add([rate, 0.0, 0.0], rng.gauss3(1.7e-3));
        let r = f.update(gyro, reading(&q, rng), None, DT);
        skipped += skipped_as_sustained(&r);
        last = f
            .estimate()
            .unwrap()
            .tilt_quaternion()
            .angle_to(&q)
            .to_degrees();
        worst = worst.max(last);
    }
    (skipped, worst, last)
}
