//! `UnitCheck` on real and simulated recordings: in their right units it never finds a problem
//! (the coherence as given stays above 0.93, clear of the 0.85 it flags, and no other reading
//! leaves less than 0.6 of its incoherence, clear of the 0.25 it flags), and it finds the
//! accelerometer read in the wrong unit on every recording, and the gyro in °/s read as rad/s,
//! the gyro's axes reversed, its x and y columns swapped and each of its axes negated alone
//! exactly on the recordings listed
//! (those that tilt enough between moments of small linear acceleration; docs/cli.md, "Units"),
//! and where they do not, the magnetometer's readings show most of these gyro mistakes, and a
//! magnetometer in an MPU-9250's AK8963 axes on every recording that turns enough.
//! `SaturationCheck` finds the gyro axis that the pedestrian scenarios clip on purpose, and
//! nothing else.
//!
//! Data: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A Benchmark for Robust Inertial
//! Orientation Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0. The three
//! trials shipped in crates/dlkf-cli/data/broad always; the 11-trial subset from
//! ../shared/data/broad when present (skipped, saying so, when absent).

mod common;

use dlkf::Quaternion;
use dlkf_io::{
    AxisMap, ImuReader, ImuReaderOptions, ImuSample, MagReading, Reading, SaturationCheck,
    TimeUnit, UnitCheck, UnitProblem,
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
    /// The magnetometer in an MPU-9250's AK8963 axes.
    mag_ak8963: UnitCheck,
    /// A gyro bias of 2 °/s on each axis (of opposite sign on y).
    biased: UnitCheck,
    /// The rows added, and the first problem of `right` asked for every 512 rows, as a live
    /// stream asks (`dlkf filter` from a pipe).
    rows: u64,
    live: Option<UnitProblem>,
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
            mag_ak8963: UnitCheck::new(g),
            biased: UnitCheck::new(g),
            rows: 0,
            live: None,
            saturation: SaturationCheck::new(),
        }
    }

    fn add(&mut self, s: &ImuSample) {
        self.right.add(s);
        self.rows += 1;
        if self.rows % 512 == 0 && self.live.is_none() {
            self.live = self.right.problem();
        }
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
        self.mag_ak8963.add(&ImuSample {
            mag: s.mag.map(|m| AK8963.apply(m)),
            ..*s
        });
        let bias = 2f64.to_radians();
        self.biased.add(&ImuSample {
            gyro: [s.gyro[0] + bias, s.gyro[1] - bias, s.gyro[2] + bias],
            ..*s
        });
    }

    /// Asserts what the module promises for a recording called `name`; `tilts`: whether the
    /// °/s mistake is found, `reverses`: whether the reversed axes are, `swaps`: whether the
    /// gyro's x and y columns swapped are, and named, `negates`: whether each of its axes
    /// negated alone is, and the map that undoes it named first (docs/cli.md, "Units");
    /// `turns`: whether the magnetometer in the AK8963's axes is found, and named. In the right
    /// units nothing is found, at the end or so far at any 512th row, nor with a gyro bias of
    /// 2 °/s. Returns how many of the six gyro mistakes the accelerometer's
    /// readings show, and how many more the magnetometer's.
    fn assert(&self, name: &str, flags: Flags) -> [u32; 2] {
        let Flags {
            tilts,
            reverses,
            swaps,
            negates,
            turns,
        } = flags;
        assert_eq!(self.right.problem(), None, "{name}");
        assert_eq!(self.live, None, "{name}: so far");
        assert_eq!(self.biased.problem(), None, "{name}");
        let mut tally = [0; 2];
        let mut by_accelerometer = |check: &UnitCheck, undo: Reading| {
            let found = found_by(check, undo);
            tally[0] += u32::from(found == Found::ByAccelerometer);
            tally[1] += u32::from(found == Found::ByMagnetometer);
            found == Found::ByAccelerometer
        };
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
        // a gyro mistake that the accelerometer's readings do not show can show against the
        // magnetometer's (`found_by` checks its naming)
        let found = self.gyro_in_degrees.problem();
        let undo = Reading::GyroInDegrees;
        assert_eq!(
            by_accelerometer(&self.gyro_in_degrees, undo),
            tilts,
            "{name}: {found:?}"
        );
        if tilts {
            let Some(UnitProblem::Gyro { likely, .. }) = found else {
                panic!("{name}: °/s read as rad/s not found: {found:?}");
            };
            assert_eq!(likely[0], Some(Reading::GyroInDegrees), "{name}: {found:?}");
            let text = found.map(|p| p.to_string()).unwrap_or_default();
            assert!(text.contains("--gyro-unit deg/s"), "{name}: {text}");
        }
        let found = self.reversed.problem();
        let named = by_accelerometer(&self.reversed, Reading::GyroAxes(AxisMap::REVERSED))
            && found.is_some_and(|p| p.to_string().contains("same right-handed body axes"));
        assert_eq!(named, reverses, "{name}: {found:?}");
        // the map that undoes the swap is among those named, or tied with them
        let found = self.swapped.problem();
        let by = by_accelerometer(&self.swapped, Reading::GyroAxes(SWAP_XY));
        assert_eq!(by, swaps, "{name}: {found:?}");
        if let Some(UnitProblem::Gyro { best, .. }) = found {
            let undo = self.swapped.coherence(Reading::GyroAxes(SWAP_XY)).unwrap();
            assert!(undo >= best - 0.01, "{name}: {undo} {found:?}");
        }
        for (axis, (check, expected)) in self.negated.iter().zip(negates).enumerate() {
            let found = check.problem();
            let by = by_accelerometer(check, Reading::GyroAxes(negated(axis)));
            assert_eq!(by, expected, "{name}: axis {axis}: {found:?}");
            if let Some(UnitProblem::Gyro { likely, .. }) = found {
                let undo = Some(Reading::GyroAxes(negated(axis)));
                assert_eq!(likely[0], undo, "{name}: axis {axis}: {found:?}");
            }
        }
        self.assert_mag(name, turns);
        tally
    }

    /// The magnetometer's part of [`Self::assert`]: in its right axes no other reading (the
    /// magnetometer's columns but the negation of all three, which explains the same, the
    /// gyro's units and reflections) leaves less than 0.9 of the scatter the readings as given
    /// leave unexplained (the check flags at 0.35); in the AK8963's axes the map that undoes
    /// them (the same map: a half turn) is named, or tied with those named, when `turns`.
    fn assert_mag(&self, name: &str, turns: bool) {
        let as_given = MagReading::Columns(AxisMap::IDENTITY);
        let Some(given) = self.right.mag_explained(as_given) else {
            // no window turned enough
            assert!(!turns, "{name}");
            assert_eq!(self.mag_ak8963.problem(), None, "{name}");
            return;
        };
        // 0.91–0.997
        assert!(given > 0.9, "{name}: {given} explained as given");
        let maps = AxisMap::all().filter(|m| *m != AxisMap::IDENTITY && *m != AxisMap::REVERSED);
        let reflections = AxisMap::all().filter(|m| {
            let reflection = MagReading::Gyro(Reading::GyroAxes(*m));
            self.right.mag_explained(reflection).is_some()
        });
        let others = maps
            .map(MagReading::Columns)
            .chain([Reading::GyroInDegrees, Reading::TimeInMilliseconds].map(MagReading::Gyro))
            .chain(reflections.map(|m| MagReading::Gyro(Reading::GyroAxes(m))));
        for reading in others {
            // a reading whose integration never turned enough explains nothing
            let Some(e) = self.right.mag_explained(reading) else {
                continue;
            };
            assert!(
                1.0 - e >= 0.9 * (1.0 - given),
                "{name}: {reading:?} {e} against {given} as given"
            );
        }
        let found = self.mag_ak8963.problem();
        assert_eq!(found.is_some(), turns, "{name}: {found:?}");
        if let Some(UnitProblem::Magnetometer(p)) = found {
            let undo = MagReading::Columns(AK8963);
            assert!(names(&self.mag_ak8963, &p, undo), "{name}: {p:?}");
            // 0.005–0.33 (the check flags at 0.35; the slow translations of BROAD's trials 12
            // and 14 are the closest, 0.33 and 0.22)
            let ratio = (1.0 - p.best) / (1.0 - p.as_given);
            assert!(ratio < 0.33, "{name}: {ratio} {p:?}");
            let text = found.unwrap().to_string();
            let named = text.contains("the magnetometer's columns read as (mx, my, mz) = (")
                && (text.contains("(my, mx, −mz)") || p.more > 0);
            assert!(named, "{name}: {text}");
        }
    }
}

/// Which readings show a gyro mistake.
#[derive(Debug, PartialEq)]
enum Found {
    ByAccelerometer,
    ByMagnetometer,
    Not,
}

/// Which readings show the gyro mistake of `check`, which `undo` undoes; found against the
/// magnetometer's (where the recording does not tilt enough), `undo` must be among the readings
/// it names, or tied with them.
fn found_by(check: &UnitCheck, undo: Reading) -> Found {
    match check.problem() {
        Some(UnitProblem::Magnetometer(p)) => {
            assert!(names(check, &p, MagReading::Gyro(undo)), "{undo:?}: {p:?}");
            Found::ByMagnetometer
        }
        Some(_) => Found::ByAccelerometer,
        None => Found::Not,
    }
}

/// Whether `p`, found by `check`, names `reading` or counts it among the others as likely.
fn names(check: &UnitCheck, p: &dlkf_io::MagProblem, reading: MagReading) -> bool {
    let e = check.mag_explained(reading).unwrap();
    let tied = 1.0 - e <= f64::max(2.0 * (1.0 - p.best), 1e-3);
    p.likely.contains(&Some(reading)) || (tied && p.more > 0)
}

/// What [`Checks::assert`] expects of a recording.
struct Flags {
    tilts: bool,
    reverses: bool,
    swaps: bool,
    negates: [bool; 3],
    turns: bool,
}

/// An MPU-9250's magnetometer (AK8963) reads `(y, x, −z)` of its gyro's axes.
const AK8963: AxisMap = AxisMap {
    axis: [1, 0, 2],
    negated: [false, false, true],
};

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

/// Checks the trials; returns the tally of [`Checks::assert`] summed over them.
fn check_trials(files: &[PathBuf]) -> [u32; 2] {
    let mut sum = [0; 2];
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
        let flags = Flags {
            tilts,
            reverses,
            swaps,
            negates: [swaps; 3],
            turns: true,
        };
        let tally = checks.assert(&name, flags);
        sum = [sum[0] + tally[0], sum[1] + tally[1]];
    }
    sum
}

#[test]
fn shipped_broad_trials() {
    let dir = common::shipped();
    let files = common::trials(&dir);
    assert_eq!(files.len(), 3, "{}", dir.display());
    // of the 18 gyro mistakes on the three trials; the magnetometer's: two of the six on 07
    // and four on 14
    assert_eq!(check_trials(&files), [8, 6]);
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
    // of the 66 gyro mistakes on the eleven trials; the magnetometer's shows all six on 16
    // and 21, where the accelerometer's shows none
    assert_eq!(check_trials(&files), [27, 29]);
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
    let mut sum = [0; 2];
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
        // the self-balancing vehicle pitches a few degrees and turns little: no window turns
        // enough for the magnetometer's check
        let turns = !["static", "self-balancing-vehicle"].contains(&name);
        let flags = Flags {
            tilts: t,
            reverses: t,
            swaps: t,
            negates,
            turns,
        };
        let tally = checks.assert(name, flags);
        sum = [sum[0] + tally[0], sum[1] + tally[1]];
    }
    // of the 48 gyro mistakes on the eight scenarios; the magnetometer's on turntable-static
    // and the pedestrian scenarios
    assert_eq!(sum, [16, 16]);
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
        // `as_given` is with the recording's gyro bias fitted: on this steady tumble a gyro
        // 57 times too slow reads as a bias of 0.54 rad/s, which the fit (at most 0.2 rad/s)
        // explains in part
        let without = check(&mistake).coherence(Reading::AsGiven).unwrap();
        assert!(
            c > 0.99 && without < 0.85 && as_given < 0.9 && likely[0] == Some(reading),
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
    // the Earth's field (NED, µT) and a hard iron of twice its size (body axes)
    const FIELD: [f64; 3] = [18.0, -2.0, 44.0];
    const HARD_IRON: [f64; 3] = [60.0, -75.0, 40.0];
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
            let m = q.conjugate().rotate(FIELD);
            let sample = ImuSample {
                t: f64::from(k) * 0.01,
                gyro: rate,
                accel: Some(f),
                mag: Some(core::array::from_fn(|i| m[i] + HARD_IRON[i])),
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
        let undo = undo(mistake);
        let problem = check.problem();
        let Some(UnitProblem::Gyro { likely, .. }) = problem else {
            panic!("{mistake:?}: {problem:?}");
        };
        assert_eq!(
            likely[0],
            Some(Reading::GyroAxes(undo)),
            "{mistake:?}: {problem:?}"
        );
        assert!(
            check.coherence(Reading::GyroAxes(undo)).unwrap() > 0.999,
            "{mistake:?}"
        );
        let text = problem.unwrap().to_string();
        assert!(text.contains(&format!("= {}", undo.columns('g'))), "{text}");
    }
}

/// The map that undoes `mistake`.
fn undo(mistake: AxisMap) -> AxisMap {
    AxisMap::all()
        .find(|m| m.apply(mistake.apply([1.0, 2.0, 3.0])) == [1.0, 2.0, 3.0])
        .unwrap()
}

/// [`turning_about_each_axis`] with its magnetometer's columns under `map` and each reading
/// passed through `iron` first.
fn magnetometer_under(map: AxisMap, iron: fn([f64; 3]) -> [f64; 3]) -> UnitCheck {
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for s in turning_about_each_axis() {
        check.add(&ImuSample {
            mag: s.mag.map(|m| map.apply(iron(m))),
            ..s
        });
    }
    check
}

/// The magnetometer's columns in any order and signs but all three negated (which explains the
/// same: a field of the other hemisphere) are found on the sensor turning about each of its
/// axes, with its hard iron, and the map that undoes the mistake (or that map negated) is named
/// first; soft iron of up to 15 % and a hard iron of twice the field are no mistake.
#[test]
fn every_other_order_and_sign_of_the_magnetometer_columns_is_named() {
    let right = magnetometer_under(AxisMap::IDENTITY, |m| m);
    assert_eq!(right.problem(), None);
    // not 1: a reading is rotated by the orientation of the next integrated row, up to three
    // rows after (at 2 rad/s and 100 Hz, up to 3.4°)
    let e = right
        .mag_explained(MagReading::Columns(AxisMap::IDENTITY))
        .unwrap();
    assert!(e > 0.998, "{e}");
    for mistake in AxisMap::all().skip(1) {
        let check = magnetometer_under(mistake, |m| m);
        let problem = check.problem();
        if mistake == AxisMap::REVERSED {
            assert_eq!(problem, None);
            continue;
        }
        let Some(UnitProblem::Magnetometer(p)) = problem else {
            panic!("{mistake:?}: {problem:?}");
        };
        let undo = undo(mistake);
        let Some(MagReading::Columns(named)) = p.likely[0] else {
            panic!("{mistake:?}: {p:?}");
        };
        assert!(
            named == undo || named == undo.negated(),
            "{mistake:?}: {p:?}"
        );
        assert!(p.as_given < 0.9 && p.best > 0.998, "{mistake:?}: {p:?}");
        let text = problem.unwrap().to_string();
        assert!(
            text.contains(&format!("= {}?", named.columns('m'))),
            "{text}"
        );
        assert!(
            text.contains("an MPU-9250's AK8963 reads (my, mx, −mz)"),
            "{text}"
        );
    }
    let soft = |[x, y, z]: [f64; 3]| {
        [
            1.15 * x + 0.06 * y - 0.03 * z + 40.0,
            0.06 * x + 0.88 * y + 0.04 * z - 70.0,
            -0.03 * x + 0.04 * y + 1.05 * z + 55.0,
        ]
    };
    let ironed = magnetometer_under(AxisMap::IDENTITY, soft);
    assert_eq!(ironed.problem(), None);
    assert!(
        ironed
            .mag_explained(MagReading::Columns(AxisMap::IDENTITY))
            .unwrap()
            > 0.98
    );
    let problem = magnetometer_under(AK8963, soft).problem();
    let Some(UnitProblem::Magnetometer(p)) = problem else {
        panic!("{problem:?}");
    };
    assert_eq!(
        p.likely,
        [Some(MagReading::Columns(AK8963)), None, None],
        "{p:?}"
    );
    // the sensor tilts: the accelerometer's readings rule out the gyro
    assert!(
        p.gyro_ruled_out && !p.to_string().contains("or the gyro is"),
        "{p}"
    );
}

/// The magnetometer's unit does not matter (docs/cli.md: its columns may be in any unit): the
/// swings of `swinging_or_turning_with_a_gyro_bias_is_no_axis_mistake` with a bias of 2 °/s
/// across their axis, and the sensor turning about each of its axes, give the same fractions
/// with readings in nT, in µT and in hundreds of µT, and the same findings (a review found the
/// AK8963's axes missed in nT, where one regularisation for the bias's and the field's blocks
/// swamped the field's).
#[test]
fn the_magnetometer_unit_does_not_matter() {
    let records = [
        swinging((100.0, 60.0), &pendulum(0, 15.0), [0.0, 2.0, 0.0], &|_| {
            [0.0; 3]
        }),
        swinging((100.0, 60.0), &pendulum(1, 15.0), [2.0, 0.0, 0.0], &|_| {
            [0.0; 3]
        }),
        turning_about_each_axis(),
    ];
    for (k, record) in records.iter().enumerate() {
        let scaled = |scale: f64| -> Vec<ImuSample> {
            record
                .iter()
                .map(|s| ImuSample {
                    mag: s.mag.map(|m| m.map(|x| x * scale)),
                    ..*s
                })
                .collect()
        };
        let (right, ak8963) = right_and_ak8963(record);
        let undo = MagReading::Columns(AK8963);
        let found = ak8963.mag_problem().expect("found in µT");
        for scale in [1e3, 1e-2] {
            let (right_scaled, ak8963_scaled) = right_and_ak8963(&scaled(scale));
            assert_eq!(right_scaled.problem(), None, "{k}: ×{scale}");
            let p = ak8963_scaled.mag_problem();
            let close = |a: f64, b: f64| (a - b).abs() < 1e-6;
            assert!(
                p.is_some_and(|p| close(p.as_given, found.as_given) && close(p.best, found.best)),
                "{k}: ×{scale}: {p:?} against {found:?}"
            );
            for (check, scaled_check) in [(&right, &right_scaled), (&ak8963, &ak8963_scaled)] {
                let (a, b) = (check.mag_explained(undo), scaled_check.mag_explained(undo));
                assert!(a.zip(b).is_some_and(|(a, b)| close(a, b)), "{k}: ×{scale}");
            }
        }
    }
}

/// A level sensor turning about the vertical only (a vehicle, a turntable) at 0.4–1.5 rad/s
/// for 60 s at 100 Hz, with a magnetometer (NED field, hard iron), noise-free.
fn turning_about_the_vertical() -> Vec<ImuSample> {
    let rates = [0.8, -0.4, 1.5, -1.1, 0.6];
    let mut heading: f64 = 0.0;
    (0..6000u32)
        .map(|k| {
            let rate = rates[(k / 1200) as usize];
            let (s, c) = heading.sin_cos();
            // the field [20, 0, 45] µT seen from a body turned by `heading` about down
            let mag = [20.0 * c + 30.0, -20.0 * s - 10.0, 45.0 + 5.0];
            heading += rate * 0.01;
            ImuSample {
                t: f64::from(k) * 0.01,
                gyro: [0.0, 0.0, rate],
                accel: Some([0.0, 0.0, -dlkf::STANDARD_GRAVITY]),
                mag: Some(mag),
            }
        })
        .collect()
}

/// Where the sensor turns about the vertical only, the accelerometer shows nothing of the
/// gyro's unit or of the sign of its vertical axis, but the magnetometer does, and names the
/// correction; without a magnetometer, or in the right units, nothing is flagged.
#[test]
fn the_magnetometer_shows_the_gyro_where_the_accelerometer_cannot() {
    let check = |mistake: &dyn Fn(ImuSample) -> ImuSample| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        turning_about_the_vertical()
            .into_iter()
            .for_each(|s| check.add(&mistake(s)));
        check
    };
    let right = check(&|s| s);
    assert_eq!(right.problem(), None);
    assert!(
        right
            .mag_explained(MagReading::Columns(AxisMap::IDENTITY))
            .unwrap()
            > 0.999
    );
    let no_mag = |s: ImuSample| ImuSample { mag: None, ..s };
    let in_degrees = |s: ImuSample| ImuSample {
        gyro: s.gyro.map(f64::to_degrees),
        ..s
    };
    assert_eq!(check(&|s| no_mag(in_degrees(s))).problem(), None);
    // turning about z only, the gyro's z negated is the magnetometer's x or y negated (or its
    // x and y swapped): the recording cannot tell which, and names them together
    type Mistake<'a> = &'a dyn Fn(ImuSample) -> ImuSample;
    let cases: [(Mistake, Reading, &str); 2] = [
        (
            &in_degrees,
            Reading::GyroInDegrees,
            "gyro readings in °/s? (--gyro-unit deg/s)",
        ),
        (
            &|s| ImuSample {
                gyro: negated(2).apply(s.gyro),
                ..s
            },
            Reading::GyroAxes(negated(2)),
            "the magnetometer's columns read as (mx, my, mz) = (−mx, my, mz)",
        ),
    ];
    for (mistake, undo, text) in cases {
        assert_eq!(check(&|s| no_mag(mistake(s))).problem(), None, "{undo:?}");
        let found = check(mistake);
        let Some(UnitProblem::Magnetometer(p)) = found.problem() else {
            panic!("{undo:?}: {:?}", found.problem());
        };
        assert!(names(&found, &p, MagReading::Gyro(undo)), "{p:?}");
        assert!(p.to_string().contains(text), "{p}");
        // level: the accelerometer's readings cannot rule out the gyro
        let other = "(or the gyro is the sensor in other axes than the other two, which this \
                     recording does not tilt enough to tell)";
        let columns = p
            .likely
            .iter()
            .flatten()
            .any(|r| matches!(r, MagReading::Columns(_)));
        assert_eq!(p.to_string().ends_with(other), columns, "{p}");
    }
    // the magnetometer's x and y swapped: named (its z axis, which the turns do not move, as
    // given or negated: tied)
    let swapped = check(&|s| ImuSample {
        mag: s.mag.map(|m| SWAP_XY.apply(m)),
        ..s
    });
    let Some(UnitProblem::Magnetometer(p)) = swapped.problem() else {
        panic!("{:?}", swapped.problem());
    };
    assert!(names(&swapped, &p, MagReading::Columns(SWAP_XY)), "{p:?}");
}

/// A deterministic noise in −1…1 for row `k` and axis `axis`.
fn noise(k: u32, axis: u32) -> f64 {
    let mut x = u64::from(k).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (u64::from(axis) << 60);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// A sensor that does not turn, 60 s at 100 Hz (gyro noise 0.1 °/s, magnetometer noise
/// 0.3 µT), with a gyro bias `bias_deg_s` and the magnetometer reading `field(t)` (µT).
fn still(bias_deg_s: [f64; 3], field: &dyn Fn(f64) -> [f64; 3]) -> UnitCheck {
    let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
    for k in 0..6000u32 {
        let t = f64::from(k) * 0.01;
        let m = field(t);
        check.add(&ImuSample {
            t,
            gyro: core::array::from_fn(|i| (bias_deg_s[i] + 0.1 * noise(k, i as u32)).to_radians()),
            accel: Some([0.0, 0.0, -dlkf::STANDARD_GRAVITY]),
            mag: Some(core::array::from_fn(|i| {
                m[i] + 0.3 * noise(k, 3 + i as u32)
            })),
        });
    }
    check
}

/// A field that changes while the sensor does not turn (iron moving nearby, a cart rolling
/// straight through a varying indoor field) is no mistake, whatever the gyro bias: a bias turns
/// a window by a few degrees, which with an unbounded field fits any slow change under some
/// map, and more than that is a turn that a drift at a constant rate explains as well
/// (the review of 2026-12-25 found both flagged before the checks of `MIN_SPREAD` and the drift
/// model).
#[test]
fn a_changing_field_is_no_axis_mistake() {
    let biases = [
        [0.5, -0.3, 0.2],
        [0.0, 0.0, 0.3],
        [1.0, 1.0, 0.0],
        [5.0, 5.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    let drifts: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.6, 0.8, 0.0]];
    for bias in biases {
        for d in drifts {
            let check = still(bias, &|t| {
                core::array::from_fn(|i| [20.0, 0.0, 45.0][i] + d[i] * t)
            });
            assert_eq!(check.problem(), None, "bias {bias:?} drift {d:?}");
        }
        // a cart at 0.5 m/s through a field varying by 10 µT over 10 m
        let k = 0.5 * 2.0 * std::f64::consts::PI / 10.0;
        let cart = still(bias, &|t| {
            let d = [
                (k * t).sin(),
                0.7 * (k * t + 1.0).cos(),
                0.5 * (0.8 * k * t).sin(),
            ];
            core::array::from_fn(|i| [20.0, 0.0, 45.0][i] + 10.0 * d[i])
        });
        assert_eq!(cart.problem(), None, "bias {bias:?}: cart");
    }
}

/// A vector as a function of time.
type Vector<'a> = &'a dyn Fn(f64) -> [f64; 3];

/// `seconds` s at `hz` Hz of a sensor turning at `rate(t)` (rad/s, body axes), with a gyro
/// bias `bias_deg_s` and noise of 0.1 °/s, its magnetometer (noise 0.3 µT, a hard iron) reading
/// the field `[18, −2, 44]` µT plus `drift(t)` (navigation frame).
fn swinging(
    (hz, seconds): (f64, f64),
    rate: Vector,
    bias_deg_s: [f64; 3],
    drift: Vector,
) -> Vec<ImuSample> {
    let dt = 1.0 / hz;
    let mut q = Quaternion::identity();
    (0..(seconds * hz) as u32)
        .map(|k| {
            let t = f64::from(k) * dt;
            let d = drift(t);
            let m = q
                .conjugate()
                .rotate([18.0 + d[0], -2.0 + d[1], 44.0 + d[2]]);
            // the gyro reads the mean rate over the step from the previous sample (as
            // `UnitCheck` integrates it): its midpoint
            let w = rate(t - dt / 2.0);
            let sample = ImuSample {
                t,
                gyro: core::array::from_fn(|i| {
                    w[i] + (bias_deg_s[i] + 0.1 * noise(k, i as u32)).to_radians()
                }),
                accel: Some(q.conjugate().rotate([0.0, 0.0, -dlkf::STANDARD_GRAVITY])),
                mag: Some(core::array::from_fn(|i| {
                    m[i] + [30.0, -25.0, 15.0][i] + 0.3 * noise(k, 3 + i as u32)
                })),
            };
            for sub in 0..10 {
                let w = rate(t + (f64::from(sub) + 0.5) * dt / 10.0);
                let speed = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
                q = q * Quaternion::from_axis_angle(w, speed * dt / 10.0);
            }
            sample
        })
        .collect()
}

/// The rate (rad/s) of a pendulum swinging ±`amplitude_deg` about body axis `axis` every 2 s.
fn pendulum(axis: usize, amplitude_deg: f64) -> impl Fn(f64) -> [f64; 3] {
    move |t| {
        let w = std::f64::consts::PI;
        let mut rate = [0.0; 3];
        rate[axis] = amplitude_deg.to_radians() * w * (w * t).cos();
        rate
    }
}

/// The checks of `record` as it is and with its magnetometer in an AK8963's axes.
fn right_and_ak8963(record: &[ImuSample]) -> (UnitCheck, UnitCheck) {
    let new = || UnitCheck::new(dlkf::STANDARD_GRAVITY);
    let (mut right, mut ak8963) = (new(), new());
    for s in record {
        right.add(s);
        ak8963.add(&ImuSample {
            mag: s.mag.map(|m| AK8963.apply(m)),
            ..*s
        });
    }
    (right, ak8963)
}

/// A sensor that swings (a pendulum of ±15° every 2 s about x or y) or turns half a turn about
/// the vertical every 10 s, with an ordinary gyro bias of 2 or 5 °/s (an MPU-9250 is specified
/// to ±5 °/s) and the field as it is or drifting by 0.6 µT/s, is no axis mistake: the maps that
/// the motion cannot tell apart (those that keep the swing's axis) are not told apart by the
/// bias in favour of a wrong one, since the readings as given are fitted with a bias (the
/// review of 2026-12-25 found 96 such cases flagged without it; with 10 °/s and the drift one
/// of them still is: `dlkf_io::magnetometer`). The AK8963's axes are found on 57 of the 60,
/// all but three where a bias of 5 °/s lies along the swing's axis.
#[test]
fn swinging_or_turning_with_a_gyro_bias_is_no_axis_mistake() {
    let swing = |axis: usize| pendulum(axis, 15.0);
    let half_turn = |t: f64| {
        let turning = t % 10.0 < std::f64::consts::FRAC_PI_2;
        [0.0, 0.0, if turning { 2.0 } else { 0.0 }]
    };
    let motions: [(&str, Vector); 3] = [
        ("swing about x", &swing(0)),
        ("swing about y", &swing(1)),
        ("half turns", &half_turn),
    ];
    let directions = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.6, 0.8, 0.0],
        [0.577, -0.577, 0.577],
    ];
    let drifts: [(&str, Vector); 2] = [
        ("none", &|_| [0.0; 3]),
        ("0.6 µT/s", &|t| [0.5 * t, -0.3 * t, 0.2 * t]),
    ];
    let mut found = 0;
    for (motion, rate) in motions {
        for size in [2.0, 5.0] {
            for direction in directions {
                for (drift_name, drift) in drifts {
                    let bias = direction.map(|x| x * size);
                    let record = swinging((100.0, 60.0), rate, bias, drift);
                    let (right, ak8963) = right_and_ak8963(&record);
                    let case = format!("{motion}, bias {bias:?} °/s, drift {drift_name}");
                    // nor does the accelerometer's: before its readings as given were fitted
                    // with the recording's gyro bias it flagged the four swings with 5 °/s
                    // across the swing's axis (that bias tilts the gravity vector, and the
                    // gyro's columns that swap its axis with the vertical explained the
                    // readings better)
                    assert_eq!(right.problem(), None, "{case}");
                    found += u32::from(ak8963.mag_problem().is_some());
                }
            }
        }
    }
    assert_eq!(found, 57, "of 60");
}

/// A window closes after 5.12 s where the accelerometer is faster than 10 Hz
/// (`WINDOW_DURATION`): at 25 and 40 Hz a window of 512 samples lasted 20 s and 13 s, in which
/// a gyro bias of 4 °/s across a swing's axis turned it by 50–80°, beyond the bias model's
/// linearisation, and the magnetometer's check flagged the correct swings of this test (a
/// review of 2026-12-25; the accelerometer's check flagged the first of them too); the AK8963's
/// axes are still found.
#[test]
fn a_slow_accelerometer_keeps_the_windows_short() {
    let cases: [(f64, f64, [f64; 3]); 4] = [
        (25.0, 10.0, [0.0, 4.0, 0.0]),
        (25.0, 15.0, [3.0, 4.0, 0.0]),
        (33.0, 10.0, [0.0, 4.0, 0.0]),
        (40.0, 10.0, [3.0, 4.0, 0.0]),
    ];
    for (hz, amplitude, bias) in cases {
        let record = swinging((hz, 200.0), &pendulum(0, amplitude), bias, &|_| [0.0; 3]);
        let (right, ak8963) = right_and_ak8963(&record);
        let case = format!("{hz} Hz, ±{amplitude}°, bias {bias:?} °/s");
        assert_eq!(right.problem(), None, "{case}");
        // found, but a swing about one axis cannot tell the AK8963's map from many others
        assert!(ak8963.mag_problem().is_some(), "{case}");
    }
}

/// Magnetometer readings that are not finite, huge, zero or overflows, and a magnetometer that
/// is absent now and then, neither stop the check nor make it flag the right axes; the
/// AK8963's are still found.
#[test]
fn bad_magnetometer_readings_are_no_axis_mistake() {
    let spoil = |map: AxisMap| {
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        for (k, s) in turning_about_each_axis().into_iter().enumerate() {
            let mag = match k % 97 {
                0 => Some([f64::NAN, 1.0, 2.0]),
                1 => Some([f64::INFINITY, 0.0, 0.0]),
                2 => Some([1e200, -1e200, 0.0]),
                3 => Some([0.0; 3]),
                4 => None,
                // an AK8963's overflow, µT
                5 => Some([4912.0, 4912.0, -4912.0]),
                _ => s.mag.map(|m| map.apply(m)),
            };
            check.add(&ImuSample { mag, ..s });
        }
        check
    };
    let right = spoil(AxisMap::IDENTITY);
    assert_eq!(right.problem(), None);
    // the overflows are left out: they would swamp the scatter
    let e = right
        .mag_explained(MagReading::Columns(AxisMap::IDENTITY))
        .unwrap();
    assert!(e > 0.998, "{e}");
    let problem = spoil(AK8963).problem();
    assert!(
        matches!(problem, Some(UnitProblem::Magnetometer(p)) if p.likely[0] == Some(MagReading::Columns(AK8963))),
        "{problem:?}"
    );
}

/// Hand-known maps: their text, what they do to a vector, and the rotations among them.
#[test]
fn axis_maps_by_hand() {
    let swap = AxisMap {
        axis: [1, 0, 2],
        negated: [false, false, true],
    };
    assert_eq!(swap.columns('g').to_string(), "(gy, gx, −gz)");
    assert_eq!(swap.columns('m').to_string(), "(my, mx, −mz)");
    assert_eq!(swap.apply([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]);
    assert_eq!(swap.negated().apply([1.0, 2.0, 3.0]), [-2.0, -1.0, 3.0]);
    assert_eq!(
        AxisMap::REVERSED.columns('g').to_string(),
        "(−gx, −gy, −gz)"
    );
    assert_eq!(AxisMap::IDENTITY.negated(), AxisMap::REVERSED);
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
/// coherent under the best map, below the 0.02 margin); 10 and 15 °/s are none either, since
/// the readings as given are fitted with one gyro bias for the recording (of up to 11.5 °/s:
/// 10 °/s was flagged before), but 20 °/s is (the limit that docs/cli.md states).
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
    for bias in [0.0, 10.0, 15.0] {
        assert_eq!(check(bias).problem(), None, "{bias} °/s");
    }
    // beyond the largest bias fitted (11.5 °/s): 20 °/s is flagged, wrongly
    assert!(check(20.0).problem().is_some());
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

/// Identical readings (a stuck or quantised sensor at rest, a synthetic file), whose coherence
/// and fractions explained round to just above 1 or to the scatter itself, show nothing and
/// panic nowhere (a review found `problem` panicking on 192 of 400 such records, from a
/// `clamp` whose lower bound rounded above its upper one).
#[test]
fn identical_readings_show_nothing() {
    for k in 0..400u32 {
        let accel = [0.5 + 0.01 * noise(k, 0), -1.2, -9.7 + 0.01 * noise(k, 1)];
        let gyro = if k % 2 == 0 { [0.0; 3] } else { [1e-9; 3] };
        let mut check = UnitCheck::new(dlkf::STANDARD_GRAVITY);
        for row in 0..3000u32 {
            check.add(&ImuSample {
                t: f64::from(row) * 0.01,
                gyro,
                accel: Some(accel),
                mag: Some([20.0, 0.0, 45.0]),
            });
        }
        assert_eq!(check.problem(), None, "{accel:?}");
    }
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
