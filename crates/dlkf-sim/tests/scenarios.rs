//! Built-in scenarios: they parse, have the advertised lengths and properties, and the
//! noise-free readings are exact (inverse strapdown).

use dlkf_sim::{
    builtin_names, write_csv, NonFiniteSample, Sample, SamplePart, Scenario, ScenarioError,
    Simulation,
};
use nalgebra::{UnitQuaternion, Vector3};

const G: f64 = 9.80665;

/// A scenario's rows, each expected finite (the scenario expected valid).
trait Samples {
    fn samples(&self, seed: u64) -> std::iter::Map<Simulation, fn(SimRow) -> Sample>;
}

type SimRow = Result<Sample, NonFiniteSample>;

impl Samples for Scenario {
    fn samples(&self, seed: u64) -> std::iter::Map<Simulation, fn(SimRow) -> Sample> {
        let finite: fn(SimRow) -> Sample = |s| s.expect("finite");
        self.simulate(seed).expect("valid").map(finite)
    }
}

fn clean(name: &str) -> Vec<Sample> {
    Scenario::builtin(name)
        .expect("built-in parses")
        .noise_free()
        .samples(1)
        .collect()
}

fn to_na(q: &dlkf::Quaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

#[test]
fn every_builtin_parses_and_has_its_length() {
    let expected = [
        ("paper-sinusoidal-pitch", 15_708),
        // 46 holds of 5 s + moves: pitch 8+16+8 s, roll 8+16+8 s, heading 9 s = 303 s.
        ("turntable-static", 30_300),
        ("turntable-dynamic", 12_000),
        ("magnetic-disturbance", 31_120),
        ("self-balancing-vehicle", 3_000),
        // 10 s rest + 42 strides × 0.95 s.
        ("pedestrian-walk", 4_990),
        // 10 s rest + (8 + 6 × 7) strides × 0.95 s.
        ("pedestrian-stairs", 5_750),
        ("static", 448_915),
    ];
    let names: Vec<&str> = builtin_names().collect();
    assert_eq!(names, expected.iter().map(|e| e.0).collect::<Vec<_>>());
    for (name, rows) in expected {
        let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.name, name);
        assert_eq!(s.rows().expect("rows"), rows, "{name}");
    }
    assert!(matches!(
        Scenario::builtin("nope"),
        Err(ScenarioError::UnknownBuiltin(_))
    ));
}

#[test]
fn perfect_gyro_integrates_back_to_the_truth() {
    for name in builtin_names().filter(|n| *n != "static") {
        let samples = clean(name);
        let ts = 0.01;
        let mut q = to_na(&samples[0].truth);
        let mut worst = 0.0f64;
        for s in &samples[1..] {
            q *= UnitQuaternion::from_scaled_axis(Vector3::from(s.gyro) * ts);
            worst = worst.max(q.angle_to(&to_na(&s.truth)));
        }
        assert!(
            worst < 1e-9,
            "{name}: integrated gyro drifts {worst:e} rad from the truth"
        );
    }
}

#[test]
fn accelerometer_at_rest_equals_rotated_gravity() {
    // Turntable holds: the middle of every 5 s hold (the sensor is at the rotation centre).
    let samples = clean("turntable-static");
    let mut holds = 0;
    for s in samples
        .iter()
        .filter(|s| s.gyro.iter().all(|w| w.abs() < 1e-12))
    {
        let g_body = to_na(&s.truth).inverse() * Vector3::new(0.0, 0.0, -G);
        assert!(
            (Vector3::from(s.accel.expect("accelerometer on every row")) - g_body).norm() < 1e-9,
            "t = {}",
            s.t
        );
        holds += 1;
    }
    assert!(holds > 46 * 400, "only {holds} rest samples");
    // Level at the start: +g on the up axis, i.e. −g on the down-pointing z axis.
    assert!(
        (samples[0].accel.expect("accelerometer on every row")[2] + G).abs() < 1e-12
            && samples[0].accel.expect("accelerometer on every row")[0].abs() < 1e-12
    );
}

#[test]
fn accelerometer_signs_at_known_tilts() {
    // f = C_nᵇ(−g): pitch +30° (nose up) → ax = +g/2; roll +30° (right side down) → ay = −g/2.
    let samples = clean("turntable-static");
    let at = |roll: f64, pitch: f64| {
        samples
            .iter()
            .find(|s| {
                let e = s.truth_euler_deg();
                (e[0] - roll).abs() < 1e-9 && (e[1] - pitch).abs() < 1e-9 && e[2].abs() < 1e-9
            })
            .expect("hold present")
            .accel
            .expect("accelerometer on every row")
    };
    let c30 = 30f64.to_radians().cos();
    let a = at(0.0, 30.0);
    assert!(
        (a[0] - G / 2.0).abs() < 1e-9 && a[1].abs() < 1e-9 && (a[2] + G * c30).abs() < 1e-9,
        "{a:?}"
    );
    let a = at(30.0, 0.0);
    assert!(
        a[0].abs() < 1e-9 && (a[1] + G / 2.0).abs() < 1e-9 && (a[2] + G * c30).abs() < 1e-9,
        "{a:?}"
    );
}

#[test]
fn truth_quaternion_follows_the_core_euler_convention() {
    let scenario = Scenario::builtin("turntable-dynamic").expect("parses");
    let motion = scenario.motion.compile().expect("valid");
    for s in scenario.noise_free().samples(1).step_by(997) {
        let e = motion.attitude.eval(s.t);
        let q =
            dlkf::Quaternion::from_euler(dlkf::EulerAngles::from_degrees(e[0].v, e[1].v, e[2].v));
        assert!(q.angle_to(&s.truth) < 1e-7, "t = {}", s.t);
        assert!(s.truth.w >= 0.0);
    }
}

#[test]
fn turntable_holds_reach_the_advertised_angles() {
    let samples = clean("turntable-static");
    let mut seen = std::collections::BTreeSet::new();
    for s in samples
        .iter()
        .filter(|s| s.gyro.iter().all(|w| w.abs() < 1e-12))
    {
        let [r, p, y] = s.truth_euler_deg();
        seen.insert((r.round() as i64, p.round() as i64, y.round() as i64));
        for v in [r, p, y] {
            assert!(
                (v - v.round()).abs() < 1e-9 && v.round() as i64 % 10 == 0,
                "{r} {p} {y}"
            );
        }
    }
    for a in (-80..=80).step_by(10) {
        assert!(
            seen.contains(&(0, a, 0)) && seen.contains(&(a, 0, 0)),
            "{a}° missing"
        );
    }
    for y in (0..=90).step_by(10) {
        assert!(seen.contains(&(0, 0, y)), "heading {y}° missing");
    }
}

#[test]
fn magnetometer_is_the_rotated_field_and_the_rotation_disturbance_keeps_its_norm() {
    let scenario = Scenario::builtin("magnetic-disturbance")
        .expect("parses")
        .noise_free();
    let m_n = scenario.magnetic.field_ned();
    let samples: Vec<Sample> = scenario.samples(3).collect();
    let field = |s: &Sample| Vector3::from(s.mag.expect("mag on every row"));
    for s in samples.iter().filter(|s| s.t < 39.0) {
        assert!((field(s) - to_na(&s.truth).inverse() * m_n).norm() < 1e-9);
    }
    // 90–130 s: the field turns by up to 40° about the vertical while keeping 50 µT.
    let turned: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.t > 96.0 && s.t < 124.0)
        .collect();
    for s in &turned {
        let f = field(s);
        assert!((f.norm() - 50.0).abs() < 1e-9);
        let clean = to_na(&s.truth).inverse() * m_n;
        assert!(f.angle(&clean) > 20f64.to_radians());
    }
    // 40–60 s: an external anomaly changes the norm.
    let s = samples.iter().find(|s| s.t > 50.0).expect("row");
    assert!((field(s).norm() - 50.0).abs() > 5.0);
}

#[test]
fn vehicle_rests_drives_and_stops_with_small_roll() {
    let samples = clean("self-balancing-vehicle");
    let moving = |s: &Sample| s.gyro.iter().any(|w| w.abs() > 1e-9);
    let first = samples.iter().position(moving).expect("moves");
    let last = samples.iter().rposition(moving).expect("moves");
    assert!(
        (samples[first].t - 11.0).abs() < 0.02,
        "starts at {}",
        samples[first].t
    );
    assert!(
        (samples[last].t - 23.0).abs() < 0.02,
        "stops at {}",
        samples[last].t
    );
    let max_roll = samples
        .iter()
        .map(|s| s.truth_euler_deg()[0].abs())
        .fold(0.0, f64::max);
    assert!(max_roll < 1.0 && max_roll > 0.3, "roll peak {max_roll}°");
    // Driving: a = C_b^n f + g; 8 m in 12 s (cycloidal) peaks at 2π·8/12² = 0.349 m/s² forward.
    let accel_n = |s: &Sample| {
        to_na(&s.truth) * Vector3::from(s.accel.expect("accelerometer on every row"))
            + Vector3::new(0.0, 0.0, G)
    };
    let peak_north = samples.iter().map(|s| accel_n(s).x).fold(0.0, f64::max);
    assert!(
        peak_north > 0.3,
        "peak forward acceleration {peak_north} m/s²"
    );
}

#[test]
fn pedestrian_reaches_high_rates_and_accelerations_with_stance_phases() {
    for name in ["pedestrian-walk", "pedestrian-stairs"] {
        let samples = clean(name);
        let rate = samples
            .iter()
            .map(|s| Vector3::from(s.gyro).norm())
            .fold(0.0, f64::max);
        let accel = samples
            .iter()
            .map(|s| Vector3::from(s.accel.expect("accelerometer on every row")).norm())
            .fold(0.0, f64::max);
        assert!(
            rate.to_degrees() > 400.0,
            "{name}: peak rate {}°/s",
            rate.to_degrees()
        );
        assert!(
            accel > 4.0 * G,
            "{name}: peak specific force {} g",
            accel / G
        );
        // Stance: the foot is still with the accelerometer reading g.
        let still = samples
            .iter()
            .filter(|s| {
                s.gyro.iter().all(|w| w.abs() < 1e-12)
                    && (Vector3::from(s.accel.expect("accelerometer on every row")).norm() - G)
                        .abs()
                        < 1e-9
            })
            .count();
        assert!(still > samples.len() / 2, "{name}: {still} stance samples");
    }
    // With the paper's ranges the rate peaks saturate at exactly 450 °/s; no axis exceeds 5 g.
    let noisy: Vec<Sample> = Scenario::builtin("pedestrian-walk")
        .expect("parses")
        .samples(5)
        .collect();
    let max_gyro = noisy
        .iter()
        .flat_map(|s| s.gyro)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let max_accel = noisy
        .iter()
        .flat_map(|s| s.accel.into_iter().flatten())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(max_gyro, 450f64.to_radians());
    assert!(max_accel <= 5.0 * G && max_accel > 4.0 * G, "{max_accel}");
}

#[test]
fn stairs_climb_three_floors_through_six_corners() {
    let Scenario {
        motion: dlkf_sim::MotionSpec::Gait { gait },
        ..
    } = Scenario::builtin("pedestrian-stairs").expect("parses")
    else {
        panic!("gait expected")
    };
    assert_eq!(gait.legs.iter().filter(|l| l.rise_m > 0.0).count(), 6);
    assert_eq!(gait.legs.iter().filter(|l| l.turn_deg == 180.0).count(), 6);
    let motion = dlkf_sim::MotionSpec::Gait { gait: gait.clone() }
        .compile()
        .expect("valid");
    let end = motion.position.eval(gait.duration_s() + 1.0);
    assert!(
        (end[2].v + 9.0).abs() < 1e-9,
        "altitude gain {} m",
        -end[2].v
    );
    let heading = motion.attitude.eval(gait.duration_s() + 1.0)[2].v;
    assert!((heading - 1080.0).abs() < 1e-9, "{heading}");
}

#[test]
fn a_walk_beyond_the_stride_limit_is_an_error_not_an_allocation() {
    let text = "name = \"w\"\nsample_rate_hz = 100.0\nduration_s = 1.0\n[motion]\n\
                type = \"gait\"\n[motion.gait]\nlegs = [{ strides = 1 }, { strides = 1 }]\n";
    let walk = |strides: u32| {
        let mut scenario = Scenario::from_toml_str(text).expect("parses");
        if let dlkf_sim::MotionSpec::Gait { gait } = &mut scenario.motion {
            gait.legs.iter_mut().for_each(|l| l.strides = strides);
        }
        scenario
    };
    let limit = dlkf_sim::GaitSpec::MAX_STRIDES as u32;
    assert!(walk(limit / 2).validate().is_ok());
    // two legs of 4e9 strides: more than u32 in all, which the stride count must not wrap
    for strides in [limit / 2 + 1, 4_000_000_000] {
        let scenario = walk(strides);
        let err = scenario.validate().expect_err("too many strides");
        assert!(err.to_string().contains("strides in all"), "{err}");
        assert!(scenario.simulate(1).is_err());
        let toml = toml::to_string(&scenario).expect("serialises");
        assert!(Scenario::from_toml_str(&toml).is_err());
    }
}

#[test]
fn a_motion_beyond_f64_ends_the_record_with_an_error() {
    let text = "name = \"x\"\nsample_rate_hz = 100\nduration_s = 3\n[motion]\ntype = \"tracks\"\n\
                [motion.attitude_deg]\ntype = \"functions\"\n\
                x = [{ type = \"rate\", rate = 1e308 }]\n";
    // the roll angle 1e308·t degrees overflows at t = 1.8 s
    let scenario = Scenario::from_toml_str(text).expect("parses");
    let rows: Vec<_> = scenario.simulate(1).expect("valid").collect();
    let err = rows.last().expect("a row").expect_err("not finite");
    assert_eq!(
        rows.len(),
        err.index + 1,
        "the iterator ends at the bad row"
    );
    assert!(rows[..err.index].iter().all(Result::is_ok));
    assert_eq!(err.part, SamplePart::Accelerometer);
    assert_eq!(
        err.to_string(),
        "the accelerometer reading of row 181 (t = 1.8 s) is not finite"
    );
    let mut out = Vec::new();
    let written = write_csv(&mut out, scenario.simulate(1).expect("valid")).expect_err("stops");
    let carried = written
        .get_ref()
        .and_then(|e| e.downcast_ref::<NonFiniteSample>());
    assert_eq!(carried, Some(&err));
}

#[test]
fn same_seed_same_bytes() {
    let scenario = Scenario::builtin("turntable-dynamic").expect("parses");
    let csv = |seed| {
        let mut out = Vec::new();
        write_csv(&mut out, scenario.simulate(seed).expect("valid")).expect("write");
        out
    };
    let a = csv(11);
    assert_eq!(a, csv(11));
    assert_ne!(a, csv(12));
    let text = String::from_utf8(a).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg")
    );
    let row: Vec<f64> = lines
        .nth(5)
        .expect("row")
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    assert_eq!(row.len(), 17);
    assert_eq!(row[0], 0.05);
}

#[test]
fn csv_numbers_round_trip_and_slow_magnetometer_leaves_empty_fields() {
    let text = include_str!("../scenarios/turntable-dynamic.toml")
        .replace("[mag]", "[mag]\nrate_hz = 20.0");
    let scenario = Scenario::from_toml_str(&text).expect("parses");
    let samples: Vec<Sample> = scenario.samples(2).take(10).collect();
    let mut out = Vec::new();
    write_csv(&mut out, samples.iter().copied().map(Ok)).expect("write");
    let text = String::from_utf8(out).expect("utf-8");
    for (k, (line, s)) in text.lines().skip(1).zip(&samples).enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 17);
        assert_eq!(s.mag.is_some(), k % 5 == 0, "row {k}");
        if k % 5 != 0 {
            assert_eq!(&fields[7..10], ["", "", ""]);
        }
        let back: f64 = fields[1].parse().expect("number");
        assert_eq!(back, s.gyro[0], "shortest round-trip formatting");
        let qw: f64 = fields[10].parse().expect("number");
        assert!(qw >= 0.0);
    }
}

#[test]
fn timestamp_jitter_is_bounded_and_seeded() {
    let text = include_str!("../scenarios/static.toml").replace(
        "samples = 448915",
        "samples = 2000\ntimestamp_jitter_s = 0.002",
    );
    let scenario = Scenario::from_toml_str(&text).expect("parses");
    let a: Vec<f64> = scenario.samples(4).map(|s| s.t).collect();
    let errors: Vec<f64> = a
        .iter()
        .enumerate()
        .map(|(k, t)| t - k as f64 * 0.01)
        .collect();
    assert!(errors.iter().all(|e| e.abs() <= 0.0045 + 1e-15));
    assert!(a.windows(2).all(|w| w[1] > w[0]), "time increases");
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!((rms / 0.002 - 1.0).abs() < 0.1, "jitter rms {rms}");
    let b: Vec<f64> = scenario.samples(4).map(|s| s.t).collect();
    assert_eq!(a, b);
}

#[test]
fn jittered_rows_are_sampled_at_their_own_timestamps() {
    // noise-free motion with 2 ms jitter: the gyro of row k is the mean rate over the actual
    // interval (t_{k-1}, t_k], so composing exp(ω_k·(t_k − t_{k−1})) reproduces the truth
    let mut scenario = Scenario::builtin("turntable-dynamic")
        .expect("builtin")
        .noise_free();
    scenario.timestamp_jitter_s = Some(0.002);
    let samples: Vec<_> = scenario.samples(3).take(3000).collect();
    let mut q = samples[0].truth;
    let mut worst: f64 = 0.0;
    for w in samples.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let g = b.gyro;
        let rate = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        q = (q * dlkf::Quaternion::from_axis_angle(g, rate * (b.t - a.t))).normalized();
        worst = worst.max(q.angle_to(&b.truth));
    }
    assert!(worst < 1e-9, "integration error {worst} rad");
    let off: f64 = samples
        .iter()
        .enumerate()
        .map(|(k, s)| (s.t - k as f64 * 0.01).abs())
        .fold(0.0, f64::max);
    assert!(off > 1e-4, "the timestamps are jittered ({off} s)");
}

#[test]
fn a_slower_accelerometer_leaves_empty_fields_between_its_readings() {
    // 25 Hz accelerometer in a 100 Hz record: readings on rows 0, 4, 8, …; empty fields elsewhere
    let text =
        include_str!("../scenarios/static.toml").replace("samples = 448915", "samples = 400");
    let mut scenario = Scenario::from_toml_str(&text).expect("parses");
    scenario.accel.rate_hz = Some(25.0);
    let samples: Vec<_> = scenario.samples(1).collect();
    assert!(samples
        .iter()
        .enumerate()
        .all(|(k, s)| s.accel.is_some() == (k % 4 == 0)));
    let mut csv = Vec::new();
    dlkf_sim::write_csv(&mut csv, scenario.simulate(1).expect("valid")).expect("in memory");
    let text = String::from_utf8(csv).expect("UTF-8");
    let row1: Vec<&str> = text.lines().nth(2).expect("row 1").split(',').collect();
    assert_eq!(
        &row1[4..7],
        &["", "", ""],
        "accelerometer fields of row 1: {row1:?}"
    );
    scenario.accel.rate_hz = Some(30.0);
    assert!(scenario.validate().is_err(), "30 Hz does not divide 100 Hz");
}

#[test]
fn parse_errors_name_line_and_column() {
    let text = "name = \"x\"\nsample_rate_hz = 100.0\nduration_s = 1.0\n[motion]\ntype = \"tracks\"\n[motion.attitude_deg]\ntype = \"functions\"\n[gyro]\nrange_deg_s = \"fast\"\n";
    match Scenario::from_toml_str(text) {
        Err(ScenarioError::Parse { location, .. }) => assert_eq!(location, Some((9, 15))),
        other => panic!("expected a parse error, got {other:?}"),
    }
    // a top-level table left out has no place in the text (it said line 1, column 1)
    let e = Scenario::from_toml_str("name = \"x\"\nsample_rate_hz = 100.0\n").unwrap_err();
    assert_eq!(e.to_string(), "missing field `motion`");
    let e = Scenario::from_toml_str(&text.replace(
        "[gyro]\nrange_deg_s = \"fast\"\n",
        "[gyro.errors]\nnoise = [{ type = \"white\" }]\n",
    ))
    .unwrap_err();
    assert!(e.to_string().starts_with("line 9, column "), "{e}");
    let bad = text.replace("\"fast\"", "-1.0");
    assert!(matches!(
        Scenario::from_toml_str(&bad),
        Err(ScenarioError::Sensor(_))
    ));
}

#[test]
fn sensor_noise_in_a_record_matches_its_datasheet_value_and_axes_are_independent() {
    let text = include_str!("../scenarios/static.toml")
        .replace("samples = 448915", "samples = 40000")
        .replace(
            r#"noise = [{ type = "table1", model = "model3" }]"#,
            r#"noise = [{ type = "arw_deg_per_sqrt_h", value = 0.742 }]"#,
        );
    let samples: Vec<Sample> = Scenario::from_toml_str(&text)
        .expect("parses")
        .samples(8)
        .collect();
    let axis = |i: usize| samples.iter().map(|s| s.gyro[i]).collect::<Vec<f64>>();
    let (x, y) = (axis(0), axis(1));
    let n = x.len() as f64;
    let std = (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    // σ = 0.742 · (π/180)/60 · √100 = 2.158e-3 rad/s; relative SE of the std √(1/2n) = 0.35 %.
    assert!((std / 2.1584e-3 - 1.0).abs() < 0.02, "gyro x std {std}");
    let corr = x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / n / (std * std);
    assert!(corr.abs() < 0.02, "x–y correlation {corr}");
    // The accelerometer keeps its own noise (200 µg/√Hz → 0.0196 m/s²) around −g on z.
    let az: Vec<f64> = samples
        .iter()
        .map(|s| s.accel.expect("accelerometer on every row")[2] + G)
        .collect();
    let astd = (az.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    assert!(
        (astd / (200e-6 * G * 10.0) - 1.0).abs() < 0.02,
        "accel z std {astd}"
    );
}
