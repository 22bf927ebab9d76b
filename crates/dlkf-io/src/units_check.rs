//! Evidence, gathered over a whole recording, that its gyro, accelerometer and time columns are
//! in the units the reader was told (rad/s, m/s², s). The usual unit mistakes (readings in g or
//! °/s read as m/s² or rad/s, timestamps in milliseconds) otherwise give a confident but wrong
//! orientation. docs/cli.md ("Units") explains the two checks:
//!
//! - **Accelerometer.** On the Earth, over a recording whose velocity at its end is not far from
//!   the one at its start, the mean specific force is about `g` in magnitude, so the readings'
//!   norms are mostly near `g` (above `3g` only on a vibrating machine that no orientation filter
//!   could follow). Most of them (more than half) below `g/3` or above `3g` is a unit mistake; a
//!   glitch or an impact is not.
//! - **Gyro and time.** Gravity is fixed in the navigation frame. Rotated by the orientation
//!   that the gyro integrates from the start of a window of [`WINDOW`] accelerometer samples,
//!   every reading of the window whose norm is close to `g` (a moment of small linear
//!   acceleration) points the same way: the mean of these rotated readings is nearly as long as
//!   the mean of their norms (a *coherence* near 1). Integrated with a wrong scale (°/s read as
//!   rad/s, milliseconds read as seconds) or with the gyro's axes turning the other way, the
//!   rotated readings scatter as soon as the sensor tilts, and the coherence drops. The check
//!   integrates every [`Reading`] side by side and flags the recording when the readings as
//!   given are incoherent and another reading is clearly less so, unless the readings not
//!   rotated at all are as coherent as that reading: then the sensor did not tilt (a static
//!   record, or a turn about the vertical only), and a gyro bias integrated over the windows
//!   says nothing of the units.

use crate::ImuSample;
use dlkf::{Quaternion, STANDARD_GRAVITY};

/// Accelerometer samples per window of the gyro check: long enough for linear accelerations to
/// average out (1.75 s at BROAD's 286 Hz, 5 s at 100 Hz), short enough that a gyro bias of
/// 0.05 rad/s turns the integrated orientation by less than 15° at 100 Hz.
pub const WINDOW: u32 = 512;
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
/// keeps the check's cost in `dlkf filter` at about 2 % of the command's instructions (callgrind,
/// the `magnetic-disturbance` record: 8.3 million of 386 million).
const STRIDE: u64 = 4;
/// The largest rotation in one row that the check integrates, rad: a larger one is a glitch
/// (the row is left out), and bounding it keeps the integration finite.
const MAX_TURN: f64 = 1e6;
/// Coherence below which the readings as given are called incoherent: on the recordings of
/// `tests/units_check.rs` (BROAD's eleven trials and the simulator's scenarios, in their right
/// units) it is at least 0.93.
const INCOHERENT: f64 = 0.85;
/// How much more coherent another reading must be.
const MARGIN: f64 = 0.1;
/// Readings within this much of the most coherent one are named with it: a recording that
/// tilts little cannot tell °/s read as rad/s from milliseconds read as seconds.
const TIE: f64 = 0.01;

/// A way to read the gyro and time columns, each the correction of one unit mistake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// As given: the gyro in rad/s, `t` in seconds.
    AsGiven,
    /// The gyro's values are °/s read as rad/s (scaled by π/180).
    GyroInDegrees,
    /// The gyro's values are rad/s read as °/s (scaled by 180/π).
    GyroInRadians,
    /// `t` is in milliseconds (the time steps scaled by 1/1000).
    TimeInMilliseconds,
    /// The gyro's axes turn the other way than the accelerometer's (the rate negated).
    GyroReversed,
}

impl Reading {
    /// Every reading, the one as given first.
    pub const ALL: [Reading; 5] = [
        Reading::AsGiven,
        Reading::GyroInDegrees,
        Reading::GyroInRadians,
        Reading::TimeInMilliseconds,
        Reading::GyroReversed,
    ];

    /// The factor of `ω·dt` under this reading.
    fn scale(self) -> f64 {
        match self {
            Self::AsGiven => 1.0,
            Self::GyroInDegrees => core::f64::consts::PI / 180.0,
            Self::GyroInRadians => 180.0 / core::f64::consts::PI,
            Self::TimeInMilliseconds => 1e-3,
            Self::GyroReversed => -1.0,
        }
    }

    /// What the user is to check or change for this reading.
    fn advice(self) -> &'static str {
        match self {
            Self::AsGiven => "the units are as given",
            Self::GyroInDegrees => "gyro readings in °/s? (--gyro-unit deg/s)",
            Self::GyroInRadians => "gyro readings in rad/s read as °/s? (--gyro-unit rad/s)",
            Self::TimeInMilliseconds => "timestamps in milliseconds? (`t` must be in seconds)",
            Self::GyroReversed => "the gyro's axes or signs differ from the accelerometer's? (both must use the same right-handed body axes)",
        }
    }
}

/// A unit mistake that the recording shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UnitProblem {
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
        /// The coherence of each reading, in the order of [`Reading::ALL`].
        coherence: [f64; 5],
    },
}

/// `x` with four decimals (`9.8066`), or in scientific form beyond 1e-3 … 1e6 (a `gravity`
/// setting of 1e300 would otherwise print 309 digits).
fn four_decimals(x: f64) -> String {
    if (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}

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
            Self::Gyro { coherence } => {
                let best = coherence[1..].iter().copied().fold(0.0, f64::max);
                write!(
                    f,
                    "the gyro does not turn the accelerometer's readings with the sensor (coherence {:.2} as given, {best:.2} read otherwise, expected near 1): ",
                    coherence[0]
                )?;
                let likely = Reading::ALL
                    .iter()
                    .zip(coherence)
                    .skip(1)
                    .filter(|(_, c)| *c >= best - TIE);
                for (k, (reading, _)) in likely.enumerate() {
                    f.write_str(if k == 0 { "" } else { " or " })?;
                    f.write_str(reading.advice())?;
                }
                Ok(())
            }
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
    /// One integration per [`Reading::ALL`] over the current window (which closes at every
    /// [`WINDOW`]-th accelerometer sample), and the window's sum of the norms near gravity.
    window: [Integration; 5],
    window_norm_sum: f64,
    /// `Σ f` over the current window (the readings not rotated).
    window_sum: [f64; 3],
    /// `Σ |Σ R·f|` over the completed windows, per reading, and `Σ |Σ f|` (not rotated) and
    /// `Σ Σ |f|` over them.
    coherent_sum: [f64; 5],
    unrotated_sum: f64,
    norm_sum_of_windows: f64,
    /// Readings whose norm lies within `g/3 … 3g`.
    plausible_count: u64,
    previous_t: Option<f64>,
    /// The gyro's turn since the integrations' last step, rad, body axes (summed over rows).
    pending_turn: [f64; 3],
}

impl UnitCheck {
    /// An empty check for a place with gravity `gravity` (m/s²).
    pub fn new(gravity: f64) -> Self {
        Self {
            gravity,
            norm_sum: 0.0,
            norm_count: 0,
            window: [Integration::START; 5],
            window_norm_sum: 0.0,
            window_sum: [0.0; 3],
            coherent_sum: [0.0; 5],
            unrotated_sum: 0.0,
            norm_sum_of_windows: 0.0,
            plausible_count: 0,
            previous_t: None,
            pending_turn: [0.0; 3],
        }
    }

    /// Adds one sample (its gyro reading applied over the time step since the previous sample,
    /// as [`crate::step`] does). A row whose gyro reading or time step is not finite is left out
    /// (the next row's time step spans it); so are accelerometer readings that are not finite
    /// or zero.
    pub fn add(&mut self, s: &ImuSample) {
        let dt = self.previous_t.map_or(0.0, |p| s.t - p);
        let v = s.gyro.map(|w| w * dt);
        if !v.iter().all(|x| x.abs() <= MAX_TURN) {
            return; // not finite, or a glitch: the row is left out, the next one's step spans it
        }
        self.previous_t = Some(s.t);
        for (p, x) in self.pending_turn.iter_mut().zip(v) {
            *p += x;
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
        if self.norm_count % STRIDE == 0 {
            self.integrate(f, norm);
        }
        if self.norm_count % u64::from(WINDOW) == 0 {
            self.close_window();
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
        for (integration, reading) in self.window.iter_mut().zip(Reading::ALL) {
            integration.turn(turn.map(|x| x * reading.scale()));
        }
        if (norm - self.gravity).abs() <= NEAR_GRAVITY * self.gravity {
            self.window_norm_sum += norm;
            for (sum, v) in self.window_sum.iter_mut().zip(f) {
                *sum += v;
            }
            for integration in &mut self.window {
                integration.add(f);
            }
        }
    }

    /// Adds the current window to the coherence sums (when its integrations are finite) and
    /// starts the next one.
    fn close_window(&mut self) {
        let length = |[x, y, z]: [f64; 3]| (x * x + y * y + z * z).sqrt();
        let lengths = self.window.map(|i| length(i.rotated_sum));
        if lengths.iter().all(|l| l.is_finite()) && self.window_norm_sum.is_finite() {
            for (sum, l) in self.coherent_sum.iter_mut().zip(lengths) {
                *sum += l;
            }
            self.unrotated_sum += length(self.window_sum);
            self.norm_sum_of_windows += self.window_norm_sum;
        }
        self.window = [Integration::START; 5];
        self.window_sum = [0.0; 3];
        self.window_norm_sum = 0.0;
    }

    /// The mean norm of the accelerometer's readings, `None` before the first one.
    pub fn accel_mean_norm(&self) -> Option<f64> {
        (self.norm_count > 0).then(|| self.norm_sum / self.norm_count as f64)
    }

    /// The coherence of each [`Reading`] (in the order of [`Reading::ALL`]) over the completed
    /// windows: `Σ|Σ R·f| / Σ Σ|f|`, 1 when every window's rotated readings point the same way.
    /// `None` before the first complete window (a recording shorter than [`WINDOW`]
    /// accelerometer samples shows nothing).
    pub fn coherence(&self) -> Option<[f64; 5]> {
        let total = self.norm_sum_of_windows;
        (total > 0.0).then(|| self.coherent_sum.map(|s| s / total))
    }

    /// The unit mistake the recording shows, if any: the accelerometer's first (its check needs
    /// no motion, and a wrong accelerometer unit is a mistake whatever the gyro shows).
    pub fn problem(&self) -> Option<UnitProblem> {
        if let Some(mean_norm) = self.accel_mean_norm() {
            // most readings outside g/3…3g, not their mean: one glitch of 1e9 is no unit
            if 2 * self.plausible_count < self.norm_count {
                let gravity = self.gravity;
                return Some(UnitProblem::AccelMagnitude { mean_norm, gravity });
            }
        }
        let coherence = self.coherence()?;
        let best = coherence[1..].iter().copied().fold(0.0, f64::max);
        let unrotated = self.unrotated_sum / self.norm_sum_of_windows;
        let tilted = unrotated < best - TIE;
        (tilted && coherence[0] < INCOHERENT && best >= coherence[0] + MARGIN)
            .then_some(UnitProblem::Gyro { coherence })
    }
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
            text.starts_with("the accelerometer's readings have a mean magnitude of 1.0000 m/s², expected about 1.0000e300 m/s²"),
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
            coherence: [0.5, 0.97, 0.3, 0.965, 0.6],
        };
        let text = p.to_string();
        assert!(
            text.contains("coherence 0.50 as given, 0.97 read otherwise"),
            "{text}"
        );
        assert!(
            text.ends_with("gyro readings in °/s? (--gyro-unit deg/s) or timestamps in milliseconds? (`t` must be in seconds)"),
            "{text}"
        );
    }
}
