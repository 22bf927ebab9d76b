//! Behaviour of Method A (and Method B) against known truth.

mod common;
use common::*;
use dlkf::{
    AccelConsistency, Dlkf, FieldState, MagGate, OrientationFilter, Outcome, ProcessNoiseModel,
    Quaternion, Rejection, Settings, Zhu, ZhuSettings,
};

fn rest_filter(q: &Quaternion<f64>, settings: Settings<f64>, steps: usize, seed: u64) -> Dlkf<f64> {
    let mut f = Dlkf::new(settings).unwrap();
    let mut rng = Rng::new(seed);
    for _ in 0..steps {
        let gyro = rng.gauss3(2.157e-3);
        let accel = add(accel_at_rest(q), rng.gauss3(0.02));
        let mag = add(mag_reading(q), rng.gauss3(0.5));
        f.update(gyro, accel, Some(mag), 0.01);
    }
    f
}

#[test]
fn static_attitudes_over_the_grid_converge_to_the_truth() {
    // roll and pitch −80°…80° (20° steps), heading 0…350° (50° steps), 10 s at 100 Hz with
    // Table-1 gyro noise, σ_a = 0.02 m/s², σ_m = 0.5 µT. Over these 648 poses the error must
    // stay within 6 of the filter's own one-sigma figures (and below 0.2°), and average < 0.05°.
    for preset in [Settings::paper(), Settings::default()] {
        let mut sum = 0.0;
        let mut n = 0.0;
        for roll in (-80..=80).step_by(20) {
            for pitch in (-80..=80).step_by(20) {
                for yaw in (0..360).step_by(50) {
                    let q = q_deg(roll as f64, pitch as f64, yaw as f64);
                    let seed = (roll * 1000 + pitch * 10 + yaw) as u64;
                    let e = rest_filter(&q, preset, 1000, seed).estimate().unwrap();
                    let err = e.quaternion().unwrap().angle_to(&q).to_degrees();
                    let sigma = e.tilt_std().hypot(e.heading_std().unwrap()).to_degrees();
                    assert!(
                        err < 0.2 && err < 6.0 * sigma,
                        "roll {roll} pitch {pitch} yaw {yaw}: {err}° (σ {sigma}°)"
                    );
                    sum += err;
                    n += 1.0;
                }
            }
        }
        assert!(sum / n < 0.05, "mean error {}°", sum / n);
    }
}

#[test]
fn constant_rate_rotation_is_propagated_exactly() {
    // ω constant in body axes: truth q_k = q_0 ⊗ exp(ω·k·dt). Gyro-only propagation must follow it
    // to rounding error, for large and for tiny rates (series branch of Φ).
    for (omega, preset) in [[0.3, -1.2, 2.5], [1e-10, 2e-10, -1e-10], [0.0, 0.0, 6.0]]
        .into_iter()
        .flat_map(|w| [(w, Settings::paper()), (w, Settings::default())])
    {
        let q0 = q_deg(10.0, 20.0, 30.0);
        let mut f = Dlkf::new(preset).unwrap();
        f.update_accel(accel_at_rest(&q0));
        f.update_mag(mag_reading(&q0));
        let dt = 0.01;
        let n = 1000;
        for _ in 0..n {
            assert_eq!(f.update_gyro(omega, dt).outcome, Outcome::Accepted);
        }
        let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        let step = Quaternion::from_axis_angle(omega, w * dt);
        let mut truth = q0;
        for _ in 0..n {
            truth = truth * step;
        }
        let e = f.estimate().unwrap();
        let err = e.quaternion().unwrap().angle_to(&truth);
        assert!(err < 1e-10, "ω {omega:?}: error {err} rad");
    }
}

#[test]
fn magnetic_stage_off_keeps_roll_and_pitch_bit_identical() {
    // A disturbed record: the field turns by 60° for a while. Roll/pitch with the stage on and
    // off must be the same to the last bit, and heading must be absent when off.
    let run = |mag_on: bool, preset: Settings<f64>| {
        let mut f = Dlkf::new(Settings {
            magnetic_stage: mag_on,
            ..preset
        })
        .unwrap();
        let mut rng = Rng::new(7);
        let mut out = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * 0.01;
            let q = q_deg(
                20.0 * (0.5 * t).sin(),
                10.0 * (0.3 * t).cos(),
                40.0 * t.sin(),
            );
            let disturbed = (1000..2000).contains(&k);
            let mut m = mag_reading(&q);
            if disturbed {
                m = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 1.0).rotate(m);
            }
            let gyro = [0.1 * (t).cos(), 0.05, -0.2 * (0.7 * t).sin()];
            let accel = add(accel_at_rest(&q), rng.gauss3(0.05));
            f.update(gyro, accel, Some(add(m, rng.gauss3(0.5))), 0.01);
            let e = f.estimate().unwrap();
            assert_eq!(e.heading().is_some(), mag_on);
            out.push((e.roll().to_bits(), e.pitch().to_bits()));
        }
        out
    };
    for preset in [Settings::paper(), Settings::default()] {
        assert_eq!(run(true, preset), run(false, preset));
    }
}

#[test]
fn switching_the_magnetic_stage_at_run_time() {
    for preset in [Settings::paper(), Settings::default()] {
        let q = q_deg(5.0, -5.0, 45.0);
        let mut f = rest_filter(&q, preset, 200, 1);
        assert!(f.estimate().unwrap().heading().is_some());
        f.set_magnetic_stage(false);
        assert!(f.estimate().unwrap().heading().is_none());
        let r = f.update_mag(mag_reading(&q));
        assert_eq!(r.outcome, Outcome::Rejected(Rejection::StageDisabled));
        f.set_magnetic_stage(true);
        assert_eq!(f.update_mag(mag_reading(&q)).outcome, Outcome::Initialised);
        let h = f.estimate().unwrap().heading().unwrap().to_degrees();
        assert!((h - 45.0).abs() < 0.1, "heading after re-enabling: {h}");
    }
}

#[test]
fn eq14_gate_rejects_a_field_of_the_wrong_norm_and_dip_gate_a_turned_field() {
    let q = q_deg(0.0, 0.0, 0.0);
    let mut f = rest_filter(&q, Settings::paper(), 100, 2);
    let m = mag_reading(&q);
    let strong = [m[0] * 1.2, m[1] * 1.2, m[2] * 1.2];
    let r = f.update_mag(strong);
    assert_eq!(r.outcome, Outcome::Rejected(Rejection::MagneticNorm));
    assert!(r.innovation.is_some());
    // same norm, dip turned from 45° to 25°: passes Eq 14, caught by the dip gate when enabled
    let turned = [
        50.0 * 25f64.to_radians().cos(),
        0.0,
        50.0 * 25f64.to_radians().sin(),
    ];
    assert_eq!(f.update_mag(turned).outcome, Outcome::Accepted);
    let dip_gate = MagGate {
        dip_threshold: Some(5f64.to_radians()),
        ..MagGate::paper()
    };
    let mut g = rest_filter(
        &q,
        Settings {
            mag_gate: Some(dip_gate),
            ..Settings::paper()
        },
        100,
        2,
    );
    assert_eq!(
        g.update_mag(turned).outcome,
        Outcome::Rejected(Rejection::MagneticDip)
    );
}

#[test]
fn adaptive_accelerometer_covariance_skips_high_accelerations() {
    let q = Quaternion::identity();
    let mut f = rest_filter(&q, Settings::paper(), 100, 3);
    let before = *f.state();
    let r = f.update_accel([0.0, 0.0, -9.80665 - 3.0]);
    assert_eq!(r.outcome, Outcome::Rejected(Rejection::AccelerationNorm));
    assert_eq!(f.state().gravity, before.gravity);
    assert_eq!(
        f.update_accel([0.3, 0.0, -9.80665]).outcome,
        Outcome::Accepted
    );
}

#[test]
fn method_a_and_b_agree_without_disturbance() {
    // Slow rotation, modest noise, no disturbance, λ = 1: the 6-state filter and the two 3-state
    // filters estimate the same orientation to within 0.05°.
    let mut a = Dlkf::new(Settings::paper()).unwrap();
    let mut b = Zhu::new(ZhuSettings {
        forgetting_factor: 1.0,
        ..ZhuSettings::default()
    })
    .unwrap();
    let mut rng = Rng::new(11);
    let mut truth = q_deg(10.0, -20.0, 30.0);
    let dt = 0.01;
    let mut worst: f64 = 0.0;
    for k in 0..6000 {
        let t = k as f64 * dt;
        let omega = [0.3 * (0.2 * t).sin(), 0.2 * (0.1 * t).cos(), 0.25];
        let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        truth = truth * Quaternion::from_axis_angle(omega, w * dt);
        let gyro = add(omega, rng.gauss3(2.157e-3));
        let accel = add(accel_at_rest(&truth), rng.gauss3(0.02));
        let mag = add(mag_reading(&truth), rng.gauss3(0.5));
        a.update(gyro, accel, Some(mag), dt);
        b.update(gyro, accel, Some(mag), dt);
        if k > 500 {
            let qa = a.estimate().unwrap().quaternion().unwrap();
            let qb = b.estimate().unwrap().quaternion().unwrap();
            worst = worst.max(qa.angle_to(&qb).to_degrees());
        }
    }
    assert!(worst < 0.05, "largest A–B difference {worst}°");
}

#[test]
fn f32_agrees_with_f64() {
    for (a, b) in [
        (
            Dlkf::<f64>::new(Settings::paper()),
            Dlkf::<f32>::new(Settings::paper()),
        ),
        (
            Dlkf::<f64>::new(Settings::default()),
            Dlkf::<f32>::new(Settings::default()),
        ),
    ] {
        f32_agrees_with_f64_for(a.unwrap(), b.unwrap());
    }
}

fn f32_agrees_with_f64_for(mut a: Dlkf<f64>, mut b: Dlkf<f32>) {
    let mut rng = Rng::new(5);
    let mut truth = q_deg(-30.0, 15.0, 200.0);
    let mut worst: f64 = 0.0;
    for k in 0..20_000 {
        let t = k as f64 * 0.01;
        let omega = [0.5 * (0.3 * t).sin(), -0.4 * (0.2 * t).cos(), 0.3];
        let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        truth = truth * Quaternion::from_axis_angle(omega, w * 0.01);
        let gyro = add(omega, rng.gauss3(2.157e-3));
        let accel = add(accel_at_rest(&truth), rng.gauss3(0.02));
        let mag = add(mag_reading(&truth), rng.gauss3(0.5));
        a.update(gyro, accel, Some(mag), 0.01);
        b.update(
            gyro.map(|v| v as f32),
            accel.map(|v| v as f32),
            Some(mag.map(|v| v as f32)),
            0.01,
        );
        let qa = a.estimate().unwrap().quaternion().unwrap();
        let q32 = b.estimate().unwrap().quaternion().unwrap();
        let qb = Quaternion::new(q32.w as f64, q32.x as f64, q32.y as f64, q32.z as f64);
        worst = worst.max(qa.angle_to(&qb).to_degrees());
    }
    // f32 keeps ~7 digits; with the default's smaller gains (longer memory) rounding accumulates
    // to ~0.01°, two orders below the filter's accuracy.
    assert!(
        worst < 0.02,
        "largest f32–f64 difference {worst}° with {:?}",
        a.settings()
    );
}

#[test]
fn paper_literal_process_noise_is_larger_by_one_over_dt_squared() {
    let q = q_deg(10.0, 10.0, 10.0);
    let lit = Settings {
        process_noise: ProcessNoiseModel::PaperLiteral,
        ..Settings::paper()
    };
    let mut a = rest_filter(&q, Settings::paper(), 1, 1);
    let mut b = rest_filter(&q, lit, 1, 1);
    let pa0 = a.state().gravity.unwrap().kf.covariance;
    let pb0 = b.state().gravity.unwrap().kf.covariance;
    a.update_gyro([0.0; 3], 0.01);
    b.update_gyro([0.0; 3], 0.01);
    let qa = a.state().gravity.unwrap().kf.covariance[0][0] - pa0[0][0];
    let qb = b.state().gravity.unwrap().kf.covariance[0][0] - pb0[0][0];
    assert!((qb / qa - 1e4).abs() < 1e-6 * 1e4, "ratio {}", qb / qa);
}

#[test]
fn non_uniform_sampling_uses_each_dt() {
    // The same rotation sampled at irregular intervals (1–19 ms) integrates to the same attitude.
    for preset in [Settings::paper(), Settings::default()] {
        let q0 = Quaternion::identity();
        let mut f = Dlkf::new(preset).unwrap();
        f.update_accel(accel_at_rest(&q0));
        let omega = [0.0, 0.0, 1.0];
        let mut t = 0.0;
        let mut k = 0u32;
        while t < 3.0 {
            let dt = 0.001 * (1 + (k * 7) % 19) as f64;
            f.update_gyro(omega, dt);
            t += dt;
            k += 1;
        }
        f.update_mag(mag_reading(&Quaternion::identity()));
        let g = f.estimate().unwrap().gravity();
        assert!(
            (g[2] - 9.80665).abs() < 1e-9,
            "gravity unchanged by a yaw rotation: {g:?}"
        );
        let gyro_time: f64 = f.state().time;
        assert!((gyro_time - t).abs() < 1e-12);
    }
}

/// Accelerometer and magnetometer readings of a sensor at rest and level that drift slowly, with
/// a magnetic disturbance: the field turned by 30° about the vertical for 6–10 s (the heading gate
/// rejects it), then 20 % stronger from 11 s (the norm gate rejects it; a new-field candidate).
fn drifting_reading(t: f64) -> ([f64; 3], [f64; 3]) {
    let a = [0.2 * (0.7 * t).sin(), 0.1 * (0.3 * t).cos(), -9.80665];
    let (n, e) = (20.0 + 0.5 * (0.5 * t).sin(), 0.3 * (0.2 * t).cos());
    let turn = if (6.0..10.0).contains(&t) {
        30f64.to_radians()
    } else {
        0.0
    };
    let scale = if t >= 11.0 { 1.2 } else { 1.0 };
    let (c, s) = (turn.cos(), turn.sin());
    (
        a,
        [
            scale * (c * n - s * e),
            scale * (s * n + c * e),
            scale * 40.0,
        ],
    )
}

/// Asserts that two filters' measurement-side memories (low-passes, timers, learned references)
/// and estimates agree.
fn assert_same_time_constants(slow: &Dlkf<f64>, fast: &Dlkf<f64>, t: f64) {
    let (s, f) = (slow.state(), fast.state());
    let close = |x: f64, y: f64, what: &str| {
        assert!(
            (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
            "t = {t} s, {what}: {x} vs {y}"
        );
    };
    assert_eq!(s.time, f.time);
    let (gs, gf) = (s.gravity.unwrap(), f.gravity.unwrap());
    for i in 0..3 {
        close(gs.filtered[i], gf.filtered[i], "accelerometer low-pass");
        close(gs.kf.vector[i], gf.kf.vector[i], "gravity estimate");
        let (rs, rf) = (s.rest.accel_lowpass.unwrap(), f.rest.accel_lowpass.unwrap());
        close(rs[i], rf[i], "rest detector low-pass");
    }
    close(gs.consistent_time, gf.consistent_time, "consistency timer");
    close(s.rest.steady_time, f.rest.steady_time, "rest timer");
    let (ms, mf) = (s.magnetic.unwrap(), f.magnetic.unwrap());
    for i in 0..3 {
        close(ms.filtered[i], mf.filtered[i], "magnetometer gate low-pass");
    }
    close(ms.reference_norm, mf.reference_norm, "learned field norm");
    close(ms.reference_dip, mf.reference_dip, "learned dip");
    close(
        ms.heading_rejected_time,
        mf.heading_rejected_time,
        "heading gate timer",
    );
    close(ms.candidate.norm, mf.candidate.norm, "new-field candidate");
    close(
        ms.candidate.steady_time,
        mf.candidate.steady_time,
        "new-field timer",
    );
    let (
        FieldState::Heading {
            vector: vs,
            heading_variance: ps,
        },
        FieldState::Heading {
            vector: vf,
            heading_variance: pf,
        },
    ) = (ms.field, mf.field)
    else {
        panic!("the default uses the heading model");
    };
    for i in 0..3 {
        close(vs[i], vf[i], "field estimate");
    }
    close(ps, pf, "heading variance");
}

#[test]
fn sensors_slower_than_the_gyro_keep_their_time_constants() {
    // A 32 Hz gyro with every sample, and a 128 Hz gyro with an accelerometer sample after every
    // fourth step and the magnetometer either after every fourth step too, or after every step
    // holding its value for four steps (BROAD's magnetometer repeats its value; repeated samples are
    // skipped). Binary time steps keep both clocks exact. The low-passes, gates, timers and
    // start-up gains run in seconds, so the two filters must agree at every second, through the
    // start-up phase and the disturbances; with the gyro step as their time step the 128 Hz
    // filter's would run four times slower.
    for held in [false, true] {
        let mut slow = Dlkf::<f64>::new(Settings::default()).unwrap();
        let mut fast = Dlkf::<f64>::new(Settings::default()).unwrap();
        let (mut previous, mut longest_rejection) = (None, 0.0f64);
        for k in 0..512 {
            let t = k as f64 / 32.0;
            let (a, m) = drifting_reading(t);
            slow.update([0.0; 3], a, Some(m), 1.0 / 32.0);
            for _ in 0..3 {
                fast.update_gyro([0.0; 3], 1.0 / 128.0);
                if let (true, Some(m)) = (held, previous) {
                    let report = fast.update_mag(m);
                    assert_eq!(report.outcome, Outcome::Rejected(Rejection::RepeatedSample));
                }
            }
            fast.update([0.0; 3], a, Some(m), 1.0 / 128.0);
            previous = Some(m);
            if k % 32 == 31 {
                assert_same_time_constants(&slow, &fast, t);
            }
            let m = slow.state().magnetic.unwrap();
            longest_rejection = longest_rejection.max(m.heading_rejected_time);
        }
        // the disturbances did exercise the heading gate's and the new field's timers
        let m = slow.state().magnetic.unwrap();
        assert!(longest_rejection > 1.0, "{longest_rejection}");
        assert!(m.candidate.steady_time > 4.0, "{m:?}");
        assert!(slow.at_rest() && fast.at_rest());
    }
}

#[test]
fn state_can_be_saved_and_restored() {
    for preset in [Settings::paper(), Settings::default()] {
        let q = q_deg(3.0, 4.0, 5.0);
        let mut f = rest_filter(&q, preset, 300, 9);
        let saved = *f.state();
        let mut g = f.clone();
        for _ in 0..50 {
            g.update(
                [0.01, 0.0, 0.0],
                accel_at_rest(&q),
                Some(mag_reading(&q)),
                0.01,
            );
        }
        g.set_state(&saved).unwrap();
        assert_eq!(*g.state(), saved);
        assert_eq!(g.estimate(), f.estimate());
        let mut bad = saved;
        bad.gravity.as_mut().unwrap().kf.covariance[0][1] = 1.0; // not symmetric
        assert!(f.set_state(&bad).is_err());
        assert_eq!(*f.state(), saved);
        // a negative time would make a low-pass gain negative
        for negative in [
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().since_sample = -1.0,
            |s: &mut dlkf::State<f64>| s.magnetic.as_mut().unwrap().since_sample = -1.0,
            |s: &mut dlkf::State<f64>| s.rest.steady_time = -1.0,
            |s: &mut dlkf::State<f64>| s.magnetic.as_mut().unwrap().heading_rejected_time = -1e300,
        ] {
            let mut bad = saved;
            negative(&mut bad);
            assert!(f.set_state(&bad).is_err());
            assert_eq!(*f.state(), saved);
        }
        // states that would leave the filter without a direction or with a covariance that is
        // not positive definite
        let indefinite = [[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]];
        for broken in [
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().kf.vector = [0.0; 3],
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().kf.vector[2] = f64::MAX,
            // its square underflows to zero: no direction the filter can compute
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().kf.vector = [1e-170, 0.0, 0.0],
            // too short to be an estimate (the uncertainty is capped at the vector's length):
            // under a tenth of g, and a field under a thousandth of the gate's reference
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().kf.vector = [0.5, 0.0, 0.0],
            |s: &mut dlkf::State<f64>| match &mut s.magnetic.as_mut().unwrap().field {
                FieldState::Vector(k) => k.vector = [1e-160, 0.0, 0.0],
                FieldState::Heading { vector, .. } => *vector = [0.02, 0.0, 0.0],
            },
            |s: &mut dlkf::State<f64>| {
                s.gravity.as_mut().unwrap().kf.covariance =
                    [[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]]
            },
            |s: &mut dlkf::State<f64>| {
                s.gravity.as_mut().unwrap().kf.covariance = [[f64::MAX; 3]; 3]
            },
            |s: &mut dlkf::State<f64>| s.magnetic.as_mut().unwrap().reference_norm = -1.0,
            |s: &mut dlkf::State<f64>| s.magnetic.as_mut().unwrap().reference_dip = 10.0,
            |s: &mut dlkf::State<f64>| s.gravity = None, // a field without gravity
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().lowpass_norm_deviation = -1.0,
            |s: &mut dlkf::State<f64>| {
                s.gravity.as_mut().unwrap().lowpass_norm_deviation = f64::INFINITY;
            },
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().sustained_time = -1.0,
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().rest_norm = Some(0.0),
            |s: &mut dlkf::State<f64>| s.gravity.as_mut().unwrap().rest_norm = Some(f64::NAN),
            // the heading model's field vector too (it was accepted, and heading never came back)
            |s: &mut dlkf::State<f64>| match &mut s.magnetic.as_mut().unwrap().field {
                FieldState::Vector(k) => k.vector = [0.0; 3],
                FieldState::Heading { vector, .. } => *vector = [0.0; 3],
            },
            // or one whose square underflows to zero (the heading never came back either)
            |s: &mut dlkf::State<f64>| match &mut s.magnetic.as_mut().unwrap().field {
                FieldState::Vector(k) => k.vector = [1e-170, 0.0, 0.0],
                FieldState::Heading { vector, .. } => *vector = [1e-170, 0.0, 0.0],
            },
        ] {
            let mut bad = saved;
            broken(&mut bad);
            assert!(f.set_state(&bad).is_err(), "{:?}", bad.gravity);
            assert_eq!(*f.state(), saved);
        }
        if let Some(FieldState::Vector(s)) = saved.magnetic.map(|m| m.field) {
            let mut bad = saved;
            let field = |b: &mut dlkf::State<f64>| match &mut b.magnetic.as_mut().unwrap().field {
                FieldState::Vector(s) => s.covariance = indefinite,
                FieldState::Heading { .. } => unreachable!(),
            };
            field(&mut bad);
            assert!(f.set_state(&bad).is_err());
            assert!(s.covariance != indefinite);
        }
        // a huge field (its square overflows) that the filter itself lengthened is no error
        if preset.magnetic_model != dlkf::MagneticModel::Vector {
            let mut g = dlkf::Dlkf::new(preset).unwrap();
            g.update_accel([0.0, 0.0, 9.81]);
            g.update_mag([1.2e154, 0.0, 0.0]);
            g.update_gyro([0.0; 3], 0.01);
            g.update_accel([0.0, 0.0, 9.81]);
            g.update_mag([0.0, 1.2e154, 0.0]);
            assert!(g.state().is_valid());
            assert!(dlkf::Dlkf::new(preset)
                .unwrap()
                .set_state(g.state())
                .is_ok());
        }
        // every state the filter makes from a huge or a tiny field can be restored (the vector
        // model's covariance reaches 4.65e290 with a field of 1e150, whose square overflowed in
        // the check; a field of 1.5e-154 is corrected to a vector whose square is subnormal)
        for size in [1e150, 1.5e-154] {
            let mut g = dlkf::Dlkf::new(preset).unwrap();
            for k in 0..200 {
                let turn = if k % 2 == 0 {
                    [0.0, 0.0, 0.01]
                } else {
                    [0.02, -0.01, 0.0]
                };
                g.update(
                    turn,
                    [0.0, 0.0, 9.81],
                    Some([size, 0.3 * size, 0.8 * size]),
                    0.01,
                );
                assert!(g.state().is_valid(), "{size}: {:?}", g.state().magnetic);
                let restored = dlkf::Dlkf::new(preset).unwrap().set_state(g.state());
                assert!(restored.is_ok(), "{size}: {:?}", g.state().magnetic);
            }
        }
        // a state that does not fit the settings: the other magnetic model, or the stage off
        let other = if preset.magnetic_model == dlkf::MagneticModel::Vector {
            Settings::default()
        } else {
            Settings::paper()
        };
        assert!(dlkf::Dlkf::new(other).unwrap().set_state(&saved).is_err());
        let off = Settings {
            magnetic_stage: false,
            ..preset
        };
        assert!(dlkf::Dlkf::new(off).unwrap().set_state(&saved).is_err());
        // a bias std whose variance overflows
        assert!(f.set_bias([0.0; 3], 1e200).is_err());
        assert!(f.set_bias([0.0; 3], 1e100).is_ok());
        f.reset();
        assert!(f.estimate().is_none());
    }
}

/// The field `validate` names for settings it refuses, `None` for valid ones.
fn refused<T: dlkf::Real>(s: Settings<T>) -> Option<&'static str> {
    Dlkf::new(s).err().map(|e| e.field)
}

/// Asserts that the settings `with(value)` are refused, naming `field`, exactly for the values
/// of `cases` marked `false`.
fn assert_refused_unless<T: dlkf::Real + core::fmt::Display>(
    field: &str,
    cases: &[(T, bool)],
    with: impl Fn(T) -> Settings<T>,
) {
    for &(value, ok) in cases {
        assert_eq!(
            refused(with(value)),
            (!ok).then_some(field),
            "{field} {value}"
        );
    }
}

#[test]
fn invalid_settings_are_refused_with_the_field_name() {
    let s = Settings::<f64> {
        accel_noise_std: -1.0,
        ..Settings::default()
    };
    assert_eq!(Dlkf::new(s).unwrap_err().field, "accel_noise_std");
    for declination in [1e308, -3.2, f64::NAN] {
        let s = Settings::<f64> {
            declination,
            ..Settings::default()
        };
        assert_eq!(Dlkf::new(s).unwrap_err().field, "declination");
    }
    let s = Settings::<f64> {
        declination: -std::f64::consts::PI,
        ..Settings::default()
    };
    assert!(Dlkf::new(s).is_ok());
    let s = Settings::<f64> {
        gyro_noise_density: [1e-4, f64::NAN, 1e-4],
        ..Settings::default()
    };
    assert_eq!(Dlkf::new(s).unwrap_err().field, "gyro_noise_density");
    // a standard deviation enters as its square, which must be a finite normal float
    for (std, ok) in [
        (1e200, false),
        (1e-160, false),
        (1e150, true),
        (1e-150, true),
    ] {
        // (without the consistency gate, whose `reject_above` must be ≥ accel_noise_std)
        let s = Settings::<f64> {
            accel_noise_std: std,
            accel_consistency: None,
            ..Settings::default()
        };
        assert_eq!(Dlkf::new(s).is_ok(), ok, "accel_noise_std {std}");
    }
    let s = Settings::<f64> {
        accel_noise_std: 1e200,
        ..Settings::default()
    };
    assert_eq!(
        Dlkf::new(s).unwrap_err().to_string(),
        "setting `accel_noise_std` must be finite and > 0 (m/s²), within 1.5e-154 … 1.3e154 \
         in f64, 1.1e-19 … 1.8e19 in f32 (its square a finite normal float)"
    );
    let cases = [
        (1e20_f32, false),
        (1e-20, false),
        (1e18, true),
        (1e-18, true),
    ];
    assert_refused_unless("mag_noise_std", &cases, |std| Settings::<f32> {
        mag_noise_std: std,
        ..Settings::default()
    });
    let s = Settings::<f64> {
        startup: Some(dlkf::Startup {
            gravity_std: 1e-155,
            ..dlkf::Startup::default()
        }),
        ..Settings::default()
    };
    assert_eq!(Dlkf::new(s).unwrap_err().field, "startup.gravity_std");
    let s = Settings::<f64> {
        rest_bias: Some(dlkf::RestBias {
            random_walk: 1e-160,
            ..dlkf::RestBias::default()
        }),
        ..Settings::default()
    };
    assert_eq!(
        Dlkf::new(s).unwrap_err().to_string(),
        "setting `rest_bias.random_walk` must be finite and > 0 (rad/s/√s), within 1.5e-154 … \
         1.3e154 in f64, 1.1e-19 … 1.8e19 in f32 (its square a finite normal float)"
    );
    // the largest valid noise std: the measurements are (correctly) given no weight, and
    // nothing fails numerically
    let s = Settings::<f64> {
        accel_noise_std: 1e150,
        accel_adaptation: None,
        ..Settings::paper()
    };
    let mut f = Dlkf::new(s).unwrap();
    f.update_accel([0.0, 0.0, -9.81]);
    for _ in 0..10 {
        f.update_gyro([0.0; 3], 0.01);
        let r = f.update_accel([0.5, 0.0, -9.81]);
        assert_eq!(r.outcome, Outcome::Accepted);
    }
    let g = f.estimate().unwrap().gravity();
    assert!(g[0].abs() < 1e-300 && g[1] == 0.0 && g[2] == 9.81, "{g:?}");
    let c = AccelConsistency::<f64>::default();
    for (bad, field) in [
        (
            AccelConsistency { width: 0.0, ..c },
            "accel_consistency.width",
        ),
        (
            AccelConsistency {
                min_duration: 0.0,
                ..c
            },
            "accel_consistency.min_duration",
        ),
        (
            AccelConsistency {
                lowpass_std: f64::NAN,
                ..c
            },
            "accel_consistency.lowpass_std",
        ),
        (
            AccelConsistency {
                norm_gate_time: -1.0,
                ..c
            },
            "accel_consistency.norm_gate_time",
        ),
        (
            AccelConsistency {
                reject_above: f64::INFINITY,
                ..c
            },
            "accel_consistency.reject_above",
        ),
    ] {
        let s = Settings {
            accel_consistency: Some(bad),
            ..Settings::default()
        };
        assert_eq!(Dlkf::new(s).unwrap_err().field, field);
    }
    // without the low-pass the bypass has nothing to bypass: valid, and no effect
    let no_lowpass = Settings {
        accel_lowpass_time: None,
        ..Settings::default()
    };
    let both_off = Settings {
        accel_consistency: None,
        ..no_lowpass
    };
    let (mut a, mut b) = (Dlkf::new(no_lowpass).unwrap(), Dlkf::new(both_off).unwrap());
    let mut rng = Rng::new(3);
    for _ in 0..500 {
        let (g, acc) = (rng.gauss3(0.01), add([0.0, 0.0, -9.81], rng.gauss3(0.3)));
        a.update(g, acc, None, 0.01);
        b.update(g, acc, None, 0.01);
    }
    assert_eq!(
        a.state().gravity.map(|g| g.kf),
        b.state().gravity.map(|g| g.kf)
    );
    // below 0.5 the covariance more than doubles per step (1e-45 in f32, a subnormal, passed)
    for (l, ok) in [
        (1.5, false),
        (0.4, false),
        (1e-45, false),
        (0.5, true),
        (1.0, true),
    ] {
        let z = ZhuSettings::<f32> {
            forgetting_factor: l,
            ..ZhuSettings::default()
        };
        let e = Zhu::new(z).err().map(|e| e.field);
        assert_eq!(e, (!ok).then_some("forgetting_factor"), "λ = {l}");
    }
}

/// Settings that validated but let no measurement through are refused: a norm rule that
/// rejects every sample, or a glitch limit below what initialises the filter.
#[test]
fn settings_that_would_reject_every_sample_are_refused() {
    let s = Settings::<f64> {
        accel_adaptation: Some(dlkf::AccelAdaptation {
            inflate_above: 0.0,
            reject_above: 0.0,
            ..dlkf::AccelAdaptation::default()
        }),
        ..Settings::paper()
    };
    assert_eq!(
        Dlkf::new(s).unwrap_err().field,
        "accel_adaptation.reject_above"
    );
    // a limit that rejects nearly every accelerometer sample at rest (below σ_a/10), or every
    // rotation; and magnetometer gates narrower than any magnetometer's noise
    let cases = [(1e-300, false), (0.0019, false), (0.002, true)];
    assert_refused_unless("accel_adaptation.reject_above", &cases, |reject_above| {
        let adaptation = dlkf::AccelAdaptation {
            inflate_above: 0.0,
            reject_above,
            ..dlkf::AccelAdaptation::default()
        };
        Settings::<f64> {
            accel_adaptation: Some(adaptation),
            ..Settings::paper()
        }
    });
    assert_refused_unless("accel_consistency.reject_above", &cases, |reject_above| {
        let consistency = dlkf::AccelConsistency {
            reject_above,
            ..dlkf::AccelConsistency::default()
        };
        Settings::<f64> {
            accel_consistency: Some(consistency),
            ..Settings::default()
        }
    });
    for (field, norm, dip, ratio) in [
        ("mag_gate.norm_threshold", 1e-300, 0.07, 1000.0),
        ("mag_gate.dip_threshold", 0.05, 1e-300, 1000.0),
        ("mag_gate.glitch_ratio", 0.05, 0.07, 9.0),
    ] {
        let gate = dlkf::MagGate {
            norm_threshold: norm,
            dip_threshold: Some(dip),
            glitch_ratio: Some(ratio),
            ..dlkf::MagGate::default()
        };
        let s = Settings::<f64> {
            mag_gate: Some(gate),
            ..Settings::default()
        };
        assert_eq!(Dlkf::new(s).unwrap_err().field, field);
    }
    let cases = [(1e-300, false), (0.09, false), (0.1, true)];
    assert_refused_unless("accel_adaptation.max_rate", &cases, |max_rate| {
        let adaptation = dlkf::AccelAdaptation {
            max_rate: Some(max_rate),
            ..dlkf::AccelAdaptation::default()
        };
        Settings::<f64> {
            accel_adaptation: Some(adaptation),
            ..Settings::paper()
        }
    });
    let cases = [
        (1e-300, false),
        (1.9, false),
        (f64::NAN, false),
        (2.0, true),
    ];
    assert_refused_unless("gyro_max_rate", &cases, |max| Settings::<f64> {
        gyro_max_rate: Some(max),
        ..Settings::default()
    });
    for (field, deviation, averaging, gyro_only) in [
        ("accel_lowpass_norm_gate.max_deviation", 0.0, 1.0, 60.0),
        (
            "accel_lowpass_norm_gate.averaging_time",
            0.7,
            f64::NAN,
            60.0,
        ),
        ("accel_lowpass_norm_gate.max_skip_time", 0.7, 1.0, -1.0),
    ] {
        let gate = dlkf::LowpassNormGate {
            max_deviation: deviation,
            averaging_time: averaging,
            max_skip_time: gyro_only,
        };
        let s = Settings::<f64> {
            accel_lowpass_norm_gate: Some(gate),
            ..Settings::default()
        };
        assert_eq!(refused(s), Some(field));
    }
    let cases = [
        (0.0, false),
        (-1.0, false),
        (f64::NAN, false),
        (f64::INFINITY, false),
        (1e-300, true),
    ];
    assert_refused_unless("max_time_step", &cases, |max| Settings::<f64> {
        max_time_step: Some(max),
        ..Settings::default()
    });
    let cases = [(1.4, false), (f64::INFINITY, false), (1.5, true)];
    assert_refused_unless("accel_max_g", &cases, |max| Settings::<f64> {
        accel_max_g: Some(max),
        ..Settings::default()
    });
}

/// The same samples give bit-identical states whichever way the filter is called: the
/// convenience `update` directly, through `&mut dyn OrientationFilter`, or as the three separate
/// calls. (A guard against the compiler: with rustc 1.95 / LLVM 22, forcing the inlining of the
/// magnetic time update gave a different gravity estimate through `dyn` dispatch, in builds with
/// overflow checks only; this test failed then. The hot path has no `unsafe`.)
#[test]
fn every_way_of_calling_the_filter_gives_the_same_state() {
    for preset in [Settings::default(), Settings::paper()] {
        let mut direct = Dlkf::new(preset).unwrap();
        let mut dynamic = Dlkf::new(preset).unwrap();
        let mut separate = Dlkf::new(preset).unwrap();
        let mut rng = Rng::new(11);
        let mut truth = q_deg(5.0, -3.0, 120.0);
        for k in 0..3000 {
            let t = k as f64 * 0.0035;
            let omega = [0.8 * (1.1 * t).sin(), -0.6 * (0.7 * t).cos(), 0.4];
            let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
            truth = truth * Quaternion::from_axis_angle(omega, w * 0.0035);
            let gyro = add(omega, rng.gauss3(0.002));
            let accel = add(accel_at_rest(&truth), rng.gauss3(0.05));
            let mag = add(mag_reading(&truth), rng.gauss3(0.7));
            let mag = (k % 3 == 0).then_some(mag);
            direct.update(gyro, accel, mag, 0.0035);
            let d: &mut dyn OrientationFilter<f64> = &mut dynamic;
            d.update(gyro, accel, mag, 0.0035);
            separate.update_gyro(gyro, 0.0035);
            separate.update_accel(accel);
            if let Some(m) = mag {
                separate.update_mag(m);
            }
            assert_eq!(direct.state(), dynamic.state(), "dyn differs at sample {k}");
            assert_eq!(
                direct.state(),
                separate.state(),
                "separate calls differ at sample {k}"
            );
        }
    }
}

/// The paper's or the default settings on a rotating record with the magnetometer readings (and
/// their 0.05 µT noise) multiplied by `scale` (1e-6: tesla, 1e3: nanotesla): every sample is
/// accepted and the heading is that of the same record in µT. The Kalman gain does not depend on
/// the unit, but `det(P + rI)` grows with its cube and left the `f32` range in tesla (the paper's
/// vector model rejected every sample as numerical).
fn heading_in_unit<T: dlkf::Real>(paper: bool, scale: f64) -> Vec<f64> {
    let preset = if paper {
        Settings::paper()
    } else {
        Settings::default()
    };
    let settings = Settings {
        mag_noise_std: T::lit(0.05 * scale),
        initial_mag_std: T::lit(0.5 * scale),
        ..preset
    };
    let mut f = Dlkf::<T>::new(settings).unwrap();
    let mut rng = Rng::new(8);
    let mut truth = q_deg(10.0, -20.0, 30.0);
    let mut headings = Vec::new();
    for k in 0..3_000 {
        let t = k as f64 * 0.01;
        let omega = [0.3 * (0.5 * t).sin(), 0.2, -0.6 * (0.3 * t).cos()];
        let w = (omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2]).sqrt();
        truth = truth * Quaternion::from_axis_angle(omega, w * 0.01);
        let gyro = add(omega, rng.gauss3(2.157e-3));
        let accel = add(accel_at_rest(&truth), rng.gauss3(0.02));
        let mag = add(mag_reading(&truth), rng.gauss3(0.05)).map(|v| T::lit(v * scale));
        let report = f.update(gyro.map(T::lit), accel.map(T::lit), Some(mag), T::lit(0.01));
        let outcome = report.mag.unwrap().outcome;
        assert!(
            matches!(outcome, Outcome::Accepted | Outcome::Initialised),
            "sample {k}, readings × {scale} (unit {} µT): {outcome:?} with {:?}",
            1.0 / scale,
            f.settings().magnetic_model
        );
        headings.push(
            f.estimate()
                .unwrap()
                .heading()
                .unwrap()
                .to_f64()
                .to_degrees(),
        );
    }
    headings
}

#[test]
fn the_magnetometer_unit_does_not_matter() {
    for paper in [true, false] {
        let reference = heading_in_unit::<f64>(paper, 1.0);
        let largest_difference = |headings: Vec<f64>| {
            let d = headings.iter().zip(&reference);
            d.map(|(a, b)| wrap_deg(a - b).abs()).fold(0.0, f64::max)
        };
        // f32 in µT itself, tesla, nanotesla and counts of 1e-4 µT: measured 0.6e-4 … 0.9e-4°
        // in every unit (2026-12-24, with the f32 covariance floor), f32's own rounding
        for scale in [1.0, 1e-6, 1e3, 1e4] {
            let d = largest_difference(heading_in_unit::<f32>(paper, scale));
            assert!(
                d < 1e-3,
                "f32, readings × {scale}, paper {paper}: heading differs by {d}°"
            );
        }
        for scale in [1e-6, 1e-60, 1e60] {
            let d = largest_difference(heading_in_unit::<f64>(paper, scale));
            assert!(
                d < 1e-9,
                "f64, readings × {scale}, paper {paper}: heading differs by {d}°"
            );
        }
    }
}
