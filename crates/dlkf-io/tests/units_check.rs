//! `UnitCheck` on real and simulated recordings: in their right units it never finds a problem
//! (the coherence as given stays above 0.93, clear of the 0.85 it flags), and it finds the
//! accelerometer read in the wrong unit on every recording, and the gyro in °/s read as rad/s
//! and the gyro's axes reversed exactly on the recordings listed (those that tilt enough between
//! moments of small linear acceleration; docs/cli.md, "Units"). `SaturationCheck` finds the
//! gyro axis that the pedestrian scenarios clip on purpose, and nothing else.
//!
//! Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A Benchmark for Robust Inertial
//! Orientation Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0. The three
//! trials shipped in crates/dlkf-cli/data/broad always; the 11-trial subset from
//! ../shared/data/broad when present (skipped, saying so, when absent).

mod common;

use dlkf::Quaternion;
use dlkf_io::{
    ImuReader, ImuReaderOptions, ImuSample, Reading, SaturationCheck, UnitCheck, UnitProblem,
};
use std::path::PathBuf;

/// The mistakes tried on every recording: the gyro in °/s (scaled by 180/π), the
/// accelerometer in g (scaled by 1/g) and the gyro's axes reversed.
struct Checks {
    right: UnitCheck,
    gyro_in_degrees: UnitCheck,
    accel_in_g: UnitCheck,
    reversed: UnitCheck,
    saturation: SaturationCheck,
}

impl Checks {
    fn new() -> Self {
        let g = dlkf::STANDARD_GRAVITY;
        Self {
            right: UnitCheck::new(g),
            gyro_in_degrees: UnitCheck::new(g),
            accel_in_g: UnitCheck::new(g),
            reversed: UnitCheck::new(g),
            saturation: SaturationCheck::new(),
        }
    }

    fn add(&mut self, s: &ImuSample) {
        self.right.add(s);
        self.saturation.add(s);
        self.gyro_in_degrees.add(&ImuSample {
            gyro: s.gyro.map(f64::to_degrees),
            ..*s
        });
        self.accel_in_g.add(&ImuSample {
            accel: s.accel.map(|a| a.map(|v| v / dlkf::STANDARD_GRAVITY)),
            ..*s
        });
        self.reversed.add(&ImuSample {
            gyro: s.gyro.map(|w| -w),
            ..*s
        });
    }

    /// Asserts what the module promises for a recording called `name`; `tilts`: whether the
    /// °/s mistake is found, `reverses`: whether the reversed axes are (docs/cli.md, "Units").
    fn assert(&self, name: &str, tilts: bool, reverses: bool) {
        assert_eq!(self.right.problem(), None, "{name}");
        // the pedestrian scenarios' ±450 °/s gyro range clips the foot's swing, on purpose
        let clipped: Vec<(&str, f64)> = if name.starts_with("pedestrian-") {
            vec![("gy", -450f64.to_radians())]
        } else {
            vec![]
        };
        let found: Vec<(&str, f64)> = self
            .saturation
            .findings()
            .iter()
            .map(|s| (s.column, s.value))
            .collect();
        assert_eq!(found, clipped, "{name}");
        let c = self.right.coherence().expect("a complete window");
        assert!(c[0] > 0.93, "{name}: coherence as given {c:?}");
        let accel = self.accel_in_g.problem();
        assert!(
            matches!(accel, Some(UnitProblem::AccelMagnitude { .. })),
            "{name}: {accel:?}"
        );
        let text = accel.map(|p| p.to_string()).unwrap_or_default();
        assert!(text.contains("--accel-unit g"), "{name}: {text}");
        let found = self.gyro_in_degrees.problem();
        assert_eq!(found.is_some(), tilts, "{name}: {found:?}");
        if tilts {
            let Some(UnitProblem::Gyro { coherence }) = found else {
                panic!("{name}: °/s read as rad/s not found: {found:?}");
            };
            let best = coherence[1..].iter().copied().fold(0.0, f64::max);
            assert!(coherence[1] >= best - 0.01, "{name}: {coherence:?}");
            let text = found.map(|p| p.to_string()).unwrap_or_default();
            assert!(text.contains("--gyro-unit deg/s"), "{name}: {text}");
        }
        let found = self.reversed.problem();
        let named = found.is_some_and(|p| p.to_string().contains("same right-handed body axes"));
        assert_eq!(named, reverses, "{name}: {found:?}");
    }
}

fn check_trials(files: &[PathBuf]) {
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mut reader = ImuReader::open(path, &ImuReaderOptions::default()).unwrap();
        let mut checks = Checks::new();
        while let Some(s) = reader.next_sample().unwrap() {
            checks.add(&s);
        }
        let among = |list: &[&str]| list.iter().any(|p| name.starts_with(p));
        let tilts = among(&["01_", "04_", "07_", "24_", "29_", "33_"]);
        checks.assert(&name, tilts, among(&["01_", "04_", "24_", "33_"]));
    }
}

#[test]
fn shipped_broad_trials() {
    let dir = common::shipped();
    let files = common::trials(&dir);
    assert_eq!(files.len(), 3, "{}", dir.display());
    check_trials(&files);
}

#[test]
fn broad_subset_when_present() {
    let dir = common::subset();
    let files = common::trials(&dir);
    if files.is_empty() {
        eprintln!(
            "the BROAD subset ({}) is not present: skipped",
            dir.display()
        );
        return;
    }
    check_trials(&files);
}

/// The rows of a scenario (seed 0) as `dlkf filter` reads them.
fn rows(scenario: &dlkf_sim::Scenario) -> impl Iterator<Item = ImuSample> {
    scenario.simulate(0).unwrap().map(|s| {
        let s = s.expect("finite");
        ImuSample {
            t: s.t,
            gyro: s.gyro,
            accel: s.accel,
            mag: s.mag,
        }
    })
}

#[test]
fn simulated_scenarios() {
    for name in dlkf_sim::builtin_names() {
        let scenario = dlkf_sim::Scenario::builtin(name).unwrap();
        let mut checks = Checks::new();
        rows(&scenario).for_each(|s| checks.add(&s));
        let tilts = [
            "magnetic-disturbance",
            "paper-sinusoidal-pitch",
            "turntable-dynamic",
        ];
        checks.assert(
            name,
            tilts.contains(&name),
            name == "paper-sinusoidal-pitch",
        );
    }
}

/// A sensor tumbling at a constant body rate of (0.5, 0.2, 0.1) rad/s for 30 s at 100 Hz, with
/// no linear acceleration and no noise (FRD body, NED: the specific force is `−g` down).
fn tumbling() -> Vec<ImuSample> {
    let rate: [f64; 3] = [0.5, 0.2, 0.1];
    let speed = (rate[0] * rate[0] + rate[1] * rate[1] + rate[2] * rate[2]).sqrt();
    let axis = rate.map(|w| w / speed);
    (0..3000)
        .map(|k| {
            let t = f64::from(k) * 0.01;
            let q = Quaternion::from_axis_angle(axis, speed * t);
            let f = q.conjugate().rotate([0.0, 0.0, -dlkf::STANDARD_GRAVITY]);
            ImuSample {
                t,
                gyro: rate,
                accel: Some(f),
                mag: None,
            }
        })
        .collect()
}

/// Each mistake is found on a tumbling sensor and told what to correct; the right units show
/// nothing.
#[test]
fn each_mistake_is_named() {
    let record = tumbling();
    let check = |mistake: &dyn Fn(&ImuSample) -> ImuSample| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        for s in &record {
            check.add(&mistake(s));
        }
        check
    };
    let right = check(&|s| *s);
    assert_eq!(right.problem(), None);
    assert!(right.coherence().unwrap()[0] > 0.999);
    type Mistake = fn(&ImuSample) -> ImuSample;
    let mistakes: [(Mistake, Reading, &str); 4] = [
        (
            |s| ImuSample {
                gyro: s.gyro.map(f64::to_degrees),
                ..*s
            },
            Reading::GyroInDegrees,
            "--gyro-unit deg/s",
        ),
        (
            |s| ImuSample {
                gyro: s.gyro.map(f64::to_radians),
                ..*s
            },
            Reading::GyroInRadians,
            "--gyro-unit rad/s",
        ),
        (
            |s| ImuSample { t: s.t * 1e3, ..*s },
            Reading::TimeInMilliseconds,
            "milliseconds",
        ),
        (
            |s| ImuSample {
                gyro: s.gyro.map(|w| -w),
                ..*s
            },
            Reading::GyroReversed,
            "same right-handed body axes",
        ),
    ];
    for (mistake, reading, advice) in mistakes {
        let problem = check(&mistake).problem();
        let Some(UnitProblem::Gyro { coherence }) = problem else {
            panic!("{reading:?}: {problem:?}");
        };
        let k = Reading::ALL.iter().position(|r| *r == reading).unwrap();
        assert!(
            coherence[k] > 0.99 && coherence[0] < 0.85,
            "{reading:?}: {coherence:?}"
        );
        let text = problem.unwrap().to_string();
        assert!(text.contains(advice), "{reading:?}: {text}");
    }
}

/// A static sensor with a large gyro bias (3 °/s at 10 Hz, 25 °/s at 100 Hz: within the
/// zero-rate spread of cheap MEMS gyros) shows nothing: it does not tilt.
#[test]
fn a_static_gyro_bias_is_no_unit_mistake() {
    for (rate, bias) in [(10.0, 3.0_f64), (100.0, 25.0)] {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        for k in 0..20_000 {
            check.add(&ImuSample {
                t: f64::from(k) / rate,
                gyro: [bias.to_radians(), -bias.to_radians(), 0.0],
                accel: Some([0.01, -0.02, -dlkf::STANDARD_GRAVITY]),
                mag: None,
            });
        }
        assert!(
            check.coherence().unwrap()[0] < 0.85,
            "{rate} Hz: the bias integrated"
        );
        assert_eq!(check.problem(), None, "{rate} Hz");
    }
}

/// One glitch (an accelerometer reading of 1e9 m/s², a gyro reading of 1e200 rad/s) neither
/// flags the accelerometer nor switches the gyro check off.
#[test]
fn a_glitch_is_no_unit_mistake() {
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for (k, s) in tumbling().iter().enumerate() {
        let glitch = match k {
            100 => ImuSample {
                accel: Some([1e9, 0.0, 0.0]),
                ..*s
            },
            200 => ImuSample {
                gyro: [1e200, 0.0, 0.0],
                ..*s
            },
            _ => *s,
        };
        check.add(&ImuSample {
            gyro: glitch.gyro.map(f64::to_degrees),
            ..glitch
        });
    }
    assert!(
        matches!(check.problem(), Some(UnitProblem::Gyro { .. })),
        "{:?}",
        check.problem()
    );
}

/// Too short a recording (less than one window) shows nothing of the gyro; NaN and zero
/// readings are left out.
#[test]
fn short_records_and_bad_readings_show_nothing() {
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in &tumbling()[..dlkf_io::units_check::WINDOW as usize - 1] {
        check.add(&ImuSample {
            gyro: s.gyro.map(f64::to_degrees),
            ..*s
        });
    }
    assert_eq!(check.coherence(), None);
    assert_eq!(check.problem(), None);
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in &tumbling() {
        check.add(s);
        for (gyro, accel) in [([f64::NAN; 3], s.accel), (s.gyro, Some([0.0; 3]))] {
            // a row left out, then one whose accelerometer reading is left out
            let t = s.t + 0.005;
            check.add(&ImuSample {
                t,
                gyro,
                accel,
                mag: None,
            });
        }
    }
    assert_eq!(check.problem(), None);
    assert!(check.coherence().unwrap()[0] > 0.999);
    assert!((check.accel_mean_norm().unwrap() - dlkf::STANDARD_GRAVITY).abs() < 1e-9);
}

/// Without noise a constant rate repeats its value exactly; no built-in motion turns fast
/// enough for that to look like a saturated gyro (≥ 2 rad/s).
#[test]
fn noise_free_scenarios_have_no_saturated_axis() {
    for name in dlkf_sim::builtin_names() {
        let scenario = dlkf_sim::Scenario::builtin(name).unwrap().noise_free();
        let mut check = SaturationCheck::new();
        rows(&scenario).for_each(|s| check.add(&s));
        assert_eq!(check.findings(), vec![], "{name}");
    }
}
