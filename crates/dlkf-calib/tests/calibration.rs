//! Calibration fits on simulated recordings (dlkf-sim) with known errors (see `common`).
//!
//! Noise: magnetometer σ_m = 0.25 µT per axis on a 50 µT field, accelerometer σ_a = 0.02 m/s²,
//! gyro σ_g = 0.003 rad/s, all per sample at 100 Hz; 30 random poses held 2 s each, joined by
//! 1.5 s constant-rate rotations (≈ 10 500 samples). Tolerances are derived in each test.

mod common;

use common::*;
use dlkf::{Calibration, OrientationFilter};
use dlkf_calib::*;
use nalgebra::{Matrix3, Vector3};

/// The correction that exactly undoes `m_raw = A m + b`, scaled by `det(A)^{1/3}` (the fit
/// keeps `det M = 1`).
fn ideal_matrix(a: &Matrix3<f64>) -> Matrix3<f64> {
    a.try_inverse().unwrap() * a.determinant().cbrt()
}

/// Hard iron, soft iron, field magnitude and dip are recovered.
///
/// Offset: for N radial residuals of σ_m over well-spread directions each axis has
/// σ_b ≈ σ_m·√(3/N) ≈ 0.004 µT; tolerance on the 3-D error 8·√3·σ_b ≈ 0.06 µT.
/// Matrix: relative error ≈ (σ_m/‖h‖)·√(9/N) ≈ 1.5e-4 (shape) plus the alignment error
/// ≈ σ_m/(‖h‖√(200·30)) ≈ 7e-5 rad; tolerance 1e-3. Dip: per-pose scatter ≈ 5e-4 rad, over 30
/// poses ≈ 1e-4 rad; tolerance 0.03° (5e-4 rad). Field norm: relative 1e-3.
#[test]
fn mag_ellipsoid_and_alignment_recover_the_truth() {
    let e = Errors::mag_only();
    let samples = standard_record(&e, 1);
    let n = samples.len() as f64;
    let fit = fit_mag(&samples, None, &MagSettings::default()).expect("fit");
    assert_eq!(fit.model, MagModel::Ellipsoid);
    assert_eq!(fit.fallback, None);
    let sigma_b = e.sigma_mag * (3.0 / n).sqrt();
    let off = (Vector3::from(fit.calibration.offset) - e.mag_b).norm();
    println!("offset error {off:.4} µT");
    assert!(off < 8.0 * 3f64.sqrt() * sigma_b, "offset error {off} µT");
    let m_err = rel_err(&fit.calibration.matrix, &ideal_matrix(&e.mag_a));
    assert!(m_err < 1e-3, "matrix relative error {m_err}");
    let true_norm = field_ned().norm() * e.mag_a.determinant().cbrt();
    assert!(
        (fit.field_norm / true_norm - 1.0).abs() < 1e-3,
        "norm {}",
        fit.field_norm
    );
    let dip = fit.dip().expect("aligned");
    assert!(
        (dip - 60f64.to_radians()).abs() < 5e-4,
        "dip {}°",
        dip.to_degrees()
    );
    assert!(
        fit.quality.coverage > 0.8,
        "coverage {}",
        fit.quality.coverage
    );
    assert!(
        fit.quality.condition < 10.0,
        "condition {}",
        fit.quality.condition
    );
}

/// The corrected norm spread is at the noise floor: the radial noise is σ_m (scaled by the
/// correction, within ±15 %), so the bound is 1.2·σ_m; raw spread is more than 40× that.
#[test]
fn corrected_norm_spread_drops_to_the_noise() {
    let e = Errors::mag_only();
    let fit = fit_mag(&standard_record(&e, 3), None, &MagSettings::default()).unwrap();
    let q = fit.quality;
    assert!(q.after.std < 1.2 * e.sigma_mag, "after {:?}", q.after);
    assert!(
        q.before.std > 40.0 * 1.2 * e.sigma_mag,
        "before {:?}",
        q.before
    );
}

/// Accelerometer with offsets, scale and (symmetric) cross-axis errors, 30 poses → Full model.
/// Pose means average 200 samples: σ ≈ 0.02/√200 = 1.4e-3 m/s² per axis; 9 parameters from 30
/// poses: offset σ ≈ 1.4e-3·√(3·9/30)... ≈ 1.5e-3 m/s²; tolerance 0.01 m/s² on the 3-D error.
/// Matrix: ≈ 1.5e-3/g ≈ 1.5e-4 relative; tolerance 1e-3.
#[test]
fn accel_multi_pose_recovers_offsets_scales_and_cross_axis() {
    let e = Errors::typical();
    let fit = fit_accel(&standard_record(&e, 5), &AccelSettings::default()).expect("fit");
    assert_eq!(fit.model, AccelModel::Full);
    assert_eq!(fit.segments.len(), 30);
    let off = (Vector3::from(fit.calibration.offset) - e.acc_b).norm();
    assert!(off < 0.01, "offset error {off} m/s²");
    let m_err = rel_err(&fit.calibration.matrix, &e.acc_k.try_inverse().unwrap());
    assert!(m_err < 1e-3, "matrix error {m_err}");
    assert!((fit.quality.after.mean - G).abs() < 2e-3);
    assert!(fit.quality.after.std < 5e-3, "{:?}", fit.quality.after);
    assert!(fit.quality.before.std > 0.05, "{:?}", fit.quality.before);
}

/// Six-position calibration (each axis up and down) with a diagonal error: `Auto` falls back to
/// the diagonal model (too few poses for cross-axis terms) and recovers offsets and scales.
/// Six exact equations for six unknowns: error ≈ pose noise 1.4e-3 m/s²; tolerance 0.01.
#[test]
fn accel_six_position_gives_offsets_and_scales() {
    let e = Errors {
        acc_k: Matrix3::from_diagonal(&Vector3::new(1.02, 0.985, 1.01)),
        ..Errors::typical()
    };
    let poses = [
        [0.0, 0.0, 0.0],
        [180.0, 0.0, 0.0],
        [90.0, 0.0, 0.0],
        [-90.0, 0.0, 0.0],
        [0.0, 90.0, 0.0],
        [0.0, -90.0, 0.0],
    ];
    let (samples, _) = record(&poses, 3.0, 2.0, &e, 7);
    let fit = fit_accel(&samples, &AccelSettings::default()).expect("fit");
    assert_eq!(fit.model, AccelModel::Diagonal);
    assert!(matches!(
        fit.fallback,
        Some(CalibError::TooFew { needed: 9, .. })
    ));
    let off = (Vector3::from(fit.calibration.offset) - e.acc_b).norm();
    assert!(off < 0.01, "offset error {off}");
    let m_err = rel_err(&fit.calibration.matrix, &e.acc_k.try_inverse().unwrap());
    assert!(m_err < 1e-3, "matrix error {m_err}");
}

/// Poses that never point an axis down are refused with the coverage error.
#[test]
fn accel_missing_faces_is_a_coverage_error() {
    let poses: Vec<_> = (0..10).map(|i| [0.0, 0.0, 34.0 * i as f64]).collect();
    let (samples, _) = record(&poses, 2.0, 1.0, &Errors::typical(), 9);
    let err = fit_accel(&samples, &AccelSettings::default()).unwrap_err();
    assert!(
        matches!(
            err,
            CalibError::InsufficientCoverage {
                sensor: Sensor::Accel,
                ..
            }
        ),
        "{err}"
    );
}

/// The accelerometer calibration feeds the magnetometer alignment: with a distorted
/// accelerometer the dip scatter is at the noise level only after correcting it.
#[test]
fn accel_then_mag_pipeline_aligns() {
    let e = Errors::typical();
    let samples = standard_record(&e, 11);
    let acc = fit_accel(&samples, &AccelSettings::default()).unwrap();
    let raw = fit_mag(&samples, None, &MagSettings::default()).unwrap();
    let cal = fit_mag(&samples, Some(&acc.calibration), &MagSettings::default()).unwrap();
    let scatter = |f: &MagFit| match f.alignment {
        Alignment::Aligned {
            dip_residual_std, ..
        } => dip_residual_std,
        Alignment::Skipped(ref e) => panic!("{e}"),
    };
    assert!(scatter(&cal) < 2e-3, "calibrated scatter {}", scatter(&cal));
    assert!(scatter(&raw) > 3.0 * scatter(&cal));
    let dip = cal.dip().unwrap();
    assert!(
        (dip - 60f64.to_radians()).abs() < 5e-4,
        "dip {}°",
        dip.to_degrees()
    );
}

/// Rotation about one axis only (heading changes at a fixed 20°/10° tilt: the body sees the
/// field turn about the gravity direction): a typed "insufficient motion" error, never a fit.
#[test]
fn rotation_about_one_axis_is_refused() {
    let poses: Vec<_> = (0..40).map(|i| [20.0, 10.0, 29.0 * i as f64]).collect();
    let (samples, _) = record(&poses, 0.5, 1.0, &Errors::typical(), 13);
    for model in [MagModel::Auto, MagModel::Ellipsoid, MagModel::Sphere] {
        let settings = MagSettings {
            model,
            ..MagSettings::default()
        };
        let err = fit_mag(&samples, None, &settings).unwrap_err();
        assert!(err.is_insufficient_motion(), "{model:?}: {err}");
        println!("{model:?}: {err}");
        assert!(err.to_string().contains("two axes"), "{err}");
    }
}

/// Motion restricted to small tilts (±25°) at every heading: too little for the soft-iron
/// matrix, enough for the hard-iron offset. `Auto` falls back to the sphere and says why;
/// with hard iron only, the sphere offset is within 0.5 µT (the partial cap of directions
/// inflates σ_b ≈ 0.004 µT many times; 0.5 µT ≈ 1 % of the field).
#[test]
fn poor_coverage_falls_back_to_the_sphere() {
    let e = Errors {
        mag_a: Matrix3::identity(),
        ..Errors::mag_only()
    };
    let poses: Vec<_> = random_poses(60, 17)
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let t = |x: f64| 25.0 * x.to_radians().sin();
            [t(p[0]), t(p[1]), 21.0 * i as f64]
        })
        .collect();
    let (samples, _) = record(&poses, 0.5, 1.0, &e, 19);
    let fit = fit_mag(&samples, None, &MagSettings::default()).expect("sphere fit");
    assert_eq!(fit.model, MagModel::Sphere);
    assert!(
        fit.fallback
            .as_ref()
            .is_some_and(|f| f.is_insufficient_motion()),
        "{:?}",
        fit.fallback
    );
    let off = (Vector3::from(fit.calibration.offset) - e.mag_b).norm();
    println!(
        "sphere fallback: offset error {off:.3} µT, reason: {}",
        fit.fallback.as_ref().unwrap()
    );
    assert!(off < 0.5, "offset error {off}");
    let strict = MagSettings {
        model: MagModel::Ellipsoid,
        ..MagSettings::default()
    };
    assert!(fit_mag(&samples, None, &strict)
        .unwrap_err()
        .is_insufficient_motion());
}

/// Gyro bias from the static segments: error below 4 standard errors, and the reported
/// standard error close to the white-noise value σ_g/√N: the batch-means estimate from ≈ 90
/// half-second batches scatters by ≈ 1/√(2·89) ≈ 0.075 relative, and samples outside full
/// batches make it ≈ √(N/N_batched) ≈ 1.06 times σ_g/√N; accepted range 0.6–1.4 (≈ 4σ).
#[test]
fn gyro_bias_and_uncertainty() {
    let e = Errors::typical();
    let poses = random_poses(30, 21);
    let (samples, _) = record(&poses, 2.0, 1.5, &e, 22);
    let fit = fit_gyro(&samples, &GyroSettings::default()).expect("fit");
    assert_eq!(fit.segments.len(), 30);
    let white = e.sigma_gyro / (fit.static_samples as f64).sqrt();
    for k in 0..3 {
        let err = (fit.bias[k] - e.gyro_b[k]).abs();
        assert!(err < 4.0 * fit.bias_std_error[k], "axis {k}: error {err}");
        let ratio = fit.bias_std_error[k] / white;
        assert!((0.6..1.4).contains(&ratio), "axis {k}: SE ratio {ratio}");
        assert!((fit.noise_std[k] / e.sigma_gyro - 1.0).abs() < 0.1);
    }
    assert_eq!(fit.calibration, Calibration::offset_only(fit.bias));
    // the segments agree far within the refusal rule (means within the detector's limit, pooled
    // std within twice it): the means span under a tenth of the limit
    let limit = StaticDetector::default().gyro_std_max;
    let means: Vec<_> = fit
        .segments
        .iter()
        .map(|s| s.mean(&samples, |x| x.gyro))
        .collect();
    for k in 0..3 {
        let (lo, hi) = means
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), m| (l.min(m[k]), h.max(m[k])));
        println!(
            "axis {k}: segment means span {:.5} rad/s, pooled std {:.5} rad/s",
            hi - lo,
            fit.noise_std[k]
        );
        assert!(hi - lo < 0.1 * limit && fit.noise_std[k] < 0.2 * limit);
    }
}

/// Slow moves between the poses (random poses, 8 s moves): the detector lets in the slow start of
/// each move at a segment's ends, which the plain standard deviation of the static samples
/// takes for noise; the reported noise, pooled about each batch's own trend, stays the
/// sensor's (it was 2–3 times too large on such a record).
#[test]
fn gyro_noise_is_not_the_slow_start_of_a_move() {
    let e = Errors::typical();
    let (samples, _) = record(&random_poses(20, 31), 2.5, 5.0, &e, 32);
    let fit = fit_gyro(&samples, &GyroSettings::default()).expect("fit");
    for k in 0..3 {
        let static_rows: Vec<f64> = fit
            .segments
            .iter()
            .flat_map(|s| samples[s.start..s.end].iter().map(move |x| x.gyro[k]))
            .collect();
        let n = static_rows.len() as f64;
        let m = static_rows.iter().sum::<f64>() / n;
        let plain = (static_rows.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let ratio = fit.noise_std[k] / e.sigma_gyro;
        let bias_error = (fit.bias[k] - e.gyro_b[k]) / fit.bias_std_error[k];
        println!(
            "axis {k}: noise std {ratio:.3} σ, plain std {:.3} σ, bias error {bias_error:.2} SE",
            plain / e.sigma_gyro
        );
        assert!(
            plain > 1.3 * e.sigma_gyro,
            "axis {k}: the moves do not show: {plain}"
        );
        assert!((ratio - 1.0).abs() < 0.1, "axis {k}: {ratio}");
        assert!(
            bias_error.abs() < 4.0,
            "axis {k}: bias error {bias_error} SE"
        );
    }
}

/// A recording in constant motion has no static segment: a typed error naming the detector.
#[test]
fn no_static_segment_is_reported() {
    let poses = random_poses(10, 23);
    let (samples, _) = record(&poses, 0.0, 2.0, &Errors::typical(), 24);
    let err = fit_gyro(&samples, &GyroSettings::default()).unwrap_err();
    assert!(matches!(err, CalibError::NoStaticSegment { .. }), "{err}");
    assert!(err.to_string().contains("rad/s"), "{err}");
}

/// NaN, too few samples and identical samples are typed errors for every sensor.
#[test]
fn degenerate_inputs_are_typed_errors() {
    let mut samples = standard_record(&Errors::typical(), 25);
    let mag = MagSettings::default();
    assert!(matches!(
        fit_mag(&samples[..50], None, &mag),
        Err(CalibError::TooFew { .. })
    ));
    let still = vec![samples[0]; 500]
        .into_iter()
        .enumerate()
        .map(|(i, s)| ImuSample {
            t: i as f64 * 0.01,
            ..s
        })
        .collect::<Vec<_>>();
    assert!(matches!(
        fit_mag(&still, None, &mag),
        Err(CalibError::Identical { .. })
    ));
    // one pose: one of the six axis directions for the accelerometer; a gyro that never changes
    // is flagged (a coarse quantisation, or a stuck or saturated sensor)
    let one_pose = fit_accel(&still, &AccelSettings::default()).unwrap_err();
    assert!(
        matches!(one_pose, CalibError::InsufficientCoverage { coverage, .. } if coverage == 1.0 / 6.0),
        "{one_pose:?}"
    );
    let constant = fit_gyro(&still, &GyroSettings::default()).unwrap();
    assert_eq!(constant.constant_axes, [true; 3]);
    let noisy = fit_gyro(&samples, &GyroSettings::default()).unwrap();
    assert_eq!(noisy.constant_axes, [false; 3]);
    // a gravity beyond its range (its square would overflow)
    let huge_gravity = AccelSettings {
        gravity: 1e300,
        ..AccelSettings::default()
    };
    assert!(matches!(
        fit_accel(&samples, &huge_gravity),
        Err(CalibError::InvalidSettings(_))
    ));
    samples[77].mag = Some([f64::NAN, 0.0, 0.0]);
    samples[78].accel[1] = f64::INFINITY;
    samples[79].gyro[2] = f64::NAN;
    assert!(matches!(
        fit_mag(&samples, None, &mag),
        Err(CalibError::NonFinite { index: 77, .. })
    ));
    assert!(matches!(
        fit_accel(&samples, &AccelSettings::default()),
        Err(CalibError::NonFinite { index: 78, .. })
    ));
    assert!(matches!(
        fit_gyro(&samples, &GyroSettings::default()),
        Err(CalibError::NonFinite { index: 79, .. })
    ));
    assert!(fit_mag(&[], None, &mag).is_err());
    assert!(fit_accel(&[], &AccelSettings::default()).is_err());
    assert!(fit_gyro(&[], &GyroSettings::default()).is_err());
}

/// Heading error of `dlkf::Dlkf` (the paper's settings) on a hard-iron-disturbed record: tens of
/// degrees raw, below 1° with the calibration estimated from a separate calibration recording of
/// the same sensor (0.6 µT of residual offset on the 25 µT horizontal field would be ≈ 1.4°;
/// the expected residual is ≈ 0.01 µT).
#[test]
fn calibration_fixes_the_filter_heading() {
    let e = Errors {
        mag_a: Matrix3::identity(),
        mag_b: Vector3::new(30.0, -20.0, 10.0),
        sigma_gyro: 0.001,
        gyro_b: Vector3::zeros(),
        ..Errors::mag_only()
    };
    let cal = fit_mag(&standard_record(&e, 27), None, &MagSettings::default()).unwrap();
    // Evaluation: 12 headings, tilts up to 20°, held 3 s, 2 s moves.
    let poses: Vec<_> = (0..12)
        .map(|i| {
            let a = i as f64;
            [
                15.0 * (a * 1.3).sin(),
                20.0 * (a * 0.7).cos(),
                30.0 * a - 180.0,
            ]
        })
        .collect();
    let (samples, truth) = record(&poses, 3.0, 2.0, &e, 28);
    let rms = |correct: &dyn Fn([f64; 3]) -> [f64; 3], settings: dlkf::Settings<f64>| {
        let mut f = dlkf::Dlkf::new(settings).unwrap();
        let mut sum = 0.0;
        let mut n = 0usize;
        for (k, (s, q)) in samples.iter().zip(&truth).enumerate() {
            f.update(s.gyro, s.accel, s.mag.map(correct), 0.01);
            let est = f.estimate().and_then(|x| x.heading());
            if k > samples.len() / 4 {
                let d = est.map_or(std::f64::consts::PI, |h| h - q.to_euler().yaw);
                let d = d.sin().atan2(d.cos());
                sum += d * d;
                n += 1;
            }
        }
        (sum / n as f64).sqrt().to_degrees()
    };
    let paper = dlkf::Settings::paper;
    let raw = rms(&|m| m, paper());
    let calibrated = rms(&|m| cal.calibration.apply(m), paper());
    println!("paper filter: heading RMS raw {raw:.2}°, calibrated {calibrated:.3}°");
    assert!(raw > 10.0, "raw heading error {raw}°");
    assert!(calibrated < 1.0, "calibrated heading error {calibrated}°");
    // The default filter lags on these moves by itself (its error with the exact hard-iron
    // correction); the estimated calibration must add less than 0.1° to that.
    let exact = |m: [f64; 3]| core::array::from_fn(|k| m[k] - e.mag_b[k]);
    let default_exact = rms(&exact, dlkf::Settings::default());
    let default_cal = rms(&|m| cal.calibration.apply(m), dlkf::Settings::default());
    println!("default filter: exact correction {default_exact:.3}°, calibrated {default_cal:.3}°");
    assert!(
        default_cal < default_exact + 0.1,
        "{default_cal}° vs {default_exact}°"
    );
}

/// A constant 23°/s roll with the nose 85° up (the roll axis near vertical, so the accelerometer
/// barely changes) between two still parts: the detector takes the turn for a static segment,
/// whose mean rate (≈ 0.41 rad/s) disagrees with the still segments' bias (0.01 rad/s) by far
/// more than the detector's limit of 0.02 rad/s. The fit is refused, never a bias of 0.1–0.4.
#[test]
fn gyro_refuses_a_turn_taken_for_a_static_segment() {
    let segs = "  { duration_s = 3.0 },\n  { to = [0.0, 85.0, 0.0], duration_s = 2.0 },\n  \
                { rate = [23.0, 0.0, 0.0], duration_s = 6.0 },\n  \
                { to = [0.0, 0.0, 0.0], duration_s = 3.0 },\n  { duration_s = 3.0 },\n";
    let (samples, _) = simulate(&segments_toml([0.0; 3], segs, &Errors::typical()), 31);
    let err = fit_gyro(&samples, &GyroSettings::default()).unwrap_err();
    println!("{err}");
    match err {
        CalibError::SegmentsDisagree {
            axis: 0,
            lowest,
            highest,
            ..
        } => {
            assert!((lowest - 0.01).abs() < 0.005, "{lowest}");
            assert!(
                (highest - 0.01 - 23f64.to_radians()).abs() < 0.005,
                "{highest}"
            );
        }
        other => panic!("{other}"),
    }
    // the still parts alone agree
    let still = fit_gyro(&samples[..300], &GyroSettings::default()).unwrap();
    assert!((still.bias[0] - 0.01).abs() < 0.002, "{:?}", still.bias);
}

/// A magnetometer clipped at ±80 µT (its x and z axes read up to 25 + 56 and 40 + 52 µT) and an
/// accelerometer clipped at ±1 g (its poses read up to 1.02 g + 0.3 m/s²) are refused with the
/// axis and the value: a clipped axis biases the fit (offset errors of 1.8 µT and 0.04–0.06
/// m/s² were returned before).
#[test]
fn saturated_readings_are_refused() {
    let e = Errors {
        mag_range_ut: Some(80.0),
        accel_range_g: Some(1.0),
        ..Errors::typical()
    };
    let samples = standard_record(&e, 33);
    let mag = fit_mag(&samples, None, &MagSettings::default()).unwrap_err();
    println!("{mag}");
    assert!(
        matches!(mag, CalibError::Saturated { sensor: Sensor::Mag, value, largest: true, .. } if value == 80.0),
        "{mag:?}"
    );
    let acc = fit_accel(&samples, &AccelSettings::default()).unwrap_err();
    println!("{acc}");
    assert!(
        matches!(acc, CalibError::Saturated { sensor: Sensor::Accel, value, .. } if value.abs() == G),
        "{acc:?}"
    );
}

/// One glitch row (1e300, 1e10 or 1e4 µT on x) is named by its sample index and axis, before
/// any fit (which gave "all samples are identical (spread inf)", "not an ellipsoid" and
/// "ill-conditioned").
#[test]
fn a_glitch_is_named_before_the_fit() {
    let clean = standard_record(&Errors::mag_only(), 35);
    let index = clean.iter().position(|s| s.mag.is_some()).unwrap() + 500;
    for glitch in [1e300, 1e10, 1e4] {
        let mut samples = clean.clone();
        samples[index].mag = samples[index].mag.map(|m| [glitch, m[1], m[2]]);
        let err = fit_mag(&samples, None, &MagSettings::default()).unwrap_err();
        assert!(
            matches!(err, CalibError::Outlier { index: i, axis: 0, value, .. } if i == index && value == glitch),
            "{glitch:e}: {err}"
        );
    }
}

/// `Auto` falls back to the sphere on ±30° of tilt; with the typical soft iron (±12 %) the sphere
/// leaves the corrected norm scattered by several % of the field, which `mismatch` reports; with
/// hard iron only (the fallback test's record) the scatter is at the noise (≈ 0.5 %).
#[test]
fn a_sphere_that_does_not_match_is_reported() {
    let tilted = |e: &Errors| {
        let poses: Vec<_> = random_poses(60, 37)
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = |x: f64| 30.0 * x.to_radians().sin();
                [t(p[0]), t(p[1]), 21.0 * i as f64]
            })
            .collect();
        let samples = record(&poses, 0.5, 1.0, e, 38).0;
        fit_mag(&samples, None, &MagSettings::default()).unwrap()
    };
    let soft = tilted(&Errors::mag_only());
    assert_eq!(soft.model, MagModel::Sphere);
    let r = soft.mismatch().expect("mismatch");
    println!(
        "soft iron, sphere: corrected norm std {:.2} % of the field",
        100.0 * r
    );
    let hard = tilted(&Errors {
        mag_a: Matrix3::identity(),
        ..Errors::mag_only()
    });
    assert_eq!(hard.model, MagModel::Sphere);
    let ok = hard.quality.after.std / hard.field_norm;
    println!(
        "hard iron only, sphere: corrected norm std {:.2} % of the field",
        100.0 * ok
    );
    assert_eq!(hard.mismatch(), None, "{ok}");
}

/// A finely quantised magnetometer held still (a 0.6 µT step, the AK8963's, with 0.1 µT of
/// noise) reads one value per axis for a whole hold of the turntable: no clipping, and its fit
/// is not refused as saturated (it was); the same record clipped at 45 µT is.
#[test]
fn a_quantised_still_magnetometer_is_not_saturated() {
    let text = dlkf_sim::builtin_toml("turntable-static")
        .unwrap()
        .replace("[mag]\n", "[mag]\nquantum_ut = 0.6\n")
        .replace(
            "noise = [{ type = \"white\", sigma = 0.5 }]",
            "noise = [{ type = \"white\", sigma = 0.1 }]",
        );
    let (samples, _) = simulate(&text, 41);
    let fit = fit_mag(&samples, None, &MagSettings::default());
    assert!(
        !matches!(fit, Err(CalibError::Saturated { .. })),
        "{:?}",
        fit.err()
    );
    let clipped = text.replace("range_ut = 80.0", "range_ut = 45.0");
    let (samples, _) = simulate(&clipped, 41);
    let fit = fit_mag(&samples, None, &MagSettings::default());
    assert!(
        matches!(fit, Err(CalibError::Saturated { .. })),
        "{:?}",
        fit.err()
    );
}

/// A static record is no magnetometer calibration: the ellipsoid fitted to its noise cloud (a
/// tiny field centred on the real one, "covering" every direction) leaves the corrected
/// magnitudes scattered by a large part of that field (31 % over the whole `static` scenario,
/// whose fit was returned before), or the fit is ill-conditioned; either way it is refused.
#[test]
fn a_static_record_is_refused_as_a_magnetometer_calibration() {
    let (samples, _) = simulate(dlkf_sim::builtin_toml("static").unwrap(), 1);
    let err = fit_mag(&samples, None, &MagSettings::default()).unwrap_err();
    assert!(
        matches!(err, CalibError::NoEllipsoid { residual, .. } if residual > 0.2),
        "{err:?}"
    );
}

/// A glitch row of the accelerometer (1e4 m/s² on y) in the middle of a pose: `fit_accel` and
/// `fit_mag` (whose alignment takes its static poses from the accelerometer) name it by its row
/// and axis before the static detector, which would drop that pose (30 poses gave 29, and the
/// only pose of a face would read as missing motion).
#[test]
fn an_accelerometer_glitch_is_named_before_the_fit() {
    let clean = standard_record(&Errors::typical(), 36);
    let pose = fit_accel(&clean, &AccelSettings::default())
        .unwrap()
        .segments[3];
    let index = (pose.start + pose.end) / 2;
    let mut samples = clean.clone();
    samples[index].accel[1] = 1e4;
    let is_glitch = |e: &CalibError| {
        matches!(e, CalibError::Outlier { sensor: Sensor::Accel, index: i, axis: 1, value, .. }
            if *i == index && *value == 1e4)
    };
    let err = fit_accel(&samples, &AccelSettings::default()).unwrap_err();
    assert!(is_glitch(&err), "{err}");
    let err = fit_mag(&samples, None, &MagSettings::default()).unwrap_err();
    assert!(is_glitch(&err), "{err}");
}

/// A 1e6 rad/s gyro row in the middle of a static segment does not reach the bias: every
/// detector window holding it is not static, so the row and the half window on each side are
/// left out (this 2 s pose is dropped: 30 segments, then 29), and the bias moves by less than
/// its standard error. The detector names the row as a spike, which `dlkf calib` prints.
#[test]
fn a_gyro_glitch_in_a_static_segment_is_left_out_and_named() {
    let clean = standard_record(&Errors::typical(), 37);
    let fit = fit_gyro(&clean, &GyroSettings::default()).unwrap();
    let seg = fit.segments[3];
    let index = (seg.start + seg.end) / 2;
    let mut samples = clean.clone();
    samples[index].gyro[2] = 1e6;
    let glitched = fit_gyro(&samples, &GyroSettings::default()).unwrap();
    assert_eq!(glitched.segments.len(), fit.segments.len() - 1);
    for k in 0..3 {
        let moved = (glitched.bias[k] - fit.bias[k]).abs();
        assert!(moved < fit.bias_std_error[k], "axis {k}: moved {moved}");
    }
    let spikes = StaticDetector::default().spikes(&samples).unwrap();
    assert_eq!(
        spikes,
        vec![Spike {
            index,
            sensor: Sensor::Gyro,
            axis: 2,
            value: 1e6
        }]
    );
    assert_eq!(StaticDetector::default().spikes(&clean), Ok(vec![]));
}

/// A magnetometer with its z axis reversed fits with the dip negated (−60° for +60°): refused
/// when the northern hemisphere is given (a reversed axis), accepted as expected in the southern,
/// and ambiguous (returned) when the hemisphere is not given; the right magnetometer is refused
/// in the southern hemisphere.
#[test]
fn a_dip_against_the_hemisphere_is_refused() {
    let mut samples = standard_record(&Errors::mag_only(), 38);
    let settings = |hemisphere| MagSettings {
        hemisphere,
        ..MagSettings::default()
    };
    let right = fit_mag(&samples, None, &settings(Some(Hemisphere::North))).unwrap();
    assert_eq!(
        right.dip_sign(Some(Hemisphere::North)),
        Some(DipSign::Expected)
    );
    let err = fit_mag(&samples, None, &settings(Some(Hemisphere::South))).unwrap_err();
    assert!(
        matches!(err, CalibError::ReversedAxis { hemisphere: Hemisphere::South, dip } if dip > 0.0),
        "{err}"
    );
    for s in &mut samples {
        if let Some(m) = s.mag.as_mut() {
            m[2] = -m[2];
        }
    }
    let err = fit_mag(&samples, None, &settings(Some(Hemisphere::North))).unwrap_err();
    assert!(
        err.to_string().starts_with(
            "magnetometer-to-accelerometer alignment: dip -60.0° in the northern hemisphere, \
             expected a positive dip: a magnetometer axis is reversed relative to the \
             accelerometer's (check the signs of the magnetometer columns, and that no \
             accelerometer calibration mirrors the axes)"
        ),
        "{err}"
    );
    let south = fit_mag(&samples, None, &settings(Some(Hemisphere::South))).unwrap();
    assert_eq!(
        south.dip_sign(Some(Hemisphere::South)),
        Some(DipSign::Expected)
    );
    let unknown = fit_mag(&samples, None, &settings(None)).unwrap();
    assert_eq!(unknown.dip_sign(None), Some(DipSign::Ambiguous));
}
