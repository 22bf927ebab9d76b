//! Gravity along the axis of a steady turn (`Settings::steady_turn`, docs/extensions.md §1c),
//! checked against known truth: a turning car's and a coordinated turn's centripetal
//! acceleration no longer tilts the estimate once the turn is steady; a turn about an axis that
//! is not vertical is not steady and changes nothing; a gyro bias across the axis, which tilts
//! the measured axis, does not pull the estimate onto it without a centripetal acceleration (with
//! one it does: the limit, bounded); invalid settings and states are refused.

mod common;
use common::*;
use dlkf::{Dlkf, OrientationFilter, Quaternion, Settings, SteadyTurn};
use std::f64::consts::PI;

const DT: f64 = 0.01;

/// A motion: at time `t` (s) the orientation (body to NED), the body rate (rad/s, body axes) and
/// the linear acceleration (m/s², NED).
type Motion = dyn Fn(f64) -> (Quaternion<f64>, [f64; 3], [f64; 3]);

/// What a run of [`run`] gives: tilt errors in degrees.
struct Tilt {
    /// The worst over the whole motion.
    worst: f64,
    /// The worst over its second half.
    worst_late: f64,
    /// Whether the detector reported a steady turn at any sample.
    steady: bool,
    /// The worst heading error over the second half (9D), degrees.
    heading_late: f64,
}

/// Runs a filter with `settings` for 10 s at rest in the motion's starting pose, then `seconds`
/// of `motion` with the gyro bias `bias_dps` (°/s, appearing after the rest), with sensor noise
/// (gyro 1.7e-3 rad/s, accelerometer 0.02 m/s², magnetometer 0.5 µT).
fn run(settings: Settings<f64>, motion: &Motion, seconds: f64, bias_dps: [f64; 3]) -> Tilt {
    let mut f = Dlkf::new(settings).unwrap();
    let mut rng = Rng::new(7);
    let bias = bias_dps.map(f64::to_radians);
    let (start, _, _) = motion(0.0);
    let mut tilt = Tilt {
        worst: 0.0,
        worst_late: 0.0,
        steady: false,
        heading_late: 0.0,
    };
    let steps = (seconds / DT) as usize;
    for k in 0..1000 + steps {
        let t = k.saturating_sub(1000) as f64 * DT;
        let (q, rate, a) = if k < 1000 {
            (start, [0.0; 3], [0.0; 3])
        } else {
            motion(t)
        };
        let gyro = if k < 1000 { rate } else { add(rate, bias) };
        let accel = add(accel_at_rest(&q), q.conjugate().rotate(a));
        f.update(
            add(gyro, rng.gauss3(1.7e-3)),
            add(accel, rng.gauss3(0.02)),
            Some(add(mag_reading(&q), rng.gauss3(0.5))),
            DT,
        );
        if k < 1000 {
            continue;
        }
        let e = f.estimate().unwrap();
        let g = e.gravity();
        let truth = accel_at_rest(&q).map(|x| -x);
        let cos = (0..3).map(|i| g[i] * truth[i]).sum::<f64>()
            / (G * (0..3).map(|i| g[i] * g[i]).sum::<f64>().sqrt());
        let error = cos.clamp(-1.0, 1.0).acos().to_degrees();
        tilt.worst = tilt.worst.max(error);
        if t >= seconds / 2.0 {
            tilt.worst_late = tilt.worst_late.max(error);
            let heading = e.heading().unwrap() - q.to_euler().yaw;
            tilt.heading_late = tilt.heading_late.max(wrap_deg(heading.to_degrees()).abs());
        }
        tilt.steady |= f.in_steady_turn();
    }
    tilt
}

/// The default without steady turns.
fn without() -> Settings<f64> {
    Settings {
        steady_turn: None,
        ..Settings::default()
    }
}

/// A level coordinated turn with bank `bank` (°) at `speed` (m/s): rate `g·tan(bank)/speed`
/// about the vertical, the centripetal acceleration `speed·rate` towards the centre, the specific
/// force along the body's −z axis.
fn coordinated_turn(
    bank: f64,
    speed: f64,
) -> impl Fn(f64) -> (Quaternion<f64>, [f64; 3], [f64; 3]) {
    let rate = G * bank.to_radians().tan() / speed;
    move |t| {
        let heading = rate * t;
        let q = q_deg(bank, 0.0, heading.to_degrees());
        let a = [
            -speed * rate * heading.sin(),
            speed * rate * heading.cos(),
            0.0,
        ];
        (q, q.conjugate().rotate([0.0, 0.0, rate]), a)
    }
}

/// A car on a level circle: `rate_dps` (°/s) about the vertical with `lateral` (m/s²) of
/// centripetal acceleration, no bank.
fn car_circle(
    rate_dps: f64,
    lateral: f64,
) -> impl Fn(f64) -> (Quaternion<f64>, [f64; 3], [f64; 3]) {
    let rate = rate_dps.to_radians();
    move |t| {
        let heading = rate * t;
        let q = q_deg(0.0, 0.0, heading.to_degrees());
        let a = [-lateral * heading.sin(), lateral * heading.cos(), 0.0];
        (q, [0.0, 0.0, rate], a)
    }
}

/// Coordinated turns and a car's circle, 120 s each: without `steady_turn` the estimate follows
/// the specific force, tilted by the centripetal acceleration; with it the tilt is gone once
/// the sensor has turned steadily through 45° (the entry, before that, is as without), and with
/// it the 9D heading's error.
#[test]
fn a_steady_turn_s_centripetal_acceleration_does_not_tilt_the_estimate() {
    // name, motion, and the worst tilt over the second half: at most with, at least without (°)
    // (measured: 0.06, 0.05, 0.13, 0.07 and 0.06° with; 9.8, 2.3, 13.4, 16.6 and 18.2° without;
    // the heading 0.09, 0.08, 0.25, 0.11 and 0.10° with, 10.4, 2.3, 25.7, 18.7 and 91° without)
    let cases: [(&str, Box<Motion>, [f64; 2]); 5] = [
        (
            "45° bank at 25 m/s",
            Box::new(coordinated_turn(45.0, 25.0)),
            [0.3, 5.0],
        ),
        (
            "60° bank at 30 m/s",
            Box::new(coordinated_turn(60.0, 30.0)),
            [0.3, 1.5],
        ),
        (
            "15° bank at 15 m/s",
            Box::new(coordinated_turn(15.0, 15.0)),
            [0.5, 5.0],
        ),
        (
            "30° bank at 20 m/s",
            Box::new(coordinated_turn(30.0, 20.0)),
            [0.3, 5.0],
        ),
        (
            "car, 17 °/s, 4.5 m/s²",
            Box::new(car_circle(17.0, 4.5)),
            [0.3, 5.0],
        ),
    ];
    for (name, motion, [with_at_most, without_at_least]) in cases {
        let with = run(Settings::default(), &*motion, 120.0, [0.0; 3]);
        let before = run(without(), &*motion, 120.0, [0.0; 3]);
        println!(
            "{name}: worst {:.2}° / late {:.2}° (without: {:.2}° / {:.2}°), heading late {:.2}° ({:.2}°)",
            with.worst, with.worst_late, before.worst, before.worst_late, with.heading_late, before.heading_late
        );
        assert!(with.steady, "{name}: no steady turn seen");
        assert!(
            with.worst_late < with_at_most,
            "{name}: {:.2}°",
            with.worst_late
        );
        assert!(
            before.worst_late > without_at_least,
            "{name} without: {:.2}°",
            before.worst_late
        );
        // in 9D the dip gate rejected the field measured against the tilted estimate
        assert!(
            with.heading_late < 0.5,
            "{name}: heading {:.2}°",
            with.heading_late
        );
        assert!(
            before.heading_late > 2.0,
            "{name} without: heading {:.2}°",
            before.heading_late
        );
    }
}

/// A sensor turning about an axis tilted from the vertical (a tilted turntable, no linear
/// acceleration): gravity turns in the body frame, so the accelerometer's low-pass moves and the
/// turn is never steady; the estimate is the same as without the extension. At 600 °/s the
/// low-pass shrinks the turning part of gravity about 5-fold, which the test scales back (without
/// that, the 5° tilt passed as a steady turn: 4.4° of tilt against 0.1°).
#[test]
fn a_turn_about_a_tilted_axis_is_not_steady() {
    for (tilt, rate_dps) in [(20.0, 30.0), (5.0, 600.0)] {
        let tilt = f64::to_radians(tilt);
        let axis = [tilt.sin(), 0.0, tilt.cos()];
        let rate = f64::to_radians(rate_dps);
        let start = q_deg(10.0, -5.0, 0.0);
        let motion = move |t: f64| {
            let q = Quaternion::from_axis_angle(axis, rate * t) * start;
            (q, q.conjugate().rotate(axis.map(|a| a * rate)), [0.0; 3])
        };
        let with = run(Settings::default(), &motion, 60.0, [0.0; 3]);
        let before = run(without(), &motion, 60.0, [0.0; 3]);
        assert!(!with.steady, "{rate_dps} °/s");
        assert!(with.worst < 1.0, "{rate_dps} °/s: {:.2}°", with.worst);
        assert!((with.worst - before.worst).abs() < 1e-9, "{rate_dps} °/s");
    }
}

/// A level turn at 10 °/s without centripetal acceleration (a turntable) with a gyro bias of
/// 1 °/s across the axis appearing after the rest: the measured axis is tilted by 5.7°, and the
/// accelerometer's norm is g, which the projection on that axis would lower; so the vector itself
/// is used, and `motion_bias` learns the bias as without the extension.
#[test]
fn a_bias_across_the_axis_does_not_pull_the_estimate_onto_it() {
    let motion = car_circle(10.0, 0.0);
    let with = run(Settings::default(), &motion, 300.0, [1.0, -0.3, 0.0]);
    let before = run(without(), &motion, 300.0, [1.0, -0.3, 0.0]);
    println!(
        "with {:.2}° / {:.2}°, without {:.2}° / {:.2}°",
        with.worst, with.worst_late, before.worst, before.worst_late
    );
    // (measured: 3.59° at worst, 0.73° over the second half, as without)
    assert!(with.steady);
    assert!(with.worst < before.worst + 0.1, "{:.2}°", with.worst);
    assert!(
        with.worst_late < before.worst_late + 0.2,
        "{:.2}°",
        with.worst_late
    );
}

/// The limit of the extension: a bias across the axis that the filter does not know (2 °/s,
/// appearing after the rest) in a slow turn (5 °/s) with some centripetal acceleration
/// (1.5 m/s²): the norm cannot tell it, the axis measured is `atan(2/5)` = 22° off, and the
/// estimate goes there, where without the extension it is about the centripetal tilt off (9°).
/// Bounded both ways so that a change of either shows (docs/extensions.md §1c).
#[test]
fn an_unknown_bias_larger_than_the_centripetal_tilt_costs_its_own_tilt() {
    let motion = car_circle(5.0, 1.5);
    let with = run(Settings::default(), &motion, 300.0, [0.0, -2.0, 0.0]);
    let before = run(without(), &motion, 300.0, [0.0, -2.0, 0.0]);
    println!(
        "with {:.2}° / {:.2}°, without {:.2}° / {:.2}°",
        with.worst, with.worst_late, before.worst, before.worst_late
    );
    assert!(with.steady);
    assert!(
        (15.0..25.0).contains(&with.worst_late),
        "{:.2}°",
        with.worst_late
    );
    assert!(
        before.worst_late < 12.0,
        "without: {:.2}°",
        before.worst_late
    );
}

/// Settings out of range are refused, naming the field.
#[test]
fn invalid_steady_turn_settings_are_refused_with_the_field_name() {
    let d = SteadyTurn::<f64>::default();
    let cases = [
        (
            SteadyTurn {
                min_rate: 0.001,
                ..d
            },
            "steady_turn.min_rate",
        ),
        (
            SteadyTurn {
                min_angle: 0.0,
                ..d
            },
            "steady_turn.min_angle",
        ),
        (
            SteadyTurn {
                max_accel_change: f64::NAN,
                ..d
            },
            "steady_turn.max_accel_change",
        ),
        (
            SteadyTurn {
                max_axis_change: PI,
                ..d
            },
            "steady_turn.max_axis_change",
        ),
        (
            SteadyTurn {
                rate_error: -1.0,
                ..d
            },
            "steady_turn.rate_error",
        ),
    ];
    for (turn, field) in cases {
        let settings = Settings {
            steady_turn: Some(turn),
            ..Settings::default()
        };
        assert_eq!(settings.validate().unwrap_err().field, field);
    }
}

/// A state whose turn detector holds a non-finite or negative number is refused, and the filter
/// keeps its own.
#[test]
fn a_state_with_a_broken_turn_detector_is_refused() {
    let mut f = Dlkf::<f64>::new(Settings::default()).unwrap();
    for _ in 0..200 {
        f.update([0.0, 0.0, 0.2], [0.0, -1.0, -G], None, DT);
    }
    let good = *f.state();
    for broken in [f64::NAN, f64::INFINITY, -1.0] {
        let mut s = good;
        s.turn.angle = broken;
        assert!(f.set_state(&s).is_err());
        if !broken.is_finite() {
            let mut s = good;
            s.turn.start_rate[1] = broken;
            assert!(f.set_state(&s).is_err());
        }
        assert_eq!(f.state(), &good);
    }
}
