//! `UnitCheck` on real and simulated recordings: in their right units it never finds a problem
//! (the coherence as given stays above 0.93, clear of the 0.85 it flags, and no other reading
//! leaves less than 0.6 of its incoherence, clear of the 0.25 it flags), and it finds the
//! accelerometer read in the wrong unit on every recording, and the gyro in °/s read as rad/s,
//! the gyro's axes reversed, its x and y columns swapped and each of its axes negated alone
//! exactly on the recordings listed
//! (those that tilt enough between moments of small linear acceleration; docs/cli.md, "Units"). `SaturationCheck` finds the
//! gyro axis that the pedestrian scenarios clip on purpose, and nothing else.
//!
//! Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A Benchmark for Robust Inertial
//! Orientation Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0. The three
//! trials shipped in crates/dlkf-cli/data/broad always; the 11-trial subset from
//! ../shared/data/broad when present (skipped, saying so, when absent).

mod common;

use dlkf::Quaternion;
use dlkf_io::{
    AxisMap, ImuReader, ImuReaderOptions, ImuSample, Reading, SaturationCheck, TimeUnit, UnitCheck,
    UnitProblem,
};
use std::path::PathBuf;

/// The mistakes tried on every recording: the gyro in °/s (scaled by 180/π), the
/// accelerometer in g (scaled by 1/g) and the gyro's axes reversed.
struct Checks {
    right: UnitCheck,
    gyro_in_degrees: UnitCheck,
    accel_in_g: UnitCheck,
    reversed: UnitCheck,
    swapped: UnitCheck,
    /// One gyro axis negated: x, y, z.
    negated: [UnitCheck; 3],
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
            swapped: UnitCheck::new(g),
            negated: core::array::from_fn(|_| UnitCheck::new(g)),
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
        self.swapped.add(&ImuSample {
            gyro: SWAP_XY.apply(s.gyro),
            ..*s
        });
        for (axis, check) in self.negated.iter_mut().enumerate() {
            check.add(&ImuSample {
                gyro: negated(axis).apply(s.gyro),
                ..*s
            });
        }
    }

    /// Asserts what the module promises for a recording called `name`; `tilts`: whether the
    /// °/s mistake is found, `reverses`: whether the reversed axes are, `swaps`: whether the
    /// gyro's x and y columns swapped are, and named, `negates`: whether each of its axes
    /// negated alone is, and the map that undoes it named first (docs/cli.md, "Units").
    fn assert(&self, name: &str, tilts: bool, reverses: bool, swaps: bool, negates: [bool; 3]) {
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
        let c = self
            .right
            .coherence(Reading::AsGiven)
            .expect("a complete window");
        assert!(c > 0.93, "{name}: coherence as given {c}");
        // no other reading is both 0.005 more coherent and leaves less than 0.6 of the
        // incoherence (0.62 at least, pedestrian-stairs; the check flags below 0.25)
        for other in Reading::all().skip(1) {
            let o = self.right.coherence(other).unwrap();
            let close = o < c + 0.005 || 1.0 - o > 0.6 * (1.0 - c);
            assert!(close, "{name}: {other:?} {o} against {c} as given");
        }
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
            let Some(UnitProblem::Gyro { likely, .. }) = found else {
                panic!("{name}: °/s read as rad/s not found: {found:?}");
            };
            assert_eq!(likely[0], Some(Reading::GyroInDegrees), "{name}: {found:?}");
            let text = found.map(|p| p.to_string()).unwrap_or_default();
            assert!(text.contains("--gyro-unit deg/s"), "{name}: {text}");
        }
        let found = self.reversed.problem();
        let named = found.is_some_and(|p| p.to_string().contains("same right-handed body axes"));
        assert_eq!(named, reverses, "{name}: {found:?}");
        // the map that undoes the swap is among those named, or tied with them
        let found = self.swapped.problem();
        assert_eq!(found.is_some(), swaps, "{name}: {found:?}");
        if let Some(UnitProblem::Gyro { best, .. }) = found {
            let undo = self.swapped.coherence(Reading::GyroAxes(SWAP_XY)).unwrap();
            assert!(undo >= best - 0.01, "{name}: {undo} {found:?}");
        }
        for (axis, (check, expected)) in self.negated.iter().zip(negates).enumerate() {
            let found = check.problem();
            assert_eq!(found.is_some(), expected, "{name}: axis {axis}: {found:?}");
            if let Some(UnitProblem::Gyro { likely, .. }) = found {
                let undo = Some(Reading::GyroAxes(negated(axis)));
                assert_eq!(likely[0], undo, "{name}: axis {axis}: {found:?}");
            }
        }
    }
}

/// The gyro's axis `axis` negated.
fn negated(axis: usize) -> AxisMap {
    let mut map = AxisMap::IDENTITY;
    map.negated[axis] = true;
    map
}

/// The gyro's x and y columns swapped.
const SWAP_XY: AxisMap = AxisMap {
    axis: [1, 0, 2],
    negated: [false; 3],
};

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
        let reverses = among(&["01_", "04_", "07_", "24_", "33_"]);
        let swaps = among(&["01_", "04_", "24_", "33_"]);
        checks.assert(&name, tilts, reverses, swaps, [swaps; 3]);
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
        let t = tilts.contains(&name);
        // the sinusoidal pitch turns about y only: x or z negated changes nothing
        let negates = match name {
            "paper-sinusoidal-pitch" => [false, true, false],
            _ => [t; 3],
        };
        checks.assert(name, t, t, t, negates);
    }
}

/// A sensor tumbling at a constant body rate of (0.5, 0.2, 0.1) rad/s for 30 s at 100 Hz, with
/// no linear acceleration and no noise (FRD body, NED: the specific force is `−g` down).
fn tumbling() -> Vec<ImuSample> {
    tumbling_at(100, [0.5, 0.2, 0.1])
}

/// [`tumbling`] at `hz` and the body rate `rate` (rad/s).
fn tumbling_at(hz: u32, rate: [f64; 3]) -> Vec<ImuSample> {
    let speed = (rate[0] * rate[0] + rate[1] * rate[1] + rate[2] * rate[2]).sqrt();
    let axis = rate.map(|w| w / speed);
    (0..30 * hz)
        .map(|k| {
            let t = f64::from(k) / f64::from(hz);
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
/// nothing. Timestamps in milliseconds at 2 kHz (steps of 0.5, below `LONG_STEP`, so that the
/// gyro, not the steps, shows them; a tumble ten times faster, so that a window of 512 samples
/// tilts).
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
    assert!(right.coherence(Reading::AsGiven).unwrap() > 0.999);
    type Mistake = fn(&ImuSample) -> ImuSample;
    let mistakes: [(Mistake, Reading, &str); 3] = [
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
            |s| ImuSample {
                gyro: s.gyro.map(|w| -w),
                ..*s
            },
            Reading::GyroAxes(AxisMap::REVERSED),
            "same right-handed body axes",
        ),
    ];
    for (mistake, reading, advice) in mistakes {
        let problem = check(&mistake).problem();
        let Some(UnitProblem::Gyro {
            as_given, likely, ..
        }) = problem
        else {
            panic!("{reading:?}: {problem:?}");
        };
        let c = check(&mistake).coherence(reading).unwrap();
        assert!(
            c > 0.99 && as_given < 0.85 && likely[0] == Some(reading),
            "{reading:?}: {c} {problem:?}"
        );
        let text = problem.unwrap().to_string();
        assert!(text.contains(advice), "{reading:?}: {text}");
    }
    let mut ms = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in tumbling_at(2000, [5.0, 2.0, 1.0]) {
        ms.add(&ImuSample { t: s.t * 1e3, ..s });
    }
    let problem = ms.problem();
    let Some(UnitProblem::Gyro { likely, .. }) = problem else {
        panic!("milliseconds at 2 kHz: {problem:?}");
    };
    assert_eq!(likely[0], Some(Reading::TimeInMilliseconds), "{problem:?}");
    assert!(problem
        .unwrap()
        .to_string()
        .contains("timestamps in milliseconds?"));
}

/// Time steps shorter than 20 µs on most rows, and on average, are timestamps read in a unit
/// finer than theirs (seconds read with `--time-unit ms`), named by the size of the steps; a
/// 32 kHz gyro, and a logger that stamps each batch of samples read at once with times 1 µs
/// apart, are not.
#[test]
fn short_time_steps_are_a_unit_mistake() {
    // 2000 steps of `step` (as read, s), every `batch`-th one making up the rest of `batch`
    // steps of `period`
    let check = |told: TimeUnit, step: f64, batch: Option<(u32, f64)>| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY).with_time_unit(told);
        let mut t = 0.0;
        for k in 0..2000 {
            t += match batch {
                Some((n, period)) if k % n == 0 => period * f64::from(n) - step * f64::from(n - 1),
                _ => step,
            };
            check.add(&ImuSample {
                t,
                gyro: [1e-3, -2e-3, 0.0],
                accel: Some([0.0, 0.0, -dlkf::STANDARD_GRAVITY]),
                mag: None,
            });
        }
        check.problem()
    };
    use TimeUnit::*;
    assert_eq!(check(Second, 1.0 / 32_000.0, None), None, "32 kHz");
    assert_eq!(check(Second, 1e-6, Some((10, 1e-3))), None, "batches");
    for (told, step, unit, hint) in [
        (
            Millisecond,
            1e-5,
            Some(Second),
            "timestamps in seconds? (--time-unit s)",
        ),
        (
            Microsecond,
            1e-5,
            Some(Millisecond),
            "timestamps in milliseconds? (--time-unit ms)",
        ),
        (
            Nanosecond,
            1e-11,
            Some(Second),
            "timestamps in seconds? (--time-unit s)",
        ),
        (
            Second,
            1e-5,
            None,
            "timestamps in a unit coarser than seconds? (check the time column)",
        ),
    ] {
        let p = check(told, step, None);
        assert_eq!(
            p,
            Some(UnitProblem::ShortTimeSteps {
                short: 1999,
                steps: 1999,
                unit
            }),
            "{told:?}, {step}"
        );
        assert_eq!(p.unwrap().to_string(), format!("1999 of the 1999 time steps are shorter than 20 µs, expected the steps of a sensor sampled at 50 kHz or slower: {hint}"));
    }
}

/// A sensor that does not tilt cannot show which unit its timestamps are in, but time steps of
/// more than 1.5 s on most rows (milliseconds, microseconds or nanoseconds read as seconds)
/// are a unit mistake, named by the size of the steps from 10 Hz to 10 kHz; a few long steps
/// (gaps), a 1 Hz log with jitter and a jump of the clock are not.
#[test]
fn long_time_steps_are_a_unit_mistake() {
    // `rows` steps of `step` (jittered by ±`jitter` of it), every `gap_every`-th one 5 s long
    let check = |step: f64, jitter: f64, gap_every: Option<u32>| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        let mut t = 0.0;
        for k in 0..2000 {
            let wobble = jitter * if k % 2 == 0 { 1.0 } else { -1.0 };
            t += if gap_every.is_some_and(|n| k % n == 0) {
                5.0
            } else {
                step * (1.0 + wobble)
            };
            check.add(&ImuSample {
                t,
                gyro: [1e-3, -2e-3, 0.0],
                accel: Some([0.0, 0.0, -dlkf::STANDARD_GRAVITY]),
                mag: None,
            });
        }
        check.problem()
    };
    assert_eq!(check(0.01, 0.0, None), None);
    assert_eq!(
        check(0.01, 0.0, Some(3)),
        None,
        "a gap on a third of the rows"
    );
    assert_eq!(check(1.0, 0.05, None), None, "1 Hz with ±5 % jitter");
    for hz in [10.0, 100.0, 1000.0, 2000.0] {
        for (scale, unit, option) in [
            (1e3, TimeUnit::Millisecond, "ms"),
            (1e6, TimeUnit::Microsecond, "us"),
            (1e9, TimeUnit::Nanosecond, "ns"),
        ] {
            if hz * 1e3 >= scale * 1.5 {
                continue; // milliseconds above 666 Hz: steps below 1.5, left to the gyro
            }
            let p = check(scale / hz, 0.0, None);
            let unit = match p {
                Some(UnitProblem::TimeSteps {
                    long: 1999,
                    steps: 1999,
                    unit: u,
                }) if u == Some(unit) => unit.name(),
                _ => panic!("{hz} Hz, {scale}: {p:?}"),
            };
            let text = p.unwrap().to_string();
            assert_eq!(text, format!("1999 of the 1999 time steps are longer than 1.5 s, expected the steps of a sensor sampled at 1 Hz or faster: timestamps in {unit}? (--time-unit {option})"));
        }
    }
    // and on a tilting sensor, before the gyro's scattered readings are blamed on its axes
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in tumbling() {
        check.add(&ImuSample { t: s.t * 1e6, ..s });
    }
    let p = check.problem();
    assert!(
        matches!(
            p,
            Some(UnitProblem::TimeSteps {
                unit: Some(TimeUnit::Microsecond),
                ..
            })
        ),
        "{p:?}"
    );
    // a clock that jumps once (a placeholder 0 before Unix times) is no unit mistake, and the
    // gyro's check goes on after it (the step after the jump starts at it)
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for (k, s) in tumbling().iter().enumerate() {
        let t = if k == 0 { 0.0 } else { 1.7e9 + s.t };
        check.add(&ImuSample { t, ..*s });
    }
    assert_eq!(check.problem(), None);
    assert!(check.coherence(Reading::AsGiven).unwrap() > 0.999);
}

/// A sensor turning about each of its axes in turn and about two oblique axes, 1 s each, at
/// 1.2–2 rad/s, 100 Hz.
fn turning_about_each_axis() -> Vec<ImuSample> {
    let rates: [[f64; 3]; 8] = [
        [1.6, 0.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 1.2],
        [-1.4, 0.0, 0.0],
        [0.0, -1.8, 0.0],
        [0.0, 0.0, -1.5],
        [1.0, 1.0, 0.0],
        [0.0, -1.0, 1.0],
    ];
    let mut q = Quaternion::identity();
    (0..3000u32)
        .map(|k| {
            let segment = |k: u32| rates[(k / 100) as usize % rates.len()];
            let rate = segment(k);
            let f = q.conjugate().rotate([0.0, 0.0, -dlkf::STANDARD_GRAVITY]);
            let sample = ImuSample {
                t: f64::from(k) * 0.01,
                gyro: rate,
                accel: Some(f),
                mag: None,
            };
            // the rate holds over the step to the next sample (as `dlkf_io::step` applies it)
            let next = segment(k + 1);
            let speed = (next[0] * next[0] + next[1] * next[1] + next[2] * next[2]).sqrt();
            q = q * Quaternion::from_axis_angle(next, 0.01 * speed);
            sample
        })
        .collect()
}

/// The gyro's columns in any of the 47 other orders and signs are found on a sensor turning
/// about each of its axes (coherence as given 0.66 at most), and the map that undoes the mistake
/// is named first. A motion with fewer axes shows less: on a sensor turning about one fixed
/// axis, `(gx, −gy, gz)` on the rate `(0.5, 0.2, 0.1)` rad/s of `tumbling` (the axis moved by
/// 43°) leaves a coherence of 0.92 and is not flagged; with the same segments at 0.7–1.3 rad/s
/// and no oblique ones, two of the 47 maps gave 0.86–0.87.
#[test]
fn every_other_order_and_sign_of_the_gyro_columns_is_named() {
    let record = turning_about_each_axis();
    let mut right = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in &record {
        right.add(s);
    }
    assert_eq!(right.problem(), None);
    assert!(right.coherence(Reading::AsGiven).unwrap() > 0.999);
    for mistake in AxisMap::all().skip(1) {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        for s in &record {
            check.add(&ImuSample {
                gyro: mistake.apply(s.gyro),
                ..*s
            });
        }
        let undo = AxisMap::all()
            .find(|m| m.apply(mistake.apply([1.0, 2.0, 3.0])) == [1.0, 2.0, 3.0])
            .unwrap();
        let problem = check.problem();
        let Some(UnitProblem::Gyro { likely, .. }) = problem else {
            panic!("{mistake}: {problem:?}");
        };
        assert_eq!(
            likely[0],
            Some(Reading::GyroAxes(undo)),
            "{mistake}: {problem:?}"
        );
        assert!(
            check.coherence(Reading::GyroAxes(undo)).unwrap() > 0.999,
            "{mistake}"
        );
        let text = problem.unwrap().to_string();
        assert!(text.contains(&format!("= {undo}")), "{text}");
    }
}

/// Hand-known maps: their text, what they do to a vector, and the rotations among them.
#[test]
fn axis_maps_by_hand() {
    let swap = AxisMap {
        axis: [1, 0, 2],
        negated: [false, false, true],
    };
    assert_eq!(swap.to_string(), "(gy, gx, −gz)");
    assert_eq!(swap.apply([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]);
    assert_eq!(AxisMap::REVERSED.to_string(), "(−gx, −gy, −gz)");
    assert_eq!(AxisMap::all().count(), 48);
    assert_eq!(AxisMap::all().next(), Some(AxisMap::IDENTITY));
    let mut distinct: Vec<[f64; 3]> = AxisMap::all().map(|m| m.apply([1.0, 2.0, 3.0])).collect();
    distinct.sort_by(|a, b| a.partial_cmp(b).unwrap());
    distinct.dedup();
    assert_eq!(distinct.len(), 48);
}

/// A pitch sinusoid of 20° at 1 rad/s for 150 s at 100 Hz with a gyro bias of `bias_deg_s` on
/// x, noise-free.
fn pitching_with_a_bias(bias_deg_s: f64) -> Vec<ImuSample> {
    (0..15_000u32)
        .map(|k| {
            let t = f64::from(k) * 0.01;
            let pitch = 20f64.to_radians() * t.sin();
            let rate = 20f64.to_radians() * t.cos();
            let q = Quaternion::from_euler(dlkf::EulerAngles::new(0.0, pitch, 0.0));
            ImuSample {
                t,
                gyro: [bias_deg_s.to_radians(), rate, 0.0],
                accel: Some(q.conjugate().rotate([0.0, 0.0, -dlkf::STANDARD_GRAVITY])),
                mag: None,
            }
        })
        .collect()
}

/// A gyro bias costs coherence, and an axis map that moves it onto an axis the motion does not
/// turn about wins some back. On a pitch sinusoid, 5 °/s on x is no mistake (0.008 more
/// coherent under the best map, below the 0.02 margin); 10 °/s is flagged as one (the limit
/// that docs/cli.md states).
#[test]
fn a_gyro_bias_is_no_axis_mistake() {
    let check = |bias: f64| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        pitching_with_a_bias(bias).iter().for_each(|s| check.add(s));
        check
    };
    let five = check(5.0);
    let as_given = five.coherence(Reading::AsGiven).unwrap();
    let best = Reading::all()
        .skip(1)
        .map(|r| five.coherence(r).unwrap())
        .fold(0.0, f64::max);
    println!("5 °/s: {as_given:.4} as given, {best:.4} at best");
    assert!(best - as_given < 0.01 && 1.0 - best < 0.1 * (1.0 - as_given));
    assert_eq!(five.problem(), None);
    assert!(check(10.0).problem().is_some());
    assert_eq!(check(0.0).problem(), None);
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
            check.coherence(Reading::AsGiven).unwrap() < 0.85,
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
    assert_eq!(check.coherence(Reading::AsGiven), None);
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
    assert!(check.coherence(Reading::AsGiven).unwrap() > 0.999);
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
