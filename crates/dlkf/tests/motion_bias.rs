//! Gyro bias estimation in motion (`Settings::motion_bias`, docs/extensions.md §2b), checked
//! against known truth: a bias that appears while the sensor moves is learned across gravity and
//! removes the tilt error it causes; a sustained turn, a fast one and a rotation about gravity are
//! not learned as bias, and a wrong bias is undone at the next rest; the learned bias stays
//! within the clip, a calibrated one beyond it is kept; invalid settings are refused.

mod common;
use common::*;
use dlkf::{Dlkf, MotionBias, OrientationFilter, Settings};

const DT: f64 = 0.01;

/// What a run of [`level_turn`] ends with: the angle between the estimated and the true gravity,
/// degrees, and the bias estimate, °/s.
struct End {
    tilt_deg: f64,
    bias_dps: [f64; 3],
}

/// A level sensor (FRD) at rest for 10 s without bias, then turning about the vertical at
/// `rate_dps` for `seconds` with the gyro bias `bias_dps` (°/s) and the constant lateral specific
/// force `lateral` (m/s², body y: the centripetal acceleration of a turning vehicle or a rotor),
/// then at rest again for `rest_after` seconds (the bias staying): the true gravity stays
/// `[0, 0, g]` in the body frame throughout. Gyro noise 1.7e-3 rad/s, accelerometer 0.02 m/s²,
/// no magnetometer.
fn level_turn(
    settings: Settings<f64>,
    (rate_dps, bias_dps, lateral): (f64, [f64; 3], f64),
    seconds: f64,
    rest_after: f64,
) -> End {
    let mut f = Dlkf::new(settings).unwrap();
    let mut rng = Rng::new(11);
    let at_rest = [0.0, 0.0, -G];
    for _ in 0..1000 {
        f.update(rng.gauss3(1.7e-3), add(at_rest, rng.gauss3(0.02)), None, DT);
    }
    assert!(f.bias().iter().all(|b| b.abs() < 1e-4), "{:?}", f.bias());
    let rate = [0.0, 0.0, rate_dps.to_radians()];
    let gyro = add(rate, bias_dps.map(f64::to_radians));
    let accel = [0.0, -lateral, -G];
    let bias = bias_dps.map(f64::to_radians);
    let phases = [(gyro, accel, seconds), (bias, at_rest, rest_after)];
    for (gyro, accel, seconds) in phases {
        for _ in 0..(seconds / DT).round() as usize {
            f.update(
                add(gyro, rng.gauss3(1.7e-3)),
                add(accel, rng.gauss3(0.02)),
                None,
                DT,
            );
        }
    }
    let g = f.estimate().unwrap().gravity();
    let cos = g[2] / (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    End {
        tilt_deg: cos.clamp(-1.0, 1.0).acos().to_degrees(),
        bias_dps: f.bias().map(f64::to_degrees),
    }
}

/// The default settings without bias estimation in motion.
fn rest_only() -> Settings<f64> {
    Settings {
        motion_bias: None,
        ..Settings::default()
    }
}

/// A bias of 1 °/s across gravity that appears after the rest (warm-up, a shock) tilts the
/// estimate by several degrees for as long as the sensor moves when it is learned at rest only;
/// in motion it is learned within a few time constants. The part along gravity (0.5 °/s on z)
/// cannot be seen by the accelerometer and is left alone.
#[test]
fn a_bias_that_appears_in_motion_is_learned_across_gravity() {
    let bias = [1.0, -0.7, 0.5];
    let without = level_turn(rest_only(), (10.0, bias, 0.0), 300.0, 0.0);
    let with = level_turn(Settings::default(), (10.0, bias, 0.0), 300.0, 0.0);
    assert!(
        without.tilt_deg > 3.0,
        "rest only: {:.2}°",
        without.tilt_deg
    );
    assert!(with.tilt_deg < 0.5, "in motion: {:.2}°", with.tilt_deg);
    for (learned, truth) in with.bias_dps.iter().zip(bias).take(2) {
        assert!((learned - truth).abs() < 0.1, "{:?}", with.bias_dps);
    }
    assert!(with.bias_dps[2].abs() < 0.05, "{:?}", with.bias_dps);
}

/// A car's sustained turn (17 °/s with 4.5 m/s² of centripetal acceleration, the norm 1 m/s²
/// above g): the accelerometer pulls the estimate towards the tilted specific force while the
/// gyro turns it about the true vertical, which the corrections would explain as a bias across
/// gravity. The norm test keeps it out; without it (and without `steady_turn`, which takes
/// gravity along the turn's axis once the turn is steady, so that nothing is left to learn), the
/// bias estimate would be off by more than 1 °/s.
#[test]
fn a_sustained_turn_is_not_learned_as_bias() {
    let learned = |max_norm_deviation: f64| {
        let settings = Settings {
            motion_bias: Some(MotionBias {
                max_norm_deviation,
                ..MotionBias::default()
            }),
            steady_turn: None,
            ..Settings::default()
        };
        let end = level_turn(settings, (17.0, [0.0; 3], 4.5), 60.0, 0.0);
        end.bias_dps.iter().map(|b| b * b).sum::<f64>().sqrt()
    };
    let with_the_test = learned(MotionBias::<f64>::default().max_norm_deviation);
    assert!(with_the_test < 0.05, "{with_the_test:.3} °/s");
    let without_the_test = learned(10.0);
    assert!(without_the_test > 1.0, "{without_the_test:.3} °/s");
}

/// A rotor (180 °/s about the vertical, 2 m/s² of centripetal acceleration, whose norm is only
/// 0.2 m/s² above g): the tilt it leaves in the estimate, dragged round by the gyro, looks like
/// a bias of 180 °/s times that tilt. Above `max_rate` (30 °/s) nothing is learned; with a higher
/// limit a wrong bias is, and the next rest undoes it at once (the rest filter's gate widened by
/// what motion moved), where the gate used to keep it for `BIAS_REOPEN_TIME`, the tilt of the
/// still sensor drifting meanwhile.
#[test]
fn a_fast_turn_is_not_learned_and_a_wrong_bias_is_undone_at_the_next_rest() {
    let length = |b: [f64; 3]| b.iter().map(|x| x * x).sum::<f64>().sqrt();
    let rotor = (180.0, [0.0; 3], 2.0);
    let end = level_turn(Settings::default(), rotor, 60.0, 0.0);
    assert!(length(end.bias_dps) < 0.01, "{:?}", end.bias_dps);
    // without `steady_turn`, whose axis would leave nothing to learn
    let unlimited = Settings {
        motion_bias: Some(MotionBias {
            max_rate: 1e3,
            ..MotionBias::default()
        }),
        steady_turn: None,
        ..Settings::default()
    };
    let end = level_turn(unlimited, rotor, 60.0, 0.0);
    assert!(length(end.bias_dps) > 0.8, "{:?}", end.bias_dps);
    // 1.5 s for the detector, then the rest filter: 0.04 °/s (0.89 °/s without the widening)
    let end = level_turn(unlimited, rotor, 60.0, 4.0);
    assert!(length(end.bias_dps) < 0.1, "{:?}", end.bias_dps);
    // the tilt the rotor left, 2.9° at 4 s: 0.29° at 10 s (0.99° without the widening)
    let end = level_turn(unlimited, rotor, 60.0, 10.0);
    assert!(end.tilt_deg < 0.5, "{:.2}°", end.tilt_deg);
}

/// A bias beyond the plausible range is learned up to `rest_bias.clip` per axis, no further.
#[test]
fn a_bias_learned_in_motion_is_clipped() {
    let clip = dlkf::RestBias::<f64>::default().clip.to_degrees();
    let end = level_turn(
        Settings::default(),
        (10.0, [4.0, 0.0, 0.0], 0.0),
        300.0,
        0.0,
    );
    assert!(
        (end.bias_dps[0] - clip).abs() < 1e-9,
        "{:?} against the clip {clip} °/s",
        end.bias_dps
    );
}

/// A bias beyond the clip that the user set (`set_bias`, e.g. from `dlkf calib gyro`) is not
/// clipped by the updates in motion: that axis keeps its value, the others are learned.
#[test]
fn a_calibrated_bias_beyond_the_clip_is_kept() {
    let bias = [4f64.to_radians(), 0.0, 0.0];
    let mut f = Dlkf::new(Settings::default()).unwrap();
    f.set_bias(bias, 0.01f64.to_radians()).unwrap();
    let mut rng = Rng::new(5);
    let gyro = add(
        [0.0, 0.0, 10f64.to_radians()],
        add(bias, [0.0, 0.5f64.to_radians(), 0.0]),
    );
    for _ in 0..30_000 {
        f.update(
            add(gyro, rng.gauss3(1.7e-3)),
            add([0.0, 0.0, -G], rng.gauss3(0.02)),
            None,
            DT,
        );
    }
    assert_eq!(f.bias()[0], bias[0]);
    let y = f.bias()[1].to_degrees();
    assert!((y - 0.5).abs() < 0.1, "{:?}", f.bias());
}

/// `time_constant`, `max_norm_deviation` and `max_rate` must be finite and positive.
#[test]
fn invalid_motion_bias_settings_are_refused_with_the_field_name() {
    let m = MotionBias::<f64>::default();
    for (bad, field) in [
        (
            MotionBias {
                time_constant: 0.0,
                ..m
            },
            "motion_bias.time_constant",
        ),
        (
            MotionBias {
                time_constant: f64::INFINITY,
                ..m
            },
            "motion_bias.time_constant",
        ),
        (
            MotionBias {
                max_norm_deviation: -0.1,
                ..m
            },
            "motion_bias.max_norm_deviation",
        ),
        (
            MotionBias {
                max_norm_deviation: f64::NAN,
                ..m
            },
            "motion_bias.max_norm_deviation",
        ),
        (MotionBias { max_rate: 0.0, ..m }, "motion_bias.max_rate"),
    ] {
        let s = Settings {
            motion_bias: Some(bad),
            ..Settings::default()
        };
        assert_eq!(Dlkf::new(s).unwrap_err().field, field);
    }
    // without rest_bias it has no effect, and is no error
    let s = Settings {
        rest_bias: None,
        ..Settings::default()
    };
    let mut f = Dlkf::new(s).unwrap();
    for _ in 0..500 {
        f.update([0.0, 0.01, 0.0], [0.0, 0.0, -G], None, DT);
    }
    assert_eq!(f.bias(), [0.0; 3]);
}
