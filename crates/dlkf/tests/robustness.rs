//! Bad input never corrupts the state; magnetometer updates never tilt; covariances stay healthy.

mod common;
use common::*;
use dlkf::{
    Dlkf, FieldState, OrientationFilter, Outcome, Quaternion, Rejection, Settings, StageState, Zhu,
    ZhuSettings,
};
use proptest::prelude::*;
use std::f64::consts::TAU;

/// Any f64 bit pattern: NaNs, infinities, subnormals, zeros and huge values included.
fn any_bits() -> impl Strategy<Value = f64> {
    any::<u64>().prop_map(f64::from_bits)
}

fn any_vec() -> impl Strategy<Value = [f64; 3]> {
    [any_bits(), any_bits(), any_bits()]
}

fn initialised(seed: u64, preset: Settings<f64>) -> Dlkf<f64> {
    let q = q_deg(10.0, -20.0, 30.0);
    let mut f = Dlkf::new(preset).unwrap();
    let mut rng = common::Rng::new(seed);
    for _ in 0..50 {
        f.update(
            rng.gauss3(0.01),
            add(accel_at_rest(&q), rng.gauss3(0.02)),
            Some(mag_reading(&q)),
            0.01,
        );
    }
    f
}

fn finite_quaternion<T: dlkf::Real>(q: Quaternion<T>) -> bool {
    [q.w, q.x, q.y, q.z].iter().all(|c| c.is_finite())
}

fn degenerate(v: &[f64; 3]) -> bool {
    v.iter().any(|x| !x.is_finite()) || v.iter().all(|x| *x == 0.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Non-finite or zero inputs are rejected and leave the state bit-for-bit unchanged; any
    /// input at all leaves the state finite.
    #[test]
    fn arbitrary_inputs_never_corrupt_the_state(
        gyro in any_vec(), dt in any_bits(), accel in any_vec(), mag in any_vec(), paper in any::<bool>(),
    ) {
        let mut f = initialised(1, if paper { Settings::paper() } else { Settings::default() });
        let before = *f.state();
        let r = f.update_gyro(gyro, dt);
        if degenerate(&gyro) && gyro.iter().any(|x| !x.is_finite()) || !(dt.is_finite() && dt > 0.0) {
            prop_assert!(!r.used());
            prop_assert_eq!(*f.state(), before);
        }
        let before = *f.state();
        let r = f.update_accel(accel);
        if degenerate(&accel) {
            prop_assert!(!r.used());
            prop_assert_eq!(*f.state(), before);
        }
        let before = *f.state();
        let r = f.update_mag(mag);
        if degenerate(&mag) {
            prop_assert!(!r.used());
            prop_assert_eq!(*f.state(), before);
        }
        prop_assert!(f.state().is_valid());
        if let Some(e) = f.estimate() {
            prop_assert!(e.roll().is_finite() && e.pitch().is_finite() && e.tilt_std().is_finite());
            prop_assert!(finite_quaternion(e.tilt_quaternion()) && finite_quaternion(e.best_quaternion()));
        }
    }

    /// The same for Method B.
    #[test]
    fn arbitrary_inputs_never_corrupt_method_b(gyro in any_vec(), dt in any_bits(), accel in any_vec(), mag in any_vec()) {
        let q = q_deg(10.0, -20.0, 30.0);
        let mut f = Zhu::new(ZhuSettings::default()).unwrap();
        for _ in 0..20 {
            f.update([0.01, 0.0, 0.0], accel_at_rest(&q), Some(mag_reading(&q)), 0.01);
        }
        let before = f.estimate();
        let r = f.update(gyro, accel, Some(mag), dt);
        if degenerate(&accel) && degenerate(&mag) && (!r.gyro.used()) {
            prop_assert_eq!(f.estimate(), before);
        }
        let e = f.estimate().unwrap();
        prop_assert!(e.roll().is_finite() && e.pitch().is_finite() && e.gravity().iter().all(|v| v.is_finite()));
    }

    /// A magnetometer update never changes the gravity stage (roll, pitch), whatever the sample.
    #[test]
    fn magnetometer_never_changes_roll_or_pitch(
        roll in -179.0..179.0f64, pitch in -89.0..89.0f64, yaw in -179.0..179.0f64,
        mag in any_vec(), field in prop::array::uniform3(-100.0..100.0f64), paper in any::<bool>(),
    ) {
        let q = q_deg(roll, pitch, yaw);
        let mut f = Dlkf::new(if paper { Settings::paper() } else { Settings::default() }).unwrap();
        f.update_accel(accel_at_rest(&q));
        f.update_mag(mag_reading(&q));
        let gravity = f.state().gravity;
        let (r0, p0) = { let e = f.estimate().unwrap(); (e.roll(), e.pitch()) };
        for m in [mag, field] {
            f.update_mag(m);
            prop_assert_eq!(f.state().gravity, gravity);
            let e = f.estimate().unwrap();
            prop_assert_eq!((e.roll().to_bits(), e.pitch().to_bits()), (r0.to_bits(), p0.to_bits()));
        }
    }
}

#[test]
fn rejections_name_their_reason() {
    let mut f = initialised(2, Settings::default());
    assert_eq!(
        f.update_gyro([f64::NAN, 0.0, 0.0], 0.01).outcome,
        Outcome::Rejected(Rejection::NonFinite)
    );
    assert_eq!(
        f.update_gyro([0.0; 3], 0.0).outcome,
        Outcome::Rejected(Rejection::InvalidDt)
    );
    assert_eq!(
        f.update_gyro([0.0; 3], -0.01).outcome,
        Outcome::Rejected(Rejection::InvalidDt)
    );
    assert_eq!(
        f.update_accel([0.0; 3]).outcome,
        Outcome::Rejected(Rejection::ZeroNorm)
    );
    assert_eq!(
        f.update_mag([f64::INFINITY, 0.0, 0.0]).outcome,
        Outcome::Rejected(Rejection::NonFinite)
    );
    let mut g = Dlkf::<f64>::new(Settings::default()).unwrap();
    assert_eq!(
        g.update_mag([1.0, 0.0, 0.0]).outcome,
        Outcome::Rejected(Rejection::NotInitialised)
    );
    assert_eq!(
        g.update_gyro([0.0; 3], 0.01).outcome,
        Outcome::Rejected(Rejection::NotInitialised)
    );
}

fn assert_spd(s: &StageState<f64>) {
    let p = s.covariance;
    for (r, row) in p.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            assert!(v.is_finite());
            assert!((v - p[c][r]).abs() <= 1e-12 * (p[r][r] * p[c][c]).sqrt());
        }
    }
    // Sylvester's criterion on the leading minors
    let m1 = p[0][0];
    let m2 = p[0][0] * p[1][1] - p[0][1] * p[1][0];
    let m3 = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1])
        - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0])
        + p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    assert!(
        m1 > 0.0 && m2 > 0.0 && m3 > 0.0,
        "not positive definite: {p:?}"
    );
}

fn assert_healthy(f: &Dlkf<f64>) {
    let s = f.state();
    assert!(s.is_valid());
    assert_spd(&s.gravity.unwrap().kf);
    match s.magnetic.unwrap().field {
        FieldState::Vector(m) => assert_spd(&m),
        FieldState::Heading {
            heading_variance, ..
        } => assert!(heading_variance > 0.0),
    }
}

#[test]
fn covariances_stay_symmetric_positive_definite_over_ten_million_updates() {
    // 10⁷ full 9D steps of a tumbling sensor with noise, occasional accelerations and
    // disturbances (so gates fire too), for each preset; checked every 10⁵ steps and at the end.
    for preset in [Settings::paper(), Settings::default()] {
        let mut f = Dlkf::new(preset).unwrap();
        let mut rng = common::Rng::new(3);
        let mut truth = q_deg(0.0, 0.0, 0.0);
        let dt = 0.01;
        for k in 0..10_000_000u64 {
            let t = (k % 100_000) as f64 * dt;
            let omega = [
                2.0 * (0.37 * t).sin(),
                1.5 * (0.21 * t).cos(),
                (0.13 * t).sin(),
            ];
            let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
            truth = (truth * Quaternion::from_axis_angle(omega, w * dt)).normalized();
            let mut accel = accel_at_rest(&truth);
            if k % 1000 < 50 {
                accel[0] += 1.0;
            }
            let mut mag = mag_reading(&truth);
            if k % 5000 >= 4000 && k % 5000 < 4300 {
                mag[1] += 20.0;
            }
            let noise = rng.uniform() - 0.5;
            let gyro = [omega[0] + 0.002 * noise, omega[1] - 0.002 * noise, omega[2]];
            f.update(
                gyro,
                [accel[0] + 0.02 * noise, accel[1], accel[2]],
                Some(mag),
                dt,
            );
            if k % 100_000 == 0 && k > 0 {
                assert_healthy(&f);
            }
        }
        assert_healthy(&f);
        let err = f
            .estimate()
            .unwrap()
            .quaternion()
            .unwrap()
            .angle_to(&truth)
            .to_degrees();
        assert!(err < 2.0, "still tracking after 10⁷ steps: {err}°");
    }
}

/// Finite vectors whose squared length underflows or overflows are refused before they reach the
/// state (a 1e-162 first sample used to leave a zero covariance, a 1e200 one to wedge the filter).
#[test]
fn vectors_too_short_or_too_long_for_their_squares_are_refused() {
    for preset in [Settings::paper(), Settings::default()] {
        let mut f = Dlkf::new(preset).unwrap();
        assert_eq!(
            f.update_accel([1.6e-162, 0.0, 0.0]).outcome,
            Outcome::Rejected(Rejection::ZeroNorm)
        );
        assert_eq!(
            f.update_accel([1e200, 0.0, 0.0]).outcome,
            Outcome::Rejected(Rejection::NonFinite)
        );
        assert_eq!(
            f.update_gyro([1e200, 0.0, 0.0], 0.01).outcome,
            Outcome::Rejected(Rejection::NonFinite)
        );
        let mut g = initialised(2, preset);
        let before = *g.state();
        assert!(!g.update_accel([1e200, 0.0, 0.0]).used());
        assert!(!g.update_mag([0.0, 1e-170, 0.0]).used());
        assert_eq!(*g.state(), before);
        for _ in 0..100 {
            g.update([0.0; 3], [0.0, 0.0, 9.81], Some([20.0, 0.0, 40.0]), 0.01);
        }
        assert!(g.state().is_valid() && g.update_gyro([0.0; 3], 0.01).used());
    }
}

/// The largest and smallest vectors the filter accepts give finite outputs: a gravity vector of
/// ‖g‖ ≈ 1e154 with a small roll axis made the tilt quaternion NaN (`4·n·(n + r)` overflowed).
/// (`gravity` is set to the sample's magnitude, so that the sample initialises the filter.)
#[test]
fn the_extremes_of_the_accepted_range_give_finite_outputs() {
    let check = |accel: [f64; 3], mag: [f64; 3]| {
        let gravity = accel.iter().map(|a| a * a).sum::<f64>().sqrt();
        for preset in [Settings::paper(), Settings::default()] {
            let mut f = Dlkf::new(Settings { gravity, ..preset }).unwrap();
            assert!(f.update_accel(accel).used(), "{accel:?}");
            f.update_mag(mag);
            let e = f.estimate().unwrap();
            assert!(e.roll().is_finite() && e.pitch().is_finite(), "{accel:?}");
            for q in [e.tilt_quaternion(), e.best_quaternion()] {
                assert!(
                    finite_quaternion(q) && (q.norm() - 1.0).abs() < 1e-12,
                    "{accel:?} {q:?}"
                );
            }
        }
    };
    check([1e154, 0.0, 0.1], [20.0, 5.0, 40.0]);
    check([-1.3e154, 1e-3, 0.0], [1e154, 1e153, 1e152]);
    check([1e-150, 0.0, 1e-160], [1e-150, 1e-151, 1e-152]);
    // f32: the same construction near its own limits
    let settings = Settings {
        gravity: 1e19,
        ..Settings::paper()
    };
    let mut f = Dlkf::<f32>::new(settings).unwrap();
    assert!(f.update_accel([1e19, 0.0, 0.1]).used());
    let q = f.estimate().unwrap().tilt_quaternion();
    assert!(
        finite_quaternion(q) && (q.norm() - 1.0).abs() < 1e-6,
        "{q:?}"
    );
}

/// The gravity estimate's magnitude, once set, is only slowly corrected (nothing but the
/// measurements moves it), so the filter initialises only from a sample within `g/2` of `g`:
/// a first sample of 1e30 m/s² followed by a 1e12 s gyro step made the gravity estimate exactly
/// zero and every later estimate NaN, and one of 1e4 m/s² left `‖g‖` at 17 m/s².
#[test]
fn only_a_sample_near_gravity_initialises_the_filter() {
    for preset in [Settings::paper(), Settings::default()] {
        let mut f = Dlkf::<f64>::new(preset).unwrap();
        for wild in [
            [0.0, 0.0, -1e30],
            [0.0, 0.0, -1e4],
            [0.0, 1e-20, -1e-20],
            [0.0, 0.0, -4.8],
        ] {
            let report = f.update_accel(wild);
            assert_eq!(
                report.outcome,
                Outcome::Rejected(Rejection::AccelerationNorm)
            );
            assert!(f.estimate().is_none() && f.state().gravity.is_none());
        }
        f.update_gyro([0.0; 3], 1e12);
        assert_eq!(
            f.update_accel([0.0, 3.0, -9.3]).outcome,
            Outcome::Initialised
        );
        for _ in 0..300 {
            f.update([0.0; 3], [0.0, 3.0, -9.3], None, 0.01);
        }
        let e = f.estimate().unwrap();
        let roll = (-3.0f64).atan2(9.3);
        assert!(
            (e.roll() - roll).abs() < 1e-6 && e.pitch().abs() < 1e-6,
            "{e:?}"
        );
    }
    let mut zhu = Zhu::<f64>::new(ZhuSettings::default()).unwrap();
    let report = zhu.update_accel([0.0, 0.0, -1e30]);
    assert_eq!(
        report.outcome,
        Outcome::Rejected(Rejection::AccelerationNorm)
    );
    assert_eq!(
        zhu.update_accel([0.0, 0.0, -9.81]).outcome,
        Outcome::Initialised
    );
}

/// A reading above `accel_max_g` is a glitch: it changes nothing, so the samples after it
/// are filtered as if it had not come. Without the limit (checked at the end), one reading of
/// 1e30 or 1e10 m/s² goes into the default preset's 2 s low-pass and leaves the attitude more
/// than 0.1 rad off after 300 s of clean samples. A reading just inside the limit (a real
/// shock) still feeds the low-pass, which forgets it within seconds.
#[test]
fn an_accelerometer_glitch_changes_nothing() {
    let level = [0.0, 3.0, -9.3];
    let roll = (-3.0f64).atan2(9.3);
    let run = |f: &mut Dlkf<f64>, steps: usize| {
        for _ in 0..steps {
            f.update([0.0; 3], level, None, 0.01);
        }
        let e = f.estimate().unwrap();
        (e.roll() - roll).abs().max(e.pitch().abs())
    };
    let limit = Settings::<f64>::default().accel_max_g.unwrap() * 9.80665;
    for glitch in [1e100, 1e30, 1e10, 1.01 * limit] {
        let mut f = Dlkf::<f64>::new(Settings::default()).unwrap();
        run(&mut f, 1000);
        let before = *f.state();
        f.update_gyro([0.0; 3], 0.01);
        let report = f.update_accel([0.0, 0.0, -glitch]);
        assert_eq!(
            report.outcome,
            Outcome::Rejected(Rejection::AccelerationRange)
        );
        let mut clean = Dlkf::<f64>::new(Settings::default()).unwrap();
        clean.set_state(&before).unwrap();
        clean.update_gyro([0.0; 3], 0.01);
        assert_eq!(f.state(), clean.state(), "glitch {glitch:e}");
        assert!(run(&mut f, 100) < 1e-9, "glitch {glitch:e}");
    }
    for glitch in [1e30, 1e10] {
        // without the limit (and without the low-pass norm gate, which catches a glitch too,
        // but only after the low-pass has carried it for a while)
        let unlimited = Settings {
            accel_max_g: None,
            accel_lowpass_norm_gate: None,
            ..Settings::default()
        };
        let mut f = Dlkf::<f64>::new(unlimited).unwrap();
        run(&mut f, 1000);
        f.update_gyro([0.0; 3], 0.01);
        f.update_accel([0.0, 0.0, -glitch]);
        let error = run(&mut f, 30_000);
        assert!(error > 0.1, "glitch {glitch:e}: {error}");
    }
    let mut f = Dlkf::<f64>::new(Settings::default()).unwrap();
    run(&mut f, 1000);
    f.update_gyro([0.0; 3], 0.01);
    let shock = f.update_accel([0.0, 0.0, -0.99 * limit]);
    assert_ne!(
        shock.outcome,
        Outcome::Rejected(Rejection::AccelerationRange)
    );
    assert!(run(&mut f, 3000) < 1e-6);

    let settings = ZhuSettings {
        base: Settings {
            accel_max_g: Settings::default().accel_max_g,
            accel_adaptation: None,
            ..Settings::paper()
        },
        ..ZhuSettings::default()
    };
    let mut zhu = Zhu::<f64>::new(settings).unwrap();
    zhu.update_accel(level);
    let report = zhu.update_accel([0.0, 0.0, -1e30]);
    assert_eq!(
        report.outcome,
        Outcome::Rejected(Rejection::AccelerationRange)
    );
    assert!((zhu.estimate().unwrap().roll() - roll).abs() < 1e-9);
}

/// Method B's covariance grows by `1/λ` per gyro step; without the cap of Method A's stages,
/// about 90,000 gyro-only steps in `f32` (15 min at 100 Hz) overflowed it, and every later
/// `update_gyro` was `Rejected(Numerical)`.
#[test]
fn method_b_survives_a_long_gyro_only_stretch() {
    let (accel, mag) = ([0.0, 3.0, -9.3], [20.0, 0.0, 40.0]);
    let start = || {
        let mut zhu = Zhu::<f32>::new(ZhuSettings::default()).unwrap();
        zhu.update_accel(accel);
        zhu.update_mag(mag);
        zhu
    };
    let (mut zhu, mut reference) = (start(), start());
    for step in 0..200_000 {
        let r = zhu.update_gyro([0.0, 0.0, 0.01], 0.01);
        assert_eq!(r.outcome, Outcome::Accepted, "step {step}");
    }
    for _ in 0..500 {
        for f in [&mut zhu, &mut reference] {
            let r = f.update([0.0; 3], accel, Some(mag), 0.01);
            assert_eq!(r.accel.outcome, Outcome::Accepted);
        }
    }
    let (e, r) = (zhu.estimate().unwrap(), reference.estimate().unwrap());
    let angle = e.quaternion().unwrap().angle_to(&r.quaternion().unwrap());
    assert!(angle < 1e-3, "{angle} rad: {e:?}");
}

/// The heading's sigma does not depend on the field's unit: the same field and noises at 1e-150
/// times the size give the same `heading_std` (it was infinite, then zero, at this scale).
#[test]
fn the_heading_std_is_the_same_in_any_field_unit() {
    let heading_std = |scale: f64| {
        let settings = Settings {
            mag_noise_std: 2.0 * scale,
            initial_mag_std: 2.0 * scale,
            ..Settings::paper()
        };
        let mut f = Dlkf::<f64>::new(settings).unwrap();
        let mut stds = Vec::new();
        for _ in 0..3 {
            f.update(
                [0.0; 3],
                [0.0, 0.0, -9.81],
                Some([2.0 * scale, 0.0, scale]),
                0.01,
            );
            stds.push(f.estimate().unwrap().heading_std().unwrap());
        }
        stds
    };
    let (reference, tiny) = (heading_std(1.0), heading_std(1e-154));
    for (r, t) in reference.iter().zip(&tiny) {
        assert!(
            r.is_finite() && *r > 0.0 && ((t - r) / r).abs() < 1e-12,
            "{reference:?} {tiny:?}"
        );
    }
}

/// A gyro sample above `gyro_max_rate` is a glitch: skipped with its time step, it changes
/// nothing. Without the limit, one sample of 1e10 rad/s turned the estimate by an arbitrary
/// angle, which the default preset then took seconds to undo.
#[test]
fn a_gyro_glitch_changes_nothing() {
    let q = q_deg(10.0, -20.0, 30.0);
    let (accel, mag) = (accel_at_rest(&q), mag_reading(&q));
    let limit = Settings::<f64>::default().gyro_max_rate.unwrap();
    for glitch in [1e10, 1.01 * limit] {
        for preset in [
            Settings::default(),
            Settings {
                gyro_max_rate: Some(limit),
                ..Settings::paper()
            },
        ] {
            let mut f = Dlkf::<f64>::new(preset).unwrap();
            let mut rng = common::Rng::new(5);
            for _ in 0..1000 {
                f.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
            }
            let before = *f.state();
            let report = f.update_gyro([glitch, 0.0, 0.0], 0.01);
            assert_eq!(report.outcome, Outcome::Rejected(Rejection::GyroRange));
            assert_eq!(*f.state(), before, "glitch {glitch:e}");
            let e = f.estimate().unwrap();
            assert!(e.quaternion().unwrap().angle_to(&q) < 1e-3, "{e:?}");
        }
        let mut zhu = Zhu::<f64>::new(ZhuSettings {
            base: Settings {
                gyro_max_rate: Some(limit),
                ..Settings::paper()
            },
            ..ZhuSettings::default()
        })
        .unwrap();
        zhu.update_accel(accel);
        let report = zhu.update_gyro([0.0, glitch, 0.0], 0.01);
        assert_eq!(report.outcome, Outcome::Rejected(Rejection::GyroRange));
    }
    // without the limit, the same glitch turns the estimate
    let mut f = Dlkf::<f64>::new(Settings {
        gyro_max_rate: None,
        ..Settings::default()
    })
    .unwrap();
    for _ in 0..1000 {
        f.update([0.0; 3], accel, Some(mag), 0.01);
    }
    f.update_gyro([1e10, 0.0, 0.0], 0.01);
    assert!(f.estimate().unwrap().quaternion().unwrap().angle_to(&q) > 0.1);
}

/// A time step longer than `max_time_step` is a gap: the gyro reading after it cannot tell how
/// the sensor turned, so the estimate is dropped and starts again from the next measurements, in
/// both methods, while the bias estimate is kept (its variance grown over the gap), also when
/// the reading after the gap is a glitch. A step of exactly `max_time_step` is taken. Without the setting (the paper) the one reading turns the
/// estimate over the whole gap.
#[test]
fn a_gap_starts_the_estimate_again_from_the_next_measurements() {
    let (before, after) = (q_deg(10.0, -20.0, 30.0), q_deg(-35.0, 15.0, 120.0));
    let max = Settings::<f64>::default().max_time_step.unwrap();
    let bias = [0.002, -0.001, 0.0005];
    let settled = |settings: Settings<f64>| {
        let mut f = Dlkf::<f64>::new(settings).unwrap();
        for _ in 0..500 {
            f.update(
                bias,
                accel_at_rest(&before),
                Some(mag_reading(&before)),
                0.01,
            );
        }
        f.set_bias(bias, 1e-4).unwrap();
        f
    };
    let paper_with_gaps = Settings {
        max_time_step: Some(max),
        ..Settings::paper()
    };
    for (settings, grows) in [(Settings::default(), true), (paper_with_gaps, false)] {
        let mut f = settled(settings);
        assert_eq!(f.at_rest(), grows); // the default's rest detector has seen the rest
        let gap = f.update_gyro([0.3, 0.0, 0.2], 5.0);
        assert_eq!(gap.outcome, Outcome::Rejected(Rejection::TimeGap));
        assert!(f.estimate().is_none() && f.state().is_valid());
        assert!(!f.at_rest() && f.state().rest.steady_time == 0.0);
        assert_eq!(f.bias(), bias);
        assert_eq!(f.bias_std() > 1e-4, grows, "{}", f.bias_std());
        let accel = f.update_accel(accel_at_rest(&after));
        assert_eq!(accel.outcome, Outcome::Initialised);
        assert_eq!(
            f.update_mag(mag_reading(&after)).outcome,
            Outcome::Initialised
        );
        let q = f.estimate().unwrap().quaternion().unwrap();
        assert!(q.angle_to(&after) < 1e-9, "{q:?}");
        // a step of exactly max_time_step is propagated
        let step = f.update_gyro([0.0, 0.0, 0.01], max);
        assert_eq!(step.outcome, Outcome::Accepted);
    }
    let mut zhu = Zhu::<f64>::new(ZhuSettings {
        base: paper_with_gaps,
        ..ZhuSettings::default()
    })
    .unwrap();
    for _ in 0..50 {
        zhu.update(
            [0.0; 3],
            accel_at_rest(&before),
            Some(mag_reading(&before)),
            0.01,
        );
    }
    let gap = zhu.update_gyro([0.3, 0.0, 0.2], 5.0);
    assert_eq!(gap.outcome, Outcome::Rejected(Rejection::TimeGap));
    assert!(zhu.estimate().is_none());
    // as at the start: a new Method B filter given the same samples goes on identically (its
    // blocks uncorrelated: the cross-covariance of before the gap is gone)
    let mut fresh = Zhu::<f64>::new(*zhu.settings()).unwrap();
    for f in [&mut zhu, &mut fresh] {
        assert_eq!(
            f.update_accel(accel_at_rest(&after)).outcome,
            Outcome::Initialised
        );
        assert_eq!(
            f.update_mag(mag_reading(&after)).outcome,
            Outcome::Initialised
        );
        let q = f.estimate().unwrap().quaternion().unwrap();
        assert!(q.angle_to(&after) < 1e-9, "{q:?}");
        f.update(
            [0.01, 0.0, 0.0],
            accel_at_rest(&after),
            Some([5.0, 9.0, -30.0]),
            0.01,
        );
    }
    assert_eq!(zhu.estimate(), fresh.estimate());
    // a glitch after a gap drops the estimate too, and is used for nothing else
    let mut f = settled(Settings::default());
    let kept = *f.state();
    let gap = f.update_gyro([500.0, 0.0, 0.0], 5.0);
    assert_eq!(gap.outcome, Outcome::Rejected(Rejection::TimeGap));
    assert!(f.estimate().is_none());
    let after_gap = *f.state();
    assert_eq!(
        (
            after_gap.bias,
            after_gap.last_gyro,
            after_gap.rest.gyro_lowpass
        ),
        (kept.bias, kept.last_gyro, kept.rest.gyro_lowpass)
    );
    // before initialisation a gap drops nothing, and the filter starts as usual
    let mut f = Dlkf::<f32>::new(Settings::default()).unwrap();
    let gap = f.update_gyro([0.0; 3], 2.0);
    assert_eq!(gap.outcome, Outcome::Rejected(Rejection::TimeGap));
    assert_eq!(
        f.update_accel([0.0, 0.0, -9.81]).outcome,
        Outcome::Initialised
    );
    // without the setting the reading after the gap turns the estimate by 1.8 rad
    let mut f = settled(Settings::paper());
    assert!(f.update_gyro([0.3, 0.0, 0.2], 5.0).used());
    let q = f.estimate().unwrap().quaternion().unwrap();
    assert!(q.angle_to(&before) > 1.5, "{q:?}");
}

/// A quiet sensor in `f32`: the variance along a stage's vector gets no process noise and
/// shrinks like `r/n`, and the rounding of `ΦPΦᵀ` used to random-walk it below zero. With
/// `accel_noise_std` = 1e-5 m/s² the covariance was no longer positive definite after 26–65 s
/// of rotation and the paper preset's roll diverged (π rad off); with the floor of
/// `Real::COVARIANCE_FLOOR` the state stays valid through 2,000 s and the roll within 1e-5 rad
/// (`examples/f32_quiet_accelerometer.rs` prints more cases). The same for the paper's vector
/// magnetic stage with σ = 1e-6 µT on a 45 µT field.
#[test]
fn a_quiet_sensor_keeps_a_valid_f32_state() {
    let valid = |f: &Dlkf<f32>| {
        Dlkf::new(*f.settings())
            .unwrap()
            .set_state(f.state())
            .is_ok()
    };
    for preset in [Settings::<f32>::paper(), Settings::default()] {
        for rate in [0.2_f64, 1.0] {
            let settings = Settings {
                accel_noise_std: 1e-5,
                initial_gravity_std: 1e-5,
                accel_adaptation: None,
                magnetic_stage: false,
                ..preset
            };
            let mut f = Dlkf::new(settings).unwrap();
            for k in 1..=200_000 {
                let roll = rate * 0.01 * k as f64;
                let accel = [
                    0.0,
                    (-9.81 * roll.sin()) as f32,
                    (-9.81 * roll.cos()) as f32,
                ];
                f.update([rate as f32, 0.0, 0.0], accel, None, 0.01);
                if k % 100 == 0 {
                    assert!(valid(&f), "{rate} rad/s, step {k}");
                    let error = (f64::from(f.estimate().unwrap().roll()) - roll).rem_euclid(TAU);
                    assert!(
                        error.min(TAU - error) < 1e-5,
                        "{rate} rad/s, step {k}: {error}"
                    );
                }
            }
        }
    }
    let settings = Settings::<f32> {
        mag_noise_std: 1e-6,
        ..Settings::paper()
    };
    let mut f = Dlkf::new(settings).unwrap();
    for k in 1..=200_000 {
        let heading = 0.2 * 0.01 * k as f64;
        let mag = [
            (20.0 * heading.cos()) as f32,
            (-20.0 * heading.sin()) as f32,
            40.0,
        ];
        f.update([0.0, 0.0, 0.2], [0.0, 0.0, -9.81], Some(mag), 0.01);
        if k % 100 == 0 {
            assert!(valid(&f), "step {k}");
            let h = f64::from(f.estimate().unwrap().heading().unwrap());
            let error = (h - heading).rem_euclid(TAU);
            assert!(error.min(TAU - error) < 1e-5, "step {k}: {error}");
        }
    }
}

/// A magnetometer reading far above both the reference and the low-passed field (or far below
/// the low-passed field) is a glitch: it changes nothing but the remembered previous sample,
/// and the next good sample is used at once. Without the limit, one reading of 1e10 µT fed the
/// default gate's low-pass, which then rejected good samples for seconds. Nothing locks the
/// stage out, since a run of such samples that lasts 1 s is the field: not a reference in
/// another unit (here 4,470 times too small), with or without start-up and a low reading on
/// the way, nor a first reading of 0.006 µT; and the field coming back after such a run costs
/// 1 s with the low-pass, nothing without it.
#[test]
fn a_magnetometer_glitch_changes_nothing() {
    let q = q_deg(10.0, -20.0, 30.0);
    let (accel, mag) = (accel_at_rest(&q), mag_reading(&q));
    let run = |settings: Settings<f64>| {
        let mut f = Dlkf::<f64>::new(settings).unwrap();
        let mut rng = common::Rng::new(9);
        for _ in 0..1000 {
            f.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
        }
        let before = *f.state();
        f.update_gyro([0.0; 3], 0.01);
        let glitch = f.update_mag([1e10, 0.0, 0.0]);
        let next = (0..100)
            .filter(|_| {
                let r = f.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
                r.mag.unwrap().outcome != Outcome::Accepted
            })
            .count();
        (before, glitch.outcome, next, f)
    };
    let (before, outcome, rejected, _) = run(Settings::default());
    assert_eq!(outcome, Outcome::Rejected(Rejection::MagneticRange));
    assert_eq!(rejected, 0);
    let mut clean = Dlkf::<f64>::new(Settings::default()).unwrap();
    clean.set_state(&before).unwrap();
    clean.update_gyro([0.0; 3], 0.01);
    let mut glitched = Dlkf::<f64>::new(Settings::default()).unwrap();
    glitched.set_state(&before).unwrap();
    glitched.update_gyro([0.0; 3], 0.01);
    glitched.update_mag([1e10, 0.0, 0.0]);
    let mut state = *glitched.state();
    if let (Some(m), Some(c)) = (&mut state.magnetic, &clean.state().magnetic) {
        assert_eq!(m.last_sample, [1e10, 0.0, 0.0]);
        assert_eq!(m.outside_glitch_limits, 1.0);
        m.last_sample = c.last_sample;
        m.outside_glitch_limits = c.outside_glitch_limits;
    }
    assert_eq!(&state, clean.state());
    // a burst of glitches shorter than 1 s (50 samples at 100 Hz, each different) is rejected
    // whole and leaves no good sample rejected after it (a field that persisted for two
    // samples used to be taken, and the low-pass it fed rejected the next 100 good samples)
    let mut burst = Dlkf::<f64>::new(Settings::default()).unwrap();
    burst.set_state(&before).unwrap();
    for k in 0..50 {
        burst.update_gyro([0.0; 3], 0.01);
        let r = burst.update_mag([1e10 + f64::from(k), 0.0, 0.0]);
        assert_eq!(
            r.outcome,
            Outcome::Rejected(Rejection::MagneticRange),
            "{k}"
        );
    }
    let mut rng = common::Rng::new(11);
    let rejected_after_burst = (0..100)
        .filter(|_| {
            let r = burst.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
            r.mag.unwrap().outcome != Outcome::Accepted
        })
        .count();
    assert_eq!(rejected_after_burst, 0);
    // a run of 1.2 s of 1e100 on one axis is taken as the field after 1 s; when the field comes
    // back, its samples are below the limit of the low-pass restarted at the run: glitches for
    // 1 s, then the field again (without the lower limit the low-pass decayed from 1e100 for
    // about a minute: 6,800 samples rejected)
    let mut long = Dlkf::<f64>::new(Settings::default()).unwrap();
    long.set_state(&before).unwrap();
    let mut rng = common::Rng::new(12);
    let run_outcomes: Vec<Outcome> = (0..120)
        .map(|_| {
            let m = add([1e100, mag[1], mag[2]], rng.gauss3(0.1));
            let r = long.update([0.0; 3], accel, Some(m), 0.01);
            r.mag.unwrap().outcome
        })
        .collect();
    let range = Outcome::Rejected(Rejection::MagneticRange);
    assert!(run_outcomes[..99].iter().all(|o| *o == range));
    assert!(run_outcomes[99..].iter().all(|o| *o != range));
    let outcomes: Vec<Outcome> = (0..1000)
        .map(|_| {
            let r = long.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
            r.mag.unwrap().outcome
        })
        .collect();
    let first = outcomes
        .iter()
        .position(|o| *o == Outcome::Accepted)
        .unwrap();
    assert!(outcomes[..first].iter().all(|o| *o == range), "{first}");
    assert!((99..=101).contains(&first), "{first}");
    assert!(
        outcomes[first..].iter().all(|o| *o == Outcome::Accepted),
        "{first}"
    );
    assert!(long.estimate().unwrap().quaternion().unwrap().angle_to(&q) < 1e-2);
    // without a low-pass nothing remembers the run: the returning field is used at once
    let gate = Settings::<f64>::default().mag_gate.unwrap();
    let unfiltered = Settings {
        mag_gate: Some(dlkf::MagGate {
            filter_time: None,
            ..gate
        }),
        ..Settings::default()
    };
    let mut f = Dlkf::<f64>::new(unfiltered).unwrap();
    let mut rng = common::Rng::new(13);
    for _ in 0..1000 {
        f.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
    }
    for _ in 0..120 {
        let m = add([1e100, mag[1], mag[2]], rng.gauss3(0.1));
        f.update([0.0; 3], accel, Some(m), 0.01);
    }
    let back = (0..100)
        .filter(|_| {
            let r = f.update([0.0; 3], accel, Some(add(mag, rng.gauss3(0.1))), 0.01);
            r.mag.unwrap().outcome != Outcome::Accepted
        })
        .count();
    assert_eq!(back, 0);
    let gate = Settings::<f64>::default().mag_gate.unwrap();
    let unlimited = Settings {
        mag_gate: Some(dlkf::MagGate {
            glitch_ratio: None,
            ..gate
        }),
        ..Settings::default()
    };
    let (_, outcome, rejected, _) = run(unlimited);
    assert_eq!(outcome, Outcome::Rejected(Rejection::MagneticNorm));
    assert!(rejected > 50, "{rejected} of 100 rejected");
    // nothing locks the stage out: with a reference 5,000 times too small no sample is a
    // glitch but a low reading after 10 s (the low-pass holds the field, and the low reading is
    // below it by more than the ratio); a first reading 8,000 times too small makes the samples
    // of its first second glitches (99 at 100 Hz); the gate then learns or adopts the field
    let wrong_unit = dlkf::MagGate {
        reference: dlkf::FieldReference::Known {
            norm: 0.01,
            dip: None,
        },
        ..gate
    };
    for (mag_gate, startup, first) in [
        (wrong_unit, true, mag),
        (wrong_unit, false, mag),
        (gate, true, [0.0, 0.0, 0.006]),
    ] {
        let settings = Settings {
            mag_gate: Some(mag_gate),
            startup: startup.then(dlkf::Startup::default),
            ..Settings::default()
        };
        let mut f = Dlkf::<f64>::new(settings).unwrap();
        f.update_accel(accel);
        f.update_mag(first);
        let mut rng = common::Rng::new(10);
        let (mut glitches, mut last) = (0, None);
        for k in 0..6000 {
            let m = if k == 1000 {
                [0.01, 0.0, 0.0]
            } else {
                add(mag, rng.gauss3(0.1))
            };
            let r = f.update([0.0; 3], accel, Some(m), 0.01).mag.unwrap();
            glitches += usize::from(r.outcome == Outcome::Rejected(Rejection::MagneticRange));
            last = Some(r.outcome);
        }
        let expected = if first == mag { 1 } else { 100 };
        assert_eq!(glitches, expected, "{glitches} glitches");
        assert_eq!(last, Some(Outcome::Accepted));
        assert!(f.estimate().unwrap().quaternion().unwrap().angle_to(&q) < 1e-2);
    }
}

/// A turn the gyro did not report (it was off, lost or saturated, or a device turned over while
/// switched off resumes from a saved state) leaves the measurements on the far side of the
/// estimate. The linear update takes the vector through zero length, where its process noise
/// and its covariance cap (both of its squared length) vanish: before the restart,
/// `paper()`'s gravity estimate was 0.000 m/s² long from 3 s after a turn of 180° for as long
/// as it was watched (30 s), and `default()`, whose gain is small while the samples disagree
/// with the prediction, was still 179° off after 10 s. Now the gravity stage starts again from
/// the measurement (reported as [`Outcome::Restarted`], once) when the update would leave less
/// than half of it or after [`dlkf::FAR_SIDE_RESTART_TIME`] of measurements more than 90° away,
/// and the field stage is initialised again at the next magnetometer sample: `paper()` is
/// right within 1.5 s of each (1.0 s measured)
/// turn below, `default()` (whose 2 s low-pass first has to turn) within 4 s. A turn that
/// leaves gravity less than 90° off is corrected at the filter's usual rate (the last case:
/// tilt 70° off, `default()` within 1° after 13 s, its heading after its heading gate's
/// `max_gyro_only_time`).
#[test]
fn a_turn_the_gyro_did_not_report_starts_the_stages_again() {
    let start = q_deg(0.0, 0.0, 30.0);
    let turns = [
        ([1.0, 0.0, 0.0], 180.0_f64, true),
        ([1.0, 0.0, 0.0], 165.0, true),
        ([0.0, 1.0, 0.0], 170.0, true),
        ([0.0, 1.0, 0.0], 135.0, true),
        ([0.6, 0.0, 0.8], 175.0, false),
    ];
    let presets = [
        ("paper", Settings::paper(), 1.5),
        ("default", Settings::default(), 4.0),
    ];
    for (name, preset, within) in presets {
        for (axis, angle, restarts) in turns {
            let mut f = Dlkf::<f64>::new(preset).unwrap();
            let mut rng = common::Rng::new(7);
            let mut run = |f: &mut Dlkf<f64>, q: &Quaternion<f64>, seconds: f64| {
                // gravity restarts, field restarts, field initialisations
                let mut restarted = [0, 0, 0];
                for _ in 0..(seconds * 100.0).round() as usize {
                    let r = f.update(
                        rng.gauss3(0.005),
                        add(accel_at_rest(q), rng.gauss3(0.02)),
                        Some(add(mag_reading(q), rng.gauss3(0.2))),
                        0.01,
                    );
                    restarted[0] += usize::from(r.accel.outcome == Outcome::Restarted);
                    let mag = r.mag.unwrap().outcome;
                    restarted[1] += usize::from(mag == Outcome::Restarted);
                    restarted[2] += usize::from(mag == Outcome::Initialised);
                }
                restarted
            };
            assert_eq!(
                run(&mut f, &start, 6.0),
                [0, 0, 1],
                "{name}: before the turn"
            );
            let turned = start * Quaternion::from_axis_angle(axis, angle.to_radians());
            let at = format!("{name}, {angle}° about {axis:?}");
            let restarted = run(&mut f, &turned, within);
            let tilt = |f: &Dlkf<f64>| {
                let e = f.estimate().unwrap();
                e.tilt_quaternion().angle_to(&tilt_of(&turned)).to_degrees()
            };
            if !restarts {
                assert_eq!(restarted, [0, 0, 0], "{at}");
                assert!(tilt(&f) > 5.0, "{at}: tilt {:.2}°", tilt(&f));
                continue;
            }
            // the field stage is initialised again after gravity's restart (the vector model's
            // own may come first)
            assert_eq!([restarted[0], restarted[2]], [1, 1], "{at}: {restarted:?}");
            assert!(restarted[1] <= 1, "{at}: {restarted:?}");
            // right, and from here on without another restart
            for (seconds, expected) in [(0.0, [0, 0, 0]), (5.0, [0, 0, 0])] {
                assert_eq!(run(&mut f, &turned, seconds), expected, "{at}: after");
                let e = f.estimate().unwrap();
                let error = e.quaternion().unwrap().angle_to(&turned).to_degrees();
                let g = f.state().gravity.unwrap().kf.vector;
                let length = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                assert!(error < 0.5 && tilt(&f) < 0.5, "{at}: {error:.3}° off");
                assert!((length - G).abs() < 0.05, "{at}: |g| {length:.3} m/s²");
            }
        }
    }
}

/// A loop (an aerobatic loop, a swing, a sensor on a turning wheel) puts the specific force on
/// the far side of gravity for seconds, with the gyro tracking the turn: no restart. Before
/// [`dlkf::FAR_SIDE_MAX_RATE`], `paper()` restarted at the top of a 2 g loop of 10 s and was
/// 180° off; now its gravity stays within 7° there and within 35° in a slow 1.5 g loop, as
/// before the restart existed (the gyro carries it). `default()`, whose low-pass followed the
/// steady specific force of slow loops (100–180° off) until it had its norm gate
/// ([`dlkf::LowpassNormGate`]), stays within 1°.
#[test]
fn a_loop_the_gyro_follows_restarts_nothing() {
    for (name, preset, tolerance) in [
        ("paper", Settings::paper(), 35.0_f64),
        ("default", Settings::default(), 1.0),
    ] {
        for (centripetal_g, period) in [(2.0, 10.0), (1.5, 25.0), (3.0, 6.0)] {
            let level = q_deg(0.0, 0.0, 30.0);
            let mut f = at_rest(preset, &level, 600);
            // pitching up at a constant rate on a vertical circle: the centripetal acceleration
            // is constant in body axes, towards the centre (up, −z, at the bottom)
            let rate = TAU / period;
            let (mut worst, mut restarts) = (0.0_f64, 0);
            for k in 1..=(2.0 * period * 100.0) as usize {
                let q =
                    level * Quaternion::from_axis_angle([0.0, 1.0, 0.0], rate * k as f64 * 0.01);
                let accel = add(accel_at_rest(&q), [0.0, 0.0, -centripetal_g * G]);
                let r = f.update([0.0, rate, 0.0], accel, Some(mag_reading(&q)), 0.01);
                restarts += usize::from(r.accel.outcome == Outcome::Restarted);
                restarts += usize::from(r.mag.unwrap().outcome == Outcome::Restarted);
                let (g, truth) = (f.estimate().unwrap().gravity(), accel_at_rest(&q));
                let cos = -(0..3).map(|i| g[i] * truth[i]).sum::<f64>()
                    / (G * (0..3).map(|i| g[i] * g[i]).sum::<f64>().sqrt());
                worst = worst.max(cos.clamp(-1.0, 1.0).acos().to_degrees());
            }
            let at = format!("{name}, {centripetal_g} g, {period} s");
            assert_eq!(restarts, 0, "{at}");
            let tolerance = if centripetal_g == 2.0 {
                tolerance.min(7.0)
            } else {
                tolerance
            };
            assert!(worst <= tolerance, "{at}: {worst:.1}°");
        }
    }
}

/// An estimate more than 90° off on a sensor that keeps turning faster than
/// [`dlkf::FAR_SIDE_MAX_RATE`] (so no restart) sees its low-passed vector opposite the
/// prediction, as at the top of a slow loop: the norm gate skips it for at most
/// [`dlkf::MAX_OPPOSITE_TIME`], then uses it again. Turned over by 170° unseen, then turning
/// about the vertical at 30 °/s: within 5° after 48 s (without the limit it stayed 170° off for
/// as long as it turned; before the direction test, 25 s).
#[test]
fn a_wrong_estimate_on_a_turning_sensor_is_mended() {
    let (mut f, turned) = turned_over_unseen(Settings::default(), 1000);
    let rate = 30f64.to_radians();
    let mut settled = None;
    for k in 1..=6000 {
        let q = Quaternion::from_axis_angle([0.0, 0.0, 1.0], rate * k as f64 * 0.01) * turned;
        let gyro = q.conjugate().rotate([0.0, 0.0, rate]);
        f.update(gyro, accel_at_rest(&q), Some(mag_reading(&q)), 0.01);
        let e = f.estimate().unwrap().tilt_quaternion();
        let error = e.angle_to(&tilt_of(&q)).to_degrees();
        match (error < 5.0, settled) {
            (true, None) => settled = Some(k as f64 * 0.01),
            (false, _) => settled = None,
            _ => {}
        }
    }
    let settled = settled.expect("still more than 5° off after 60 s");
    assert!(settled < 55.0, "within 5° from {settled:.1} s on");
}

/// Between a gravity restart and the next magnetometer sample (sensors read at different rates)
/// the stale field gives no heading; that sample initialises the magnetic stage again.
#[test]
fn no_heading_is_reported_from_the_field_of_before_a_restart() {
    let (mut f, turned) = turned_over_unseen(Settings::paper(), 200);
    let mut steps = 0;
    while f.update_accel(accel_at_rest(&turned)).outcome != Outcome::Restarted {
        assert!(f.estimate().unwrap().yaw().is_some());
        f.update_gyro([0.0; 3], 0.01);
        steps += 1;
        assert!(steps < 200, "no restart within 2 s");
    }
    let e = f.estimate().unwrap();
    assert!(e.yaw().is_none() && e.quaternion().is_none(), "{e:?}");
    assert!(e.tilt_quaternion().angle_to(&tilt_of(&turned)) < 1e-3);
    f.update_gyro([0.0; 3], 0.01);
    assert!(f.estimate().unwrap().yaw().is_none());
    let report = f.update_mag(mag_reading(&turned));
    assert_eq!(report.outcome, Outcome::Initialised);
    let q = f.estimate().unwrap().quaternion().unwrap();
    assert!(q.angle_to(&turned).to_degrees() < 0.1, "{q:?}");
}

/// A restart sets the low-pass to the raw sample, and with it the norm gate's average and timer
/// (which the low-pass shrinking across the turn had grown).
#[test]
fn a_restart_starts_the_norm_gate_again() {
    let (mut f, turned) = turned_over_unseen(Settings::default(), 600);
    let mut grown = 0.0_f64;
    for _ in 0..400 {
        f.update_gyro([0.0; 3], 0.01);
        let restarted = f.update_accel(accel_at_rest(&turned)).outcome == Outcome::Restarted;
        let g = f.state().gravity.unwrap();
        if restarted {
            assert!(grown > 1.0, "the average before the restart: {grown} m/s²");
            assert_eq!((g.lowpass_norm_deviation, g.sustained_time), (0.0, 0.0));
            return;
        }
        grown = grown.max(g.lowpass_norm_deviation);
    }
    panic!("no restart within 4 s");
}

/// A filter with `preset` after `steps` noise-free samples at rest, level and heading 30°, and
/// that orientation turned by 170° about y, a turn the filter is not told of.
fn turned_over_unseen(preset: Settings<f64>, steps: usize) -> (Dlkf<f64>, Quaternion<f64>) {
    let level = q_deg(0.0, 0.0, 30.0);
    let turned = level * Quaternion::from_axis_angle([0.0, 1.0, 0.0], 170f64.to_radians());
    (at_rest(preset, &level, steps), turned)
}

/// A filter with `preset` after `steps` noise-free samples at rest in orientation `q`, 100 Hz.
fn at_rest(preset: Settings<f64>, q: &Quaternion<f64>, steps: usize) -> Dlkf<f64> {
    let mut f = Dlkf::new(preset).unwrap();
    for _ in 0..steps {
        f.update([0.0; 3], accel_at_rest(q), Some(mag_reading(q)), 0.01);
    }
    f
}

/// The tilt part (roll and pitch, zero yaw) of `q`.
fn tilt_of(q: &Quaternion<f64>) -> Quaternion<f64> {
    Quaternion::from_euler(dlkf::EulerAngles {
        yaw: 0.0,
        ..q.to_euler()
    })
}
