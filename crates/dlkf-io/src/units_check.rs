//! Evidence, gathered over a whole recording, that its gyro, accelerometer and time columns are
//! in the units the reader was told (rad/s, m/s², s), and the three sensors in one body frame.
//! The usual unit mistakes (readings in g or °/s read as m/s² or rad/s, timestamps in
//! milliseconds) and axis mistakes otherwise give a confident but wrong orientation. docs/cli.md
//! ("Units") explains the checks:
//!
//! - **Accelerometer.** On the Earth, over a recording whose velocity at its end is not far from
//!   the one at its start, the mean specific force is about `g` in magnitude, so the readings'
//!   norms are mostly near `g` (above `3g` only on a vibrating machine that no orientation filter
//!   could follow). Most of them (more than half) below `g/3` or above `3g` is a unit mistake; a
//!   glitch or an impact is not.
//! - **Gyro and time.** Gravity is fixed in the navigation frame. Rotated by the orientation
//!   that the gyro integrates from the start of a window of [`WINDOW`] accelerometer samples
//!   (or [`WINDOW_DURATION`]),
//!   every reading of the window whose norm is close to `g` (a moment of small linear
//!   acceleration) points the same way: the mean of these rotated readings is nearly as long as
//!   the mean of their norms (a *coherence* near 1). Integrated with a wrong scale (°/s read as
//!   rad/s, milliseconds read as seconds) or with the gyro's axes turning the other way, the
//!   rotated readings scatter as soon as the sensor tilts, and the coherence drops. The check
//!   integrates every [`Reading`] side by side and flags the recording when the readings as
//!   given are incoherent and another reading is clearly less so, unless the readings not
//!   rotated at all are as coherent as that reading: then the sensor did not tilt (a static
//!   record, or a turn about the vertical only), and a gyro bias integrated over the windows
//!   says nothing of the units. The readings include the gyro's columns in each of the 47 other
//!   orders and signs ([`AxisMap`]), without 47 more integrations: for a map `P` of
//!   determinant +1 the orientation integrated from `Pω` is `P R Pᵀ` (`R` integrated from `ω`),
//!   and for determinant −1 it is `−P R₋ (−P)ᵀ` (`R₋` integrated from `−ω`), so the sum of the
//!   rotated readings under every map follows from the sums `Σ R_ij f_k` of those two.
//! - **Magnetometer.** The Earth's field is fixed in the navigation frame too: rotated by the
//!   orientation the gyro integrates as given, a magnetometer in the gyro's axes reads a fixed
//!   field plus its own fixed offset, and under another order or other signs of its columns it
//!   does not, nor with the gyro in another unit or in axes that are a reflection of the
//!   magnetometer's ([`crate::magnetometer`], [`UnitProblem::Magnetometer`]): this shows the
//!   gyro's mistakes also where the sensor turns about the vertical only, which the
//!   accelerometer's readings do not show.
//! - **Time.** An IMU samples at 1 Hz or faster: most time steps longer than [`LONG_STEP`] are
//!   timestamps in milliseconds, microseconds or nanoseconds ([`UnitProblem::TimeSteps`]),
//!   whatever the motion; the gyro's check names milliseconds above about 670 Hz, where their
//!   steps are shorter. No IMU samples faster than 50 kHz either: most steps, and their mean,
//!   shorter than [`SHORT_STEP`] are timestamps read in a unit finer than theirs (seconds read
//!   with `--time-unit ms`, [`UnitProblem::ShortTimeSteps`]).

use crate::bias::{BiasSums, Matrix, RecordingBias};
use crate::magnetometer::{MagCheck, MagProblem, MagReading};
use crate::{four_decimals, ImuSample, TimeUnit};
use dlkf::{Quaternion, STANDARD_GRAVITY};

/// Accelerometer samples per window of the gyro check: long enough for linear accelerations to
/// average out (1.75 s at BROAD's 286 Hz, 5 s at 100 Hz), short enough that a gyro bias of
/// 0.05 rad/s turns the integrated orientation by less than 15° at 100 Hz. At lower rates a
/// window closes earlier, after [`WINDOW_DURATION`].
pub const WINDOW: u32 = 512;
/// The longest window, s, while its mean time step is below [`CAPPED_STEP`]: as long as
/// [`WINDOW`] samples at 100 Hz. At 25 Hz a window of 512 samples lasted 20 s, in which a gyro
/// bias of 2–4 °/s turned the integrated orientation by 40–80°, and a review found correct
/// swings flagged by both checks, the gyro's and the magnetometer's (whose bias model is
/// linearised).
pub const WINDOW_DURATION: f64 = 5.12;
/// [`WINDOW_DURATION`] closes a window only while its mean time step is shorter than this, s
/// (an accelerometer faster than 10 Hz): a time column in milliseconds read as seconds makes
/// the steps 1000 times too long (0.1 s at 10 kHz), and windows of [`WINDOW`] samples show
/// that mistake. An accelerometer at 10 Hz or slower keeps windows of [`WINDOW`] samples.
pub const CAPPED_STEP: f64 = 0.1;
/// Only readings whose norm lies within this fraction of gravity enter the gyro check: the
/// moments of small linear acceleration (a foot's stance, a pause), where the reading is nearly
/// gravity itself. With the large accelerations in, the mean of the rotated readings is shorter
/// than the mean of their norms even under the right reading (foot-mounted walking: 0.55).
const NEAR_GRAVITY: f64 = 0.15;
/// The smallest and largest plausible ratio of the accelerometer's mean norm to gravity.
const PLAUSIBLE_NORM_RATIO: f64 = 3.0;
/// A recording whose readings, not rotated at all, are as coherent (within [`TIE`]) as under
/// the best other reading did not tilt enough to tell a unit mistake from a gyro bias
/// integrated over the windows (a static record's bias of a few °/s): it is not flagged.
/// Every `STRIDE`-th accelerometer sample enters the gyro check; the gyro's turns in between are
/// summed (to first order, exact enough for the turns of a few rows) and integrated once, which
/// keeps the check's cost in `dlkf filter` at about 3.9 % of the command's instructions
/// (callgrind, the `magnetic-disturbance` record: 15.7 million of 404.1 million, with the 47 axis
/// maps), 10.9 % with the magnetometer's and the bias fits (47.3 million of 435.8 million).
const STRIDE: u64 = 4;
/// The largest rotation in one row that the check integrates, rad: a larger one is a glitch
/// (the row is left out), and bounding it keeps the integration finite.
const MAX_TURN: f64 = 1e6;
/// A time step longer than this is implausible for an IMU, s (see [`UnitProblem::TimeSteps`]):
/// an IMU samples at 1 Hz or faster, and a 1 Hz log's jitter must not make half its steps long.
pub const LONG_STEP: f64 = 1.5;
/// The steps (in the unit the reader was told, as seconds) above which most steps point to a
/// time column 1000, 10⁶ and 10⁹ times finer than that unit, which [`UnitProblem::TimeSteps`]
/// names: an IMU sampled at 10 Hz … 10 kHz has steps of 0.1 … 100 ms, 100 … 1e5 µs,
/// 1e5 … 1e8 ns (a hint: below 10 Hz and at 10 kHz the units overlap).
const TIME_STEPS: [f64; 3] = [LONG_STEP, 100.0, 1e5];
/// A time step shorter than this is implausible for an IMU, s (see
/// [`UnitProblem::ShortTimeSteps`]): the fastest MEMS gyros output 32 kHz (31 µs steps).
pub const SHORT_STEP: f64 = 2e-5;
/// The steps (in the unit the reader was told, as seconds) below which most steps, and their
/// mean, point to a time column 1000, 10⁶ and 10⁹ times coarser than that unit.
const SHORT_STEPS: [f64; 3] = [SHORT_STEP, 2e-8, 2e-11];
/// Coherence below which the readings as given are called incoherent: on the recordings of
/// `tests/units_check.rs` (BROAD's eleven trials and the simulator's scenarios, in their right
/// units) it is at least 0.93.
const INCOHERENT: f64 = 0.85;
/// How much more coherent another reading must be.
const MARGIN: f64 = 0.1;
/// Readings as given that are coherent (above [`INCOHERENT`]) are still flagged when another
/// reading leaves at most this fraction of their incoherence `1 − c`, and is at least
/// [`CLOSE_MARGIN`] more coherent: the gyro's x and y columns swapped left 0.93–0.97 as given
/// on the simulator's tilting scenarios against 0.99999 for the map that undoes it, while on the
/// recordings of `tests/units_check.rs` in their right units no reading [`CLOSE_MARGIN`] more
/// coherent leaves less than 0.6 of the readings' own incoherence.
const INCOHERENCE_RATIO: f64 = 0.25;
/// See [`INCOHERENCE_RATIO`]. A gyro bias also costs coherence, and an axis map that moves it
/// onto an axis the motion does not turn about can win some back: with a bias of 5 °/s on a
/// pitch sinusoid of 20° at 1 rad/s, 0.992 as given against 0.9998 (a ratio of 0.03, but only
/// 0.008 more coherent, without the recording's bias fitted), so the margin is 0.02. With the
/// bias fitted ([`crate::bias`]), 10 and 15 °/s are no mistake either, but 20 °/s, beyond the
/// largest bias fitted, is flagged, wrongly: `tests/units_check.rs`,
/// `a_gyro_bias_is_no_axis_mistake`.
const CLOSE_MARGIN: f64 = 0.02;
/// Readings as given are also flagged, however coherent, when another reading leaves at most
/// this fraction of their incoherence (it explains nearly all of it) and is at least
/// [`EXPLAINED_MARGIN`] more coherent: one gyro axis negated on the simulator's
/// turntable-dynamic and magnetic-disturbance scenarios left 0.984–0.996 as given against
/// 0.999996 for the map that undoes it (a ratio of 0.00025–0.0009), too close for
/// [`CLOSE_MARGIN`]; a gyro bias leaves about 0.028 of the incoherence whatever its size (the
/// pitch sinusoid of [`CLOSE_MARGIN`], 0.2–20 °/s), and the recordings of
/// `tests/units_check.rs` in their right units at least 0.6.
const EXPLAINED_RATIO: f64 = 0.005;
/// See [`EXPLAINED_RATIO`]: above the rounding of coherences near 1.
const EXPLAINED_MARGIN: f64 = 0.002;
/// Readings within this much of the most coherent one make a recording tilted (see
/// [`UnitCheck::problem`]).
const TIE: f64 = 0.01;
/// Readings whose incoherence `1 − c` is at most twice the most coherent one's (or this much)
/// are named with it: a recording that tilts little cannot tell °/s read as rad/s from
/// milliseconds read as seconds, nor axis maps that agree on the axes it turns about.
const TIED_INCOHERENCE: f64 = 1e-3;

/// A sensor's columns in another order or with other signs: the corrected reading's axis `i` is
/// the given reading's axis `axis[i]`, negated where `negated[i]`. The 48 maps (6 orders times
/// 8 signs) include the identity and the reversal of all three axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisMap {
    /// Which given axis (0: x, 1: y, 2: z) each corrected axis is.
    pub axis: [usize; 3],
    /// Whether each corrected axis is the given one negated.
    pub negated: [bool; 3],
}

/// The six orders of three axes, the identity first; the even ones (determinant +1) are the
/// identity and the two cyclic shifts.
const ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [1, 2, 0],
    [2, 0, 1],
    [1, 0, 2],
    [0, 2, 1],
    [2, 1, 0],
];

impl AxisMap {
    /// The columns as given.
    pub const IDENTITY: Self = Self {
        axis: [0, 1, 2],
        negated: [false; 3],
    };
    /// All three axes negated: the gyro turning the other way than the accelerometer.
    pub const REVERSED: Self = Self {
        axis: [0, 1, 2],
        negated: [true; 3],
    };
    /// The number of maps.
    pub(crate) const COUNT: usize = 48;

    /// Map number `k` (0 … 47, the identity first): order `k / 8`, signs from the bits of `k % 8`.
    pub(crate) fn nth(k: usize) -> Self {
        let signs = k % 8;
        Self {
            axis: ORDERS[k / 8],
            negated: [signs & 1 != 0, signs & 2 != 0, signs & 4 != 0],
        }
    }

    /// The inverse of [`Self::nth`].
    pub(crate) fn index(self) -> usize {
        let order = ORDERS.iter().position(|o| *o == self.axis).unwrap_or(0);
        let bit = |i: usize| usize::from(self.negated[i]) << i;
        order * 8 + bit(0) + bit(1) + bit(2)
    }

    /// The corrected reading of the given one `v`: `[±v[axis[0]], ±v[axis[1]], ±v[axis[2]]]`.
    pub fn apply(self, v: [f64; 3]) -> [f64; 3] {
        core::array::from_fn(|i| self.sign(i) * v[self.axis[i]])
    }

    /// Every map, the simplest first: by the number of axes moved plus the number negated
    /// (the identity, then one axis negated, then two axes swapped or two negated, …), so that
    /// of the maps a recording cannot tell apart the simplest are named.
    pub fn all() -> impl Iterator<Item = Self> {
        let mut maps: [Self; Self::COUNT] = core::array::from_fn(Self::nth);
        maps.sort_by_key(|m| {
            let moved = (0..3).filter(|&i| m.axis[i] != i).count();
            moved + m.negated.iter().filter(|n| **n).count()
        });
        maps.into_iter()
    }

    /// The map that undoes this one: `m.inverse().apply(m.apply(v)) == v`.
    pub fn inverse(self) -> Self {
        let mut inverse = Self::IDENTITY;
        for (i, (&axis, &negated)) in self.axis.iter().zip(&self.negated).enumerate() {
            inverse.axis[axis] = i;
            inverse.negated[axis] = negated;
        }
        inverse
    }

    /// The map followed by the negation of all three axes.
    pub fn negated(self) -> Self {
        Self {
            axis: self.axis,
            negated: self.negated.map(|n| !n),
        }
    }

    /// The corrected columns of `sensor` (`g` for the gyro's `gx, gy, gz`, `m` for the
    /// magnetometer's) as the given ones, for a message: `(gy, gx, −gz)`.
    pub fn columns(self, sensor: char) -> impl core::fmt::Display {
        Columns { map: self, sensor }
    }

    /// `true` when the map is a rotation (determinant +1), `false` for a reflection.
    pub(crate) fn is_rotation(self) -> bool {
        let even_order = self.index() / 8 < 3;
        let odd_signs = self.negated.iter().filter(|n| **n).count() % 2 == 1;
        even_order != odd_signs
    }

    /// The sign of corrected axis `i`.
    pub(crate) fn sign(self, i: usize) -> f64 {
        if self.negated[i] {
            -1.0
        } else {
            1.0
        }
    }
}

/// [`AxisMap::columns`].
struct Columns {
    map: AxisMap,
    sensor: char,
}

impl core::fmt::Display for Columns {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("(")?;
        for i in 0..3 {
            let sign = if self.map.negated[i] { "−" } else { "" };
            let sep = if i < 2 { ", " } else { ")" };
            let axis = ["x", "y", "z"][self.map.axis[i]];
            write!(f, "{sign}{}{axis}{sep}", self.sensor)?;
        }
        Ok(())
    }
}

/// A way to read the gyro and time columns, each the correction of one mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// As given: the gyro in rad/s, `t` in seconds.
    AsGiven,
    /// The gyro's values are °/s read as rad/s (scaled by π/180).
    GyroInDegrees,
    /// The gyro's values are rad/s read as °/s (scaled by 180/π).
    GyroInRadians,
    /// `t` is in milliseconds (the time steps scaled by 1/1000): at a rate above about 670 Hz,
    /// where the steps are shorter than [`LONG_STEP`] and do not show it
    /// ([`UnitProblem::TimeSteps`]).
    TimeInMilliseconds,
    /// The gyro's columns in another order or with other signs than the accelerometer's (never
    /// [`AxisMap::IDENTITY`], which is [`Reading::AsGiven`]).
    GyroAxes(AxisMap),
}

/// The readings with a scale of their own (integrated apart), and their factors of `ω·dt`.
pub(crate) const SCALED: [(Reading, f64); 3] = [
    (Reading::GyroInDegrees, core::f64::consts::PI / 180.0),
    (Reading::GyroInRadians, 180.0 / core::f64::consts::PI),
    (Reading::TimeInMilliseconds, 1e-3),
];

impl Reading {
    /// Every reading: the one as given, the three scales, then the 47 other axis maps.
    pub fn all() -> impl Iterator<Item = Self> {
        let scaled = SCALED.iter().map(|(r, _)| *r);
        let maps = AxisMap::all().skip(1).map(Self::GyroAxes);
        core::iter::once(Self::AsGiven).chain(scaled).chain(maps)
    }

    /// What the user is to check or change for a reading other than an axis map (those are
    /// named together, [`UnitProblem`]'s `Display`); `time_unit` is the time column's unit the
    /// reader was told.
    pub(crate) fn advice(self, time_unit: TimeUnit) -> String {
        match self {
            Self::AsGiven | Self::GyroAxes(_) => "the units are as given".into(),
            Self::GyroInDegrees => "gyro readings in °/s? (--gyro-unit deg/s)".into(),
            Self::GyroInRadians => "gyro readings in rad/s read as °/s? (--gyro-unit rad/s)".into(),
            Self::TimeInMilliseconds => time_hint(time_unit.finer(), false),
        }
    }
}

/// The question naming the time unit the timestamps are likely in (`None`: finer than
/// nanoseconds, or with `coarser` coarser than seconds).
fn time_hint(unit: Option<TimeUnit>, coarser: bool) -> String {
    let beyond = if coarser {
        "coarser than seconds"
    } else {
        "finer than nanoseconds"
    };
    match unit {
        Some(u) => format!("timestamps in {}? (--time-unit {})", u.name(), u.option()),
        None => format!("timestamps in a unit {beyond}? (check the time column)"),
    }
}

/// A unit mistake that the recording shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UnitProblem {
    /// Most time steps are longer than [`LONG_STEP`]: an IMU samples at 1 Hz or faster.
    TimeSteps {
        /// The time steps longer than [`LONG_STEP`].
        long: u64,
        /// All time steps.
        steps: u64,
        /// The unit most of the steps point to, the unit the reader was told made 1000, 10⁶ or
        /// 10⁹ times finer; `None` when that is finer than nanoseconds.
        unit: Option<TimeUnit>,
    },
    /// Most time steps, and their mean, are shorter than [`SHORT_STEP`]: no IMU samples faster
    /// than 50 kHz.
    ShortTimeSteps {
        /// The time steps shorter than [`SHORT_STEP`].
        short: u64,
        /// All time steps.
        steps: u64,
        /// The unit most of the steps point to, the unit the reader was told made 1000, 10⁶ or
        /// 10⁹ times coarser; `None` when that is coarser than seconds.
        unit: Option<TimeUnit>,
    },
    /// Most of the accelerometer's readings are far from gravity (beyond `g/3 … 3g`).
    AccelMagnitude {
        /// Mean norm of the readings, in the unit the reader was told (m/s²).
        mean_norm: f64,
        /// Gravity, m/s².
        gravity: f64,
    },
    /// The gyro, integrated as given, scatters the accelerometer's readings, and integrated
    /// under another reading it clearly does less.
    Gyro {
        /// The coherence of the readings as given, with the recording's gyro bias fitted
        /// ([`crate::bias`]; [`UnitCheck::coherence`] of [`Reading::AsGiven`] is without it).
        as_given: f64,
        /// The coherence of the most coherent other reading.
        best: f64,
        /// The readings as coherent as `best` (that the recording cannot tell apart: at most
        /// twice its incoherence `1 − c`, or 0.001), in the order of [`Reading::all`]: the first
        /// [`NAMED`] of them.
        likely: [Option<Reading>; NAMED],
        /// How many more readings are as coherent as `best`.
        more: usize,
        /// The unit of the time column the reader was told (which
        /// [`Reading::TimeInMilliseconds`] makes 1000 times finer).
        time_unit: TimeUnit,
    },
    /// The gyro, integrated as given, does not turn the magnetometer's readings as a field fixed
    /// in the navigation frame (plus an offset fixed in the body), and it clearly does with the
    /// magnetometer's columns in another order or with other signs, or with the gyro in
    /// another unit ([`crate::magnetometer`]).
    Magnetometer(MagProblem),
}

/// How many of the likely readings a [`UnitProblem::Gyro`] names.
pub const NAMED: usize = 3;

impl core::fmt::Display for UnitProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::AccelMagnitude { mean_norm, gravity } => {
                write!(
                    f,
                    "the accelerometer's readings have a mean magnitude of {} m/s², expected about {} m/s² (gravity)",
                    four_decimals(mean_norm),
                    four_decimals(gravity)
                )?;
                let near = |factor: f64| (0.5..2.0).contains(&(mean_norm * factor / gravity));
                f.write_str(if near(STANDARD_GRAVITY) {
                    ": readings in g? (--accel-unit g)"
                } else if near(1.0 / STANDARD_GRAVITY) {
                    ": readings in m/s² read as g? (--accel-unit m/s2)"
                } else {
                    ": check the accelerometer's unit"
                })
            }
            Self::TimeSteps { long, steps, unit } => write!(
                f,
                "{long} of the {steps} time steps are longer than {LONG_STEP} s, expected the steps of a sensor sampled at 1 Hz or faster: {}",
                time_hint(unit, false)
            ),
            Self::ShortTimeSteps { short, steps, unit } => write!(
                f,
                "{short} of the {steps} time steps are shorter than {} µs, expected the steps of a sensor sampled at {} kHz or slower: {}",
                (SHORT_STEP * 1e6).round(),
                (1e-3 / SHORT_STEP).round(),
                time_hint(unit, true)
            ),
            Self::Gyro {
                as_given,
                best,
                likely,
                more,
                time_unit,
            } => {
                // four decimals where two would show the same figure twice
                let d = if best - as_given < 0.01 { 4 } else { 2 };
                write!(
                    f,
                    "the gyro does not turn the accelerometer's readings with the sensor (coherence {as_given:.d$} as given, with a gyro bias, {best:.d$} read otherwise, expected near 1): "
                )?;
                let mut first = true;
                let mut or = |f: &mut core::fmt::Formatter<'_>| {
                    let separator = if first { "" } else { " or " };
                    first = false;
                    f.write_str(separator)
                };
                let maps = || {
                    likely.iter().flatten().filter_map(|r| match r {
                        Reading::GyroAxes(map) => Some(*map),
                        _ => None,
                    })
                };
                for reading in likely.iter().flatten() {
                    if !matches!(reading, Reading::GyroAxes(_)) {
                        or(f)?;
                        f.write_str(&reading.advice(time_unit))?;
                    }
                }
                for (k, map) in maps().enumerate() {
                    if k == 0 {
                        or(f)?;
                        f.write_str("the gyro's columns read as (gx, gy, gz) = ")?;
                    } else {
                        f.write_str(" or ")?;
                    }
                    write!(f, "{}", map.columns('g'))?;
                }
                if maps().next().is_some() {
                    f.write_str("? (both sensors must use the same right-handed body axes: check the column order and signs)")?;
                }
                if more > 0 {
                    write!(f, " (or {more} other readings as coherent)")?;
                }
                Ok(())
            }
            Self::Magnetometer(p) => p.fmt(f),
        }
    }
}

/// The orientation that one reading integrates over the current window, and the sum of the
/// readings rotated by it.
#[derive(Clone, Copy, Debug)]
struct Integration {
    /// Body → window start.
    orientation: Quaternion<f64>,
    /// `Σ R·f` over the window's samples, m/s².
    rotated_sum: [f64; 3],
}

impl Integration {
    const START: Self = Self {
        orientation: Quaternion {
            w: 1.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        rotated_sum: [0.0; 3],
    };

    /// Turns the orientation by the rotation vector `v` (rad, body axes), to first order in
    /// the half angle and normalised.
    fn turn(&mut self, v: [f64; 3]) {
        let step = Quaternion::new(1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]);
        self.orientation = (self.orientation * step).normalized();
    }

    fn add(&mut self, f: [f64; 3]) {
        let r = self.orientation.rotate(f);
        for (sum, v) in self.rotated_sum.iter_mut().zip(r) {
            *sum += v;
        }
    }
}

/// How many integrations run side by side: as given, those of [`SCALED`], and all axes reversed.
pub(crate) const INTEGRATIONS: usize = SCALED.len() + 2;
/// The factors of `ω·dt` of the integrations: as given, those of [`SCALED`], and all axes
/// reversed (whose orientations give the axis maps that are reflections).
const FACTORS: [f64; INTEGRATIONS] = [1.0, SCALED[0].1, SCALED[1].1, SCALED[2].1, -1.0];
/// The integrations of [`FACTORS`] whose sums `Σ R_ij f_k` give the axis maps.
pub(crate) const AS_GIVEN: usize = 0;
pub(crate) const REVERSED: usize = INTEGRATIONS - 1;

/// `Σ R_ij v_k` over a window's readings `v` (the accelerometer's near gravity, or the
/// magnetometer's; `R`: one integration's orientation).
pub(crate) type Moments = [[[f64; 3]; 3]; 3];

/// Gathers the evidence of the [module documentation](self) one sample at a time, in constant
/// memory. Feed it every sample in order, as the filter gets it (after unit conversion and
/// calibration), then ask for [`UnitCheck::problem`].
#[derive(Clone, Debug)]
pub struct UnitCheck {
    /// Gravity, m/s².
    gravity: f64,
    /// Sum and count of the accelerometer's norms over the recording.
    norm_sum: f64,
    norm_count: u64,
    /// One integration per factor of [`FACTORS`] over the current window (which closes after
    /// [`WINDOW`] accelerometer samples, or [`WINDOW_DURATION`]), and the window's sum of the
    /// norms near gravity.
    window: [Integration; INTEGRATIONS],
    /// The accelerometer samples in the current window, and the time since its start, s.
    window_samples: u32,
    window_time: f64,
    window_norm_sum: f64,
    /// `Σ R_ij f_k` over the current window for the integrations as given and reversed.
    window_moments: [Moments; 2],
    /// `Σ f` over the current window (the readings not rotated).
    window_sum: [f64; 3],
    /// The number of readings near gravity in the current window, and the sums of the bias
    /// model over them ([`crate::bias`], under the gyro as given).
    window_readings: f64,
    window_bias: BiasSums,
    /// The gyro bias of the recording as given ([`crate::bias`]), from the completed windows.
    recording_bias: RecordingBias,
    /// `Σ |Σ R·f|` over the completed windows: per reading of [`SCALED`], and per
    /// [`AxisMap`] (indexed by `AxisMap::index`, the readings as given first).
    scaled_sum: [f64; SCALED.len()],
    axes_sum: [f64; AxisMap::COUNT],
    /// `Σ |Σ f|` (not rotated) and `Σ Σ |f|` over the completed windows.
    unrotated_sum: f64,
    norm_sum_of_windows: f64,
    /// Readings whose norm lies within `g/3 … 3g`.
    plausible_count: u64,
    /// Time steps, their sum (s), and those longer than each step of [`TIME_STEPS`] and
    /// shorter than each of [`SHORT_STEPS`].
    steps: u64,
    step_sum: f64,
    long_steps: [u64; TIME_STEPS.len()],
    short_steps: [u64; SHORT_STEPS.len()],
    /// The unit of the time column the reader was told (the hints are relative to it).
    time_unit: TimeUnit,
    previous_t: Option<f64>,
    /// The gyro's turn since the integrations' last step, rad, body axes (summed over rows).
    pending_turn: [f64; 3],
    /// The time since the integrations' last step, s.
    pending_time: f64,
    /// The magnetometer's readings against the integrations.
    mag: MagCheck,
}

impl UnitCheck {
    /// An empty check for a place with gravity `gravity` (m/s²), of a recording read with its
    /// time column in seconds ([`Self::with_time_unit`] for another).
    pub fn new(gravity: f64) -> Self {
        Self {
            gravity,
            norm_sum: 0.0,
            norm_count: 0,
            window: [Integration::START; INTEGRATIONS],
            window_samples: 0,
            window_time: 0.0,
            window_norm_sum: 0.0,
            window_moments: [[[[0.0; 3]; 3]; 3]; 2],
            window_sum: [0.0; 3],
            window_readings: 0.0,
            window_bias: BiasSums::EMPTY,
            recording_bias: RecordingBias::EMPTY,
            scaled_sum: [0.0; SCALED.len()],
            axes_sum: [0.0; AxisMap::COUNT],
            unrotated_sum: 0.0,
            norm_sum_of_windows: 0.0,
            plausible_count: 0,
            steps: 0,
            step_sum: 0.0,
            long_steps: [0; TIME_STEPS.len()],
            short_steps: [0; SHORT_STEPS.len()],
            time_unit: TimeUnit::Second,
            previous_t: None,
            pending_turn: [0.0; 3],
            pending_time: 0.0,
            mag: MagCheck::EMPTY,
        }
    }

    /// The check of a recording whose time column was read in `unit` (then converted to
    /// seconds): a unit mistake is named relative to it (milliseconds read as microseconds, say).
    pub fn with_time_unit(self, unit: TimeUnit) -> Self {
        Self {
            time_unit: unit,
            ..self
        }
    }

    /// Adds one sample (its gyro reading applied over the time step since the previous sample,
    /// as [`crate::step`] does). A row whose turn (gyro reading times time step) is not finite
    /// or above 1e6 rad is left out: with a gyro reading that is not finite the next row's
    /// step spans it, otherwise (a jump of the clock, or a finite glitch of the gyro) the next
    /// row's step starts at it, so that one jump does not spoil every later step. Accelerometer
    /// readings that are not finite or zero are left out too.
    pub fn add(&mut self, s: &ImuSample) {
        // a time earlier than the previous one (a restarted clock, `ImuReaderOptions::
        // skip_bad_rows`) starts a new time base: no step
        let previous = self.previous_t.filter(|p| s.t > *p);
        let dt = previous.map_or(0.0, |p| s.t - p);
        if previous.is_some() {
            self.steps += 1;
            self.step_sum += dt;
            for (count, step) in self.long_steps.iter_mut().zip(TIME_STEPS) {
                *count += u64::from(dt > step);
            }
            for (count, step) in self.short_steps.iter_mut().zip(SHORT_STEPS) {
                *count += u64::from(dt < step);
            }
        }
        if s.t.is_finite() && s.gyro.iter().all(|w| w.is_finite()) {
            self.previous_t = Some(s.t);
        }
        let v = s.gyro.map(|w| w * dt);
        if !v.iter().all(|x| x.abs() <= MAX_TURN) {
            return; // not finite, or a glitch: the row is left out
        }
        for (p, x) in self.pending_turn.iter_mut().zip(v) {
            *p += x;
        }
        self.pending_time += dt;
        self.window_time += dt;
        // a reading the filter rejects (not finite, zero, its square out of range) is left out
        let usable = |[x, y, z]: &[f64; 3]| {
            let square = x * x + y * y + z * z;
            square.is_finite() && square > 0.0
        };
        if let Some(m) = s.mag.filter(usable) {
            self.mag.add(m, s.t);
        }
        let Some(f) = s.accel else { return };
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return; // the filter rejects such a reading too: it says nothing of the unit
        }
        self.norm_sum += norm;
        self.norm_count += 1;
        let ratio = norm / self.gravity;
        self.plausible_count +=
            u64::from((1.0 / PLAUSIBLE_NORM_RATIO..=PLAUSIBLE_NORM_RATIO).contains(&ratio));
        self.window_samples += 1;
        if self.norm_count % STRIDE == 0 {
            self.integrate(f, norm);
            let fast = self.window_time < f64::from(self.window_samples) * CAPPED_STEP;
            let lasted = fast && self.window_time >= WINDOW_DURATION;
            if self.window_samples >= WINDOW || lasted {
                self.close_window();
            }
        }
    }

    /// Turns every integration by the pending turn and, when `f` (of norm `norm`) is near
    /// gravity, adds it to the window's sums.
    fn integrate(&mut self, f: [f64; 3], norm: f64) {
        let turn = core::mem::take(&mut self.pending_turn);
        if !turn.iter().all(|x| x.abs() <= MAX_TURN) {
            // a sum of glitches: this window's integrations are spoilt, it is dropped
            self.window_norm_sum = f64::NAN;
        }
        for (integration, factor) in self.window.iter_mut().zip(FACTORS) {
            integration.turn(turn.map(|x| x * factor));
        }
        let elapsed = core::mem::take(&mut self.pending_time);
        let r = self.window[AS_GIVEN].orientation.to_rotation_matrix();
        self.mag.advance(&r, elapsed);
        self.window_bias.advance(&r, elapsed);
        self.flush_mag();
        if (norm - self.gravity).abs() > NEAR_GRAVITY * self.gravity {
            return;
        }
        self.window_norm_sum += norm;
        self.window_readings += 1.0;
        self.window_bias.add(1.0, &r, f);
        for (sum, v) in self.window_sum.iter_mut().zip(f) {
            *sum += v;
        }
        for integration in &mut self.window[1..=SCALED.len()] {
            integration.add(f);
        }
        for (moments, k) in self.window_moments.iter_mut().zip([AS_GIVEN, REVERSED]) {
            let r = self.window[k].orientation.to_rotation_matrix();
            for (moments_i, r_i) in moments.iter_mut().zip(r) {
                for (moments_ij, r_ij) in moments_i.iter_mut().zip(r_i) {
                    for (m, f_k) in moments_ij.iter_mut().zip(f) {
                        *m += r_ij * f_k;
                    }
                }
            }
        }
    }

    /// Adds the magnetometer's readings since the integrations last turned at their present
    /// orientations (those of up to [`STRIDE`] − 1 rows after each reading).
    fn flush_mag(&mut self) {
        if self.mag.has_pending() {
            let r: [Matrix; INTEGRATIONS] =
                core::array::from_fn(|k| self.window[k].orientation.to_rotation_matrix());
            self.mag.flush(&r);
        }
    }

    /// `Σ R'·f` over the current window under axis map `map`, from the window's moments:
    /// `(Σ R'f)_a = Σ_i s_i Σ R_{a,π(i)} f_i` up to the sign (see the module documentation).
    fn mapped_sum(&self, map: AxisMap) -> [f64; 3] {
        let moments = &self.window_moments[usize::from(!map.is_rotation())];
        core::array::from_fn(|a| {
            (0..3)
                .map(|i| map.sign(i) * moments[a][map.axis[i]][i])
                .sum()
        })
    }

    /// Adds the current window to the coherence sums (when its integrations are finite) and
    /// starts the next one.
    fn close_window(&mut self) {
        let length = |[x, y, z]: [f64; 3]| (x * x + y * y + z * z).sqrt();
        let scaled: [f64; SCALED.len()] =
            core::array::from_fn(|k| length(self.window[k + 1].rotated_sum));
        let axes: [f64; AxisMap::COUNT] =
            core::array::from_fn(|k| length(self.mapped_sum(AxisMap::nth(k))));
        let finite = scaled.iter().chain(&axes).all(|l| l.is_finite());
        if finite && self.window_norm_sum.is_finite() {
            for (sum, l) in self.scaled_sum.iter_mut().zip(scaled) {
                *sum += l;
            }
            for (sum, l) in self.axes_sum.iter_mut().zip(axes) {
                *sum += l;
            }
            self.unrotated_sum += length(self.window_sum);
            self.norm_sum_of_windows += self.window_norm_sum;
            let rotated = self.mapped_sum(AxisMap::IDENTITY);
            self.recording_bias
                .add(&self.window_bias, self.window_readings, rotated);
        }
        self.flush_mag();
        self.mag
            .close_window(finite && self.window_norm_sum.is_finite());
        self.window = [Integration::START; INTEGRATIONS];
        self.window_samples = 0;
        self.window_time = 0.0;
        self.window_moments = [[[[0.0; 3]; 3]; 3]; 2];
        self.window_sum = [0.0; 3];
        self.window_norm_sum = 0.0;
        self.window_readings = 0.0;
        self.window_bias = BiasSums::EMPTY;
    }

    /// The mean norm of the accelerometer's readings, `None` before the first one.
    pub fn accel_mean_norm(&self) -> Option<f64> {
        (self.norm_count > 0).then(|| self.norm_sum / self.norm_count as f64)
    }

    /// The coherence of `reading` over the completed windows: `Σ|Σ R·f| / Σ Σ|f|`, 1 when every
    /// window's rotated readings point the same way; with no gyro bias fitted (the `as_given`
    /// of [`UnitProblem::Gyro`] has the recording's). `None` before the first complete window (a
    /// recording shorter than [`WINDOW`] accelerometer samples shows nothing).
    pub fn coherence(&self, reading: Reading) -> Option<f64> {
        let total = self.norm_sum_of_windows;
        let sum = match reading {
            Reading::AsGiven => self.axes_sum[AxisMap::IDENTITY.index()],
            Reading::GyroAxes(map) => self.axes_sum[map.index()],
            scaled => {
                let k = SCALED.iter().position(|(r, _)| *r == scaled).unwrap_or(0);
                self.scaled_sum[k]
            }
        };
        (total > 0.0).then(|| sum / total)
    }

    /// The fraction of the magnetometer's scatter over the completed windows that a field fixed
    /// in the navigation frame and an offset fixed in the body explain under `reading`, with no
    /// gyro bias fitted (as given, [`MagProblem::as_given`] has one)
    /// ([`crate::magnetometer`]); `None` before the first complete window with magnetometer
    /// readings, or for a reading the check does not try (see [`MagReading::Gyro`]).
    pub fn mag_explained(&self, reading: MagReading) -> Option<f64> {
        self.mag.explained(reading)
    }

    /// The unit mistake the recording shows, if any: the accelerometer's first (its check needs
    /// no motion, and a wrong accelerometer unit is a mistake whatever the gyro shows), then
    /// long time steps (integrated over them, the gyro scatters the readings whatever its axes),
    /// then the gyro's, then the magnetometer's (against the gyro as given, so where the gyro's
    /// check finds nothing).
    pub fn problem(&self) -> Option<UnitProblem> {
        if let Some(mean_norm) = self.accel_mean_norm() {
            // most readings outside g/3…3g, not their mean: one glitch of 1e9 is no unit
            if 2 * self.plausible_count < self.norm_count {
                let gravity = self.gravity;
                return Some(UnitProblem::AccelMagnitude { mean_norm, gravity });
            }
        }
        self.time_problem()
            .or_else(|| self.gyro_problem())
            .or_else(|| self.mag_problem().map(UnitProblem::Magnetometer))
    }

    /// The magnetometer's part of [`Self::problem`] alone ([`crate::magnetometer`]), whatever
    /// the other checks find.
    pub fn mag_problem(&self) -> Option<MagProblem> {
        let p = self.mag.problem(self.time_unit, |r| self.contradicts(r))?;
        let gyro_ruled_out = self.rules_out_the_gyro(&p);
        Some(MagProblem {
            gyro_ruled_out,
            ..p
        })
    }

    /// [`UnitProblem::TimeSteps`], when most steps are long, with the unit of the longest steps
    /// that most of them reach; else [`UnitProblem::ShortTimeSteps`], when most steps and their
    /// mean are short (a logger that stamps a batch of samples read at once with nearly one
    /// time has short steps, but not on average), with the unit of the shortest.
    fn time_problem(&self) -> Option<UnitProblem> {
        let most = |count: u64| 2 * count > self.steps;
        if let Some(k) = self.long_steps.iter().rposition(|c| most(*c)) {
            return Some(UnitProblem::TimeSteps {
                long: self.long_steps[0],
                steps: self.steps,
                unit: (0..=k).try_fold(self.time_unit, |u, _| u.finer()),
            });
        }
        let mean = self.step_sum / self.steps as f64;
        let k = (0..SHORT_STEPS.len())
            .rposition(|k| most(self.short_steps[k]) && mean < SHORT_STEPS[k])?;
        Some(UnitProblem::ShortTimeSteps {
            short: self.short_steps[0],
            steps: self.steps,
            unit: (0..=k).try_fold(self.time_unit, |u, _| u.coarser()),
        })
    }

    /// [`MagProblem::gyro_ruled_out`] for `p`: every map of the magnetometer's columns it names
    /// is, as a gyro map (the inverse of the rotation among it and its negation),
    /// [`Self::contradicts`]ed.
    fn rules_out_the_gyro(&self, p: &MagProblem) -> bool {
        p.likely.iter().flatten().all(|reading| match *reading {
            MagReading::Columns(map) => {
                let rotation = if map.is_rotation() {
                    map
                } else {
                    map.negated()
                };
                self.contradicts(MagReading::Gyro(Reading::GyroAxes(rotation.inverse())))
            }
            MagReading::Gyro(_) => true,
        })
    }

    /// Whether the accelerometer's readings contradict the gyro `reading`: under it they are at
    /// least [`CLOSE_MARGIN`] less coherent than as given (the recording tilts enough to show
    /// it). A reading of the magnetometer's columns keeps the gyro as given: never.
    fn contradicts(&self, reading: MagReading) -> bool {
        let MagReading::Gyro(gyro) = reading else {
            return false;
        };
        let given = self.coherence(Reading::AsGiven);
        let under = self.coherence(gyro);
        given
            .zip(under)
            .is_some_and(|(given, c)| c < given - CLOSE_MARGIN)
    }

    /// [`UnitProblem::Gyro`], when the recording shows it.
    fn gyro_problem(&self) -> Option<UnitProblem> {
        let without = self.coherence(Reading::AsGiven)?;
        let gain = self.recording_bias.gain() / self.norm_sum_of_windows;
        // not `clamp`: `without` can round above 1 (identical readings)
        let as_given = (without + gain).min(1.0).max(without);
        let others = || {
            Reading::all()
                .skip(1)
                .filter_map(|r| Some((r, self.coherence(r)?)))
        };
        let best = others().map(|(_, c)| c).fold(0.0, f64::max);
        let unrotated = self.unrotated_sum / self.norm_sum_of_windows;
        let tilted = unrotated < best - TIE;
        let incoherent = as_given < INCOHERENT && best >= as_given + MARGIN;
        let leaves = |ratio: f64, margin: f64| {
            1.0 - best <= ratio * (1.0 - as_given) && best >= as_given + margin
        };
        let far_less_incoherent = leaves(INCOHERENCE_RATIO, CLOSE_MARGIN);
        let explained = leaves(EXPLAINED_RATIO, EXPLAINED_MARGIN);
        if !(tilted && (incoherent || far_less_incoherent || explained)) {
            return None;
        }
        let (likely, more) = tied_with(best, others(), |_| None);
        Some(UnitProblem::Gyro {
            as_given,
            best,
            likely,
            more,
            time_unit: self.time_unit,
        })
    }
}

/// The readings of `scored` (with their coherence, or fraction explained) that are as good as
/// `best`: at most twice its shortfall `1 − best` from 1, or [`TIED_INCOHERENCE`] (a recording
/// cannot tell them apart). Returns the first [`NAMED`] of them in the order of `scored`,
/// leaving out a reading whose `same_as` is already named (it explains the same), and how many
/// more there are.
pub(crate) fn tied_with<R: Copy + PartialEq>(
    best: f64,
    scored: impl IntoIterator<Item = (R, f64)>,
    same_as: impl Fn(R) -> Option<R>,
) -> ([Option<R>; NAMED], usize) {
    let mut likely = [None; NAMED];
    let mut count = 0;
    let tied = |c: f64| 1.0 - c <= f64::max(2.0 * (1.0 - best), TIED_INCOHERENCE);
    for (reading, _) in scored.into_iter().filter(|(_, c)| tied(*c)) {
        if same_as(reading).is_some_and(|same| likely.contains(&Some(same))) {
            continue;
        }
        if let Some(slot) = likely.get_mut(count) {
            *slot = Some(reading);
        }
        count += 1;
    }
    (likely, count.saturating_sub(NAMED))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The message keeps huge and tiny values short (a `gravity` of 1e300 printed 309 digits).
    #[test]
    fn the_accelerometer_message_writes_every_number_briefly() {
        let text = UnitProblem::AccelMagnitude {
            mean_norm: 1.0,
            gravity: 1e300,
        }
        .to_string();
        assert!(
            text.starts_with("the accelerometer's readings have a mean magnitude of 1.0000 m/s², expected about 1.000e300 m/s²"),
            "{text}"
        );
    }

    fn accel_problem(mean_norm: f64) -> Option<UnitProblem> {
        let mut check = UnitCheck::new(STANDARD_GRAVITY);
        for k in 0..10 {
            check.add(&ImuSample {
                t: f64::from(k),
                gyro: [0.0; 3],
                accel: Some([0.0, 0.0, -mean_norm]),
                mag: None,
            });
        }
        check.problem()
    }

    /// The accelerometer's check by hand: 1/3 and 3 times gravity are the limits, and the
    /// message names the likely unit.
    #[test]
    fn accel_magnitude_limits_and_hints() {
        let g = STANDARD_GRAVITY;
        for fine in [g / 3.0, g, 2.9 * g, 3.0 * g] {
            assert_eq!(accel_problem(fine), None, "{fine}");
        }
        for (norm, hint) in [
            (1.0, "readings in g? (--accel-unit g)"),
            (g * g, "m/s² read as g? (--accel-unit m/s2)"),
            (0.001, "check the accelerometer's unit"),
            (3.01 * g, "check the accelerometer's unit"),
        ] {
            let p = accel_problem(norm).unwrap();
            let UnitProblem::AccelMagnitude { mean_norm, gravity } = p else {
                panic!("{p:?}");
            };
            assert!(
                (mean_norm - norm).abs() <= 1e-12 * norm && gravity == g,
                "{p:?}"
            );
            assert!(p.to_string().ends_with(hint), "{p}");
        }
    }

    /// Ties are named together: a recording that cannot tell °/s from milliseconds says so.
    #[test]
    fn tied_readings_are_named_together() {
        let p = UnitProblem::Gyro {
            as_given: 0.5,
            best: 0.97,
            likely: [
                Some(Reading::GyroInDegrees),
                Some(Reading::TimeInMilliseconds),
                None,
            ],
            more: 0,
            time_unit: TimeUnit::Second,
        };
        let text = p.to_string();
        assert!(
            text.contains("coherence 0.50 as given, with a gyro bias, 0.97 read otherwise"),
            "{text}"
        );
        assert!(
            text.ends_with("gyro readings in °/s? (--gyro-unit deg/s) or timestamps in milliseconds? (--time-unit ms)"),
            "{text}"
        );
        // axis maps are named in one question, after the units, with the ties not named
        let swap = AxisMap {
            axis: [1, 0, 2],
            negated: [false; 3],
        };
        let p = UnitProblem::Gyro {
            as_given: 0.95,
            best: 1.0,
            likely: [
                Some(Reading::GyroAxes(swap)),
                Some(Reading::GyroInDegrees),
                Some(Reading::GyroAxes(AxisMap::REVERSED)),
            ],
            more: 2,
            time_unit: TimeUnit::Second,
        };
        assert_eq!(
            p.to_string(),
            "the gyro does not turn the accelerometer's readings with the sensor (coherence 0.95 as given, with a gyro bias, 1.00 read otherwise, expected near 1): gyro readings in °/s? (--gyro-unit deg/s) or the gyro's columns read as (gx, gy, gz) = (gy, gx, gz) or (−gx, −gy, −gz)? (both sensors must use the same right-handed body axes: check the column order and signs) (or 2 other readings as coherent)"
        );
    }
}
