//! Evidence that the gyro turns the magnetometer's readings as the sensor turns, gathered
//! window by window of [`crate::UnitCheck`] (which integrates the gyro). A magnetometer whose
//! axes are not the gyro's and the accelerometer's (an MPU-9250's AK8963 reads `(y, x, −z)` of
//! them) gives a heading that is wrong by up to 180° with a small `heading_std_deg`: the filter
//! cannot tell. And where the sensor turns about the vertical only (a vehicle, a turntable),
//! the accelerometer shows nothing of the gyro's unit or axes, but the magnetometer does.
//!
//! The Earth's field `h` is fixed in the navigation frame, and a magnetometer's hard iron `b`
//! (an offset that calibration removes) is fixed in the body, so a reading is
//! `m_k = R_kᵀ h + b + noise`, with `R_k` the orientation (body → start of the window) that the
//! gyro integrates. Over each window the `h` and `b` that fit the readings best by least
//! squares *explain* a fraction of the readings' scatter `Σ|m_k − m̄|²`: nearly all of it for a
//! magnetometer in the gyro's axes (less a disturbance, soft iron, the noise and the gyro's
//! bias integrated over the window), much less for its columns in another order or with other
//! signs, or for the gyro integrated in the wrong unit, once the sensor turns through a large
//! enough angle (a small turn is a near-linear change of the readings that an offset and a
//! field fit under any reading). With `n` readings, `C = nI − ΣR·ΣRᵀ/n` and
//! `c = Σ R_k P m_k − ΣR·P·Σm/n` for the columns under the map `P`, the least squares explain
//! `cᵀ C⁻¹ c`; `Σ R_k P m_k` is a sum over the moments `Σ R_ij m_k` (27 of them, the same for
//! every map), and the gyro's other units and axes are the integrations of
//! [`crate::UnitCheck`] that scale its readings and reverse its axes. `C` is singular about the
//! axes the window did not turn about; it is regularised by `10⁻⁶·n·I`.
//!
//! A reading's fraction is over the windows where its integration turns enough
//! ([`MIN_SPREAD`]): an unbounded `h` turned through a few degrees by a gyro bias
//! fits any slow change of the readings (a static sensor near moving iron, a cart rolling
//! straight through a varying indoor field) under some map. For the same reason a reading is
//! tried only where it explains at least [`MARGIN`] more of the scatter, summed over its
//! windows, than a drift of the readings at a constant rate in each window, with no turn at
//! all, does (a gyro bias of 5 °/s or more turns a window far enough), and the gyro in rad/s read as °/s, whose integration turns a bias 57
//! times further, is not tried ([`MagReading::Gyro`]). The fractions are of sums over the
//! windows, so that a reading far above the others would swamp them: such a reading
//! ([`GLITCH_RATIO`]: an overflow) is left out, and the first [`NORM_WARM_UP`] readings only
//! set the typical norm it is judged by. A reading of the gyro that the accelerometer's
//! readings contradict (where the recording tilts) is not tried either ([`crate::UnitCheck`]).
//!
//! A gyro bias turns the integrated orientation away from the truth, by `A_k β` to first order
//! (`A_k = ∫₀^{t_k} R dt` since the window's start, `β` the bias; [`crate::bias`]): 10° over
//! a window of 5.12 s (512 samples at 100 Hz; [`crate::units_check::WINDOW_DURATION`]) for
//! 2 °/s. That is enough for the maps that the motion cannot tell apart (on a swing about x,
//! those that keep x) to be told apart by the bias, in favour of a wrong one: a review found
//! 96 correct recordings of swings and half turns with biases of 2–10 °/s flagged while the
//! readings as given were fitted without one. The readings as given are therefore fitted with
//! a constant bias too, `m_k = R_kᵀh + b − R_kᵀ[h₀×]A_kβ`, linearised about the field `h₀` of
//! the fit without it: with `h` and `b` fitted for each `β`, a window explains
//! `E₀ + 2sᵀβ − βᵀSβ` (the Schur complement of its 9×9 normal equations, from 126 more sums
//! per window). Summed over the windows this gives one bias for the whole recording, which is
//! what a gyro has; where that comes out above [`RECORDING_BIAS`] (5 °/s, 26° over a window)
//! the linearisation fails, and each window's best bias is taken instead, which absorbs that
//! but also more of the mistakes. What this costs: a mistake whose effect a bias can mimic goes
//! unflagged more often (the gyro's axes reflected, on a turn at a constant rate `ω`, are a
//! bias of `−2ω`), and with a bias of 10 °/s and a field drifting by 0.6 µT/s one of that
//! review's 1,059 correct recordings is still flagged. With one bias for the recording always,
//! 23 of them were (all at 10 °/s); with one per window always, the tests' gyro mistakes found
//! by the magnetometer fell from 45 to 39 and the AK8963 on the simulator's
//! `magnetic-disturbance` was missed. Iterating the linearisation (Gauss–Newton) and a prior
//! on the bias (5 °/s) were tried with a bias per window and flagged more correct recordings.

//! A map and its negation explain the same (`−m = R_kᵀ(−h) + (−b)`): with the hard iron free,
//! a magnetometer whose three axes are all negated cannot be told from a field of the other
//! hemisphere, and is not flagged. The magnetometer's columns under a map `P` explain what the
//! gyro's under `P⁻¹` (with the accelerometer's) do when `P` is a rotation (the integrated
//! orientation is then `P R Pᵀ`), so which sensor is in other axes is the accelerometer's
//! check's to tell, where the recording tilts; a gyro in axes that are a reflection of the
//! magnetometer's integrates `P R₋ Pᵀ` (`R₋` from `−ω`, the integration of [`crate::UnitCheck`]
//! with its axes reversed), which no map of the magnetometer's columns explains, and is named
//! as the gyro's. Each reading other than as given is compared with the readings as given
//! (with the bias) over the windows where both integrations turned enough: the recording is
//! flagged when one leaves at most [`RATIO`] of the scatter that those leave unexplained, and
//! explains at least [`MARGIN`] more.
//!
//! A reading is rotated by the orientation of the next integrated accelerometer row, up to
//! three accelerometer samples later ([`crate::UnitCheck`] integrates every 4th): at 2 rad/s
//! and 100 Hz up to 3.4°, but at 30 rad/s up to 52°, so that fast spins show less (under every
//! reading alike), as do slow accelerometers.

use crate::bias::{best_bias, matrix, BiasSums, Matrix};
use crate::units_check::{
    tied_with, AxisMap, Moments, Reading, AS_GIVEN, INTEGRATIONS, NAMED, REVERSED, SCALED,
};
use crate::TimeUnit;
use nalgebra::{Matrix3, Vector3};

/// The regularisation of `C`, as a fraction of `n`: it keeps `C` invertible about the axes a
/// window did not turn about, where it explains nothing.
const REGULARISATION: f64 = 1e-6;
/// Windows with fewer magnetometer readings than this are left out (a magnetometer slower than
/// a 32nd of the accelerometer's rate is not checked).
const MIN_READINGS: f64 = 16.0;
/// The least spread of a window's orientations, `Σ‖R_k − R̄‖²/n` (`tr C / n`; a turn through
/// `A` rad at a steady rate spreads by about `A²/6`: 30° gives 0.046), under which a reading
/// explains nothing in that window. A gyro bias of 2 °/s turns a window of 5.12 s by 10°
/// (0.005).
pub const MIN_SPREAD: f64 = 0.04;
/// A reading whose norm is more than this many times the typical norm (a running geometric
/// mean of all readings' norms) is a glitch, left out: an AK8963's overflow reads 4912 µT.
pub const GLITCH_RATIO: f64 = 10.0;
/// The memory, in readings, of the typical norm of [`GLITCH_RATIO`] (the running mean of the
/// log norm has the gain `max(1/n, 1/NORM_MEMORY)`).
const NORM_MEMORY: f64 = 256.0;
/// The first readings of a recording, which only set the typical norm: a glitch among them
/// moves its log by at most a `NORM_WARM_UP`th of the glitch's.
pub const NORM_WARM_UP: f64 = 8.0;
/// The ratio of the [module documentation](self) (its next to last paragraph). On BROAD's
/// eleven trials and the simulator's scenarios in their right units and axes, no other reading
/// leaves less than 0.9 of the scatter that the readings as given leave unexplained (ties where
/// the sensor turned about one axis only), nothing is flagged with a gyro bias of 2 °/s
/// either, and the map that undoes the AK8963's `(my, mx, −mz)` leaves 0.005–0.33 of what its
/// readings as given (with a bias) leave, on every recording with a window that turns enough
/// (`tests/units_check.rs`).
pub const RATIO: f64 = 0.35;
/// The largest gyro bias fitted for the whole recording, rad/s (5 °/s): beyond it, a bias is
/// fitted per window (the linearisation then fails over a window, 26° at 5 °/s, and a bias
/// per window absorbs that).
pub const RECORDING_BIAS: f64 = 0.087;
/// The margin of the [module documentation](self), over the readings as given and over the
/// drift model; see [`RATIO`].
pub const MARGIN: f64 = 0.01;

/// A reading of the magnetometer check: the magnetometer's columns under a map, or the gyro in
/// another unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagReading {
    /// The magnetometer's columns under a map, the gyro's as given ([`AxisMap::IDENTITY`]: all
    /// as given).
    Columns(AxisMap),
    /// The gyro's readings or the time steps in another unit ([`Reading::GyroInDegrees`],
    /// [`Reading::TimeInMilliseconds`]), or the gyro's columns under a map that is a reflection
    /// ([`Reading::GyroAxes`]; a rotation is [`MagReading::Columns`] of its inverse), the
    /// magnetometer's columns as given. Not tried: [`Reading::GyroInRadians`], whose 57 times
    /// faster integration turns a gyro bias of 0.3 °/s through 90° in a window, far enough to
    /// fit much of a slow drift of a static sensor's readings, and [`Reading::AsGiven`].
    Gyro(Reading),
}

/// The gyro does not turn the magnetometer's readings as the sensor turns, and under another
/// reading it clearly does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagProblem {
    /// The fraction of the readings' scatter explained as given, with a gyro bias fitted (the
    /// recording's, or each window's: the [module documentation](self)), over the windows of
    /// `best`.
    pub as_given: f64,
    /// The fraction explained under the best other reading that explains clearly more than
    /// as given, over the windows where both turned enough.
    pub best: f64,
    /// The readings that explain about as much as `best` (at most twice its unexplained
    /// fraction, or 0.001), the most explaining first, of a map and its negation the simpler
    /// one: the first [`NAMED`].
    pub likely: [Option<MagReading>; NAMED],
    /// How many more readings explain as much.
    pub more: usize,
    /// Whether the accelerometer's readings rule out that the gyro, not the magnetometer, is
    /// the sensor in other axes, for every map of the magnetometer's columns named: the gyro's
    /// columns under the map's inverse (the rotation of the map and its negation) are clearly
    /// less coherent with them than as given, by 0.02 (the recording tilts enough to show it).
    pub gyro_ruled_out: bool,
    /// The unit of the time column the reader was told (which
    /// [`Reading::TimeInMilliseconds`] makes 1000 times finer).
    pub time_unit: TimeUnit,
}

impl core::fmt::Display for MagProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        // two decimals: `best` is at least MARGIN more
        write!(
            f,
            "the gyro does not turn the magnetometer's readings with the sensor (a fixed field and offset explain {:.2} of their scatter as given, with a gyro bias, {:.2} read otherwise, expected near 1): ",
            self.as_given, self.best
        )?;
        let mut first = true;
        for reading in self.likely.iter().flatten() {
            if let MagReading::Gyro(r) = reading {
                if !matches!(r, Reading::GyroAxes(_)) {
                    f.write_str(if first { "" } else { " or " })?;
                    f.write_str(&r.advice(self.time_unit))?;
                    first = false;
                }
            }
        }
        let gyro = self.maps(|r| match r {
            MagReading::Gyro(Reading::GyroAxes(map)) => Some(map),
            _ => None,
        });
        let mag = self.maps(|r| match r {
            MagReading::Columns(map) => Some(map),
            MagReading::Gyro(_) => None,
        });
        write_maps(f, &mut first, ("gyro", 'g'), gyro.clone())?;
        write_maps(f, &mut first, ("magnetometer", 'm'), mag.clone())?;
        if self.more > 0 {
            write!(f, " (or {} other readings as likely)", self.more)?;
        }
        if gyro.chain(mag.clone()).next().is_some() {
            f.write_str(" (the three sensors must use one right-handed body frame: reorder or negate the columns, or give the calibration a [mag] matrix; an MPU-9250's AK8963 reads (my, mx, −mz) of its gyro's axes)")?;
        }
        if mag.clone().next().is_some() && !self.gyro_ruled_out {
            f.write_str(" (or the gyro is the sensor in other axes than the other two, which this recording does not tilt enough to tell)")?;
        }
        Ok(())
    }
}

impl MagProblem {
    /// The maps that `pick` takes from the likely readings.
    fn maps(
        &self,
        pick: fn(MagReading) -> Option<AxisMap>,
    ) -> impl Iterator<Item = AxisMap> + Clone + '_ {
        self.likely.iter().flatten().filter_map(move |r| pick(*r))
    }
}

/// Writes `maps` of a sensor's columns (its name and the letter of its columns) as one
/// question, after an "or" unless `first`.
fn write_maps(
    f: &mut core::fmt::Formatter<'_>,
    first: &mut bool,
    (name, sensor): (&str, char),
    maps: impl Iterator<Item = AxisMap>,
) -> core::fmt::Result {
    let mut any = false;
    for (k, map) in maps.enumerate() {
        if k == 0 {
            f.write_str(if *first { "" } else { " or " })?;
            write!(
                f,
                "the {name}'s columns read as ({sensor}x, {sensor}y, {sensor}z) = "
            )?;
            *first = false;
        } else {
            f.write_str(" or ")?;
        }
        write!(f, "{}", map.columns(sensor))?;
        any = true;
    }
    if any {
        f.write_str("?")?;
    }
    Ok(())
}

/// The sums of one window's readings under one orientation integrated from the gyro.
#[derive(Clone, Copy, Debug)]
struct TurnSums {
    /// `Σ R`.
    r: Matrix,
    /// `Σ R m`.
    rotated: [f64; 3],
}

/// The sums of one window's magnetometer readings and orientations.
#[derive(Clone, Copy, Debug)]
struct WindowSums {
    /// The number of readings.
    n: f64,
    /// `Σ m`, in the magnetometer's unit.
    m: [f64; 3],
    /// `Σ |m|²`.
    square: f64,
    /// `Σ R_ij m_k` under the gyro as given and reversed (`ΣR` is `turns[0].r` and
    /// `turns[INTEGRATIONS − 1].r`).
    moments: [Moments; 2],
    /// Under each integration of [`crate::UnitCheck`]: as given, in the units of [`SCALED`],
    /// and with its axes reversed (`rotated` of the reversed one unused: its moments hold
    /// it).
    turns: [TurnSums; INTEGRATIONS],
    /// The time of the window's first reading, s, and, with `τ` the time since it, `Στ`,
    /// `Στ²` and `Σ τ m`: the sums of the drift model.
    start: Option<f64>,
    tau: f64,
    tau_square: f64,
    tau_m: [f64; 3],
    /// The sums of the bias model, under the gyro as given.
    bias: BiasSums,
}

impl WindowSums {
    const EMPTY: Self = Self {
        n: 0.0,
        m: [0.0; 3],
        square: 0.0,
        moments: [[[[0.0; 3]; 3]; 3]; 2],
        start: None,
        tau: 0.0,
        tau_square: 0.0,
        tau_m: [0.0; 3],
        bias: BiasSums::EMPTY,
        turns: [TurnSums {
            r: [[0.0; 3]; 3],
            rotated: [0.0; 3],
        }; INTEGRATIONS],
    };

    /// The integration whose orientations `reading` uses, and the map of the magnetometer's
    /// columns with the moments it is read from (`None`: as given, from the integration's own
    /// `Σ R m`).
    fn sums(&self, reading: MagReading) -> (&TurnSums, Option<(AxisMap, &Moments)>) {
        match reading {
            MagReading::Columns(map) => (&self.turns[AS_GIVEN], Some((map, &self.moments[0]))),
            MagReading::Gyro(Reading::GyroAxes(map)) => (
                &self.turns[REVERSED],
                Some((map.inverse(), &self.moments[1])),
            ),
            MagReading::Gyro(r) => (&self.turns[1 + scaled_index(r).unwrap_or(0)], None),
        }
    }

    /// The scatter `Σ|m − m̄|²` that `reading` explains, `cᵀ(C + λI)⁻¹c`; `None` where its
    /// integration turned less than [`MIN_SPREAD`].
    fn explained(&self, reading: MagReading) -> Option<f64> {
        let (matrix, c) = self.normal_equations(reading)?;
        Some(quadratic_form_of_inverse(matrix, c))
    }

    /// `C + λI` and `c` of the [module documentation](self) for `reading`, whose solution is
    /// the fitted field; `None` where its integration turned less than [`MIN_SPREAD`].
    fn normal_equations(&self, reading: MagReading) -> Option<(Matrix, [f64; 3])> {
        let (turn, mapped) = self.sums(reading);
        let n = self.n;
        let spread = 3.0 - turn.r.iter().flatten().map(|r| r * r).sum::<f64>() / (n * n);
        let turned = spread >= MIN_SPREAD; // false for NaN too
        if !turned {
            return None;
        }
        let map = mapped.map_or(AxisMap::IDENTITY, |(map, _)| map);
        let pm = map.apply(self.m);
        let c: [f64; 3] = core::array::from_fn(|a| {
            let rotated: f64 = match mapped {
                Some((map, moments)) => (0..3)
                    .map(|i| map.sign(i) * moments[a][i][map.axis[i]])
                    .sum(),
                None => turn.rotated[a],
            };
            let mean: f64 = (0..3).map(|j| turn.r[a][j] * pm[j]).sum();
            rotated - mean / n
        });
        let matrix: Matrix = core::array::from_fn(|a| {
            core::array::from_fn(|b| {
                let outer: f64 = (0..3).map(|j| turn.r[a][j] * turn.r[b][j]).sum();
                let diagonal = if a == b { 1.0 + REGULARISATION } else { 0.0 };
                diagonal * n - outer / n
            })
        });
        Some((matrix, c))
    }

    /// The readings as given with a constant gyro bias `β` (the [module documentation](self)):
    /// with the field and hard iron fitted for each `β`, the scatter explained is
    /// `E₀ + 2sᵀβ − βᵀSβ` to first order (`S`, `s`: the Schur complement of the normal
    /// equations of `θ = (h, b, β)`, linearised about the field `h₀` of the fit without a
    /// bias, which explains `E₀`). Returns `(E₀, s, S)`; `None` where the integration turned
    /// less than [`MIN_SPREAD`], or where the normal equations are singular.
    fn bias_terms(&self) -> Option<BiasTerms> {
        let as_given = MagReading::Columns(AxisMap::IDENTITY);
        let (spread, c) = self.normal_equations(as_given)?;
        let without = quadratic_form_of_inverse(spread, c);
        let h0 = matrix(&spread).cholesky()?.solve(&Vector3::from(c));
        let turn = &self.turns[AS_GIVEN];
        let (normal, g) = self.bias.mag_normal_equations(
            self.n,
            matrix(&turn.r),
            Vector3::from(turn.rotated),
            Vector3::from(self.m),
            h0,
        );
        let fit = normal.fixed_view::<6, 6>(0, 0).into_owned().cholesky()?;
        let cross = normal.fixed_view::<6, 3>(0, 6).into_owned();
        let g_fit = g.fixed_rows::<6>(0).into_owned();
        let curvature =
            normal.fixed_view::<3, 3>(6, 6).into_owned() - cross.transpose() * fit.solve(&cross);
        let moment = g.fixed_rows::<3>(6).into_owned() - cross.transpose() * fit.solve(&g_fit);
        Some(BiasTerms {
            explained: without,
            moment,
            curvature,
        })
    }

    /// `Σ|m − m̄|²`.
    fn scatter(&self) -> f64 {
        let [x, y, z] = self.m;
        self.square - (x * x + y * y + z * z) / self.n
    }

    /// The scatter that the drift model explains: readings that change at a constant rate,
    /// `m_k = b + (t_k − t̄)·d` (no turn at all), `|Σ(τ − τ̄)(m − m̄)|² / Σ(τ − τ̄)²`.
    fn drift_explained(&self) -> f64 {
        let n = self.n;
        let covariance: [f64; 3] =
            core::array::from_fn(|k| self.tau_m[k] - self.tau * self.m[k] / n);
        let variance = self.tau_square - self.tau * self.tau / n;
        let square: f64 = covariance.iter().map(|c| c * c).sum();
        if variance > 0.0 {
            square / variance
        } else {
            0.0
        }
    }
}

/// The terms of one window's (or a sum of windows') scatter explained as given, as a function
/// of the gyro bias `β`: `explained + 2·momentᵀβ − βᵀ·curvature·β`.
#[derive(Clone, Copy, Debug)]
struct BiasTerms {
    explained: f64,
    moment: Vector3<f64>,
    curvature: Matrix3<f64>,
}

impl BiasTerms {
    const ZERO: Self = Self {
        explained: 0.0,
        moment: Vector3::new(0.0, 0.0, 0.0),
        curvature: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    fn add(&mut self, other: &Self) {
        self.explained += other.explained;
        self.moment += other.moment;
        self.curvature += other.curvature;
    }

    fn is_finite(&self) -> bool {
        self.explained.is_finite()
            && self
                .moment
                .iter()
                .chain(self.curvature.iter())
                .all(|x| x.is_finite())
    }

    /// The bias that explains most, `curvature⁻¹·moment` (the curvature regularised by
    /// `10⁻¹⁰` of its largest diagonal entry); zero where it is singular.
    fn bias(&self) -> Vector3<f64> {
        best_bias(&self.curvature, &self.moment).unwrap_or_else(Vector3::zeros)
    }

    /// The scatter explained with the bias `beta`, at least `explained`.
    fn explained_with(&self, beta: Vector3<f64>) -> f64 {
        let with =
            self.explained + 2.0 * self.moment.dot(&beta) - beta.dot(&(self.curvature * beta));
        with.max(self.explained)
    }
}

/// `cᵀ A⁻¹ c` for a symmetric positive definite `A`, by its adjugate.
fn quadratic_form_of_inverse(a: Matrix, c: [f64; 3]) -> f64 {
    let adj = |i: usize, j: usize| {
        let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
        let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det: f64 = (0..3).map(|j| a[0][j] * adj(j, 0)).sum();
    let form: f64 = (0..3)
        .map(|i| (0..3).map(|j| c[i] * adj(i, j) * c[j]).sum::<f64>())
        .sum();
    form / det
}

/// The position of `reading` in [`SCALED`], if it is there.
fn scaled_index(reading: Reading) -> Option<usize> {
    SCALED.iter().position(|(s, _)| *s == reading)
}

/// Every reading of the check: the 48 maps of the magnetometer's columns, as in
/// [`AxisMap::all`] (the identity first), then the gyro's other units it tries, then the 24
/// maps of the gyro's columns that are reflections.
fn readings() -> impl Iterator<Item = MagReading> {
    let maps = AxisMap::all().map(MagReading::Columns);
    let scales = SCALED
        .iter()
        .map(|(r, _)| MagReading::Gyro(*r))
        .filter(|r| slot(*r).is_some());
    let reflections = AxisMap::all()
        .filter(|m| !m.is_rotation())
        .map(|m| MagReading::Gyro(Reading::GyroAxes(m)));
    maps.chain(scales).chain(reflections)
}

/// Where the sums of `reading` are kept; `None` for a reading the check does not try (see
/// [`MagReading::Gyro`]).
fn slot(reading: MagReading) -> Option<usize> {
    match reading {
        MagReading::Columns(map) => Some(map.index()),
        MagReading::Gyro(Reading::GyroAxes(map)) => {
            (!map.is_rotation()).then(|| AxisMap::COUNT + SCALED.len() + map.index())
        }
        MagReading::Gyro(Reading::GyroInRadians) => None,
        MagReading::Gyro(r) => Some(AxisMap::COUNT + scaled_index(r)?),
    }
}

/// The number of slots (of which the 24 of the gyro's maps that are rotations stay unused).
const READINGS: usize = 2 * AxisMap::COUNT + SCALED.len();

/// The readings since the orientations last changed: their number and `Σ m`.
#[derive(Clone, Copy, Debug)]
struct Pending {
    n: f64,
    m: [f64; 3],
}

impl Pending {
    const NONE: Self = Self {
        n: 0.0,
        m: [0.0; 3],
    };
}

/// The magnetometer's evidence over a recording, one window at a time.
#[derive(Clone, Debug)]
pub(crate) struct MagCheck {
    window: WindowSums,
    /// The readings not yet added at their orientations.
    pending: Pending,
    /// The running mean of the readings' log norms (of [`GLITCH_RATIO`]), and their number.
    typical_log_norm: f64,
    norms: f64,
    /// By [`slot`], sums over the completed windows where both the reading's integration and
    /// the gyro's as given turned enough ([`MIN_SPREAD`]): of the scatter the reading explains,
    /// of the terms of the scatter the readings as given explain with a gyro bias, of that
    /// scatter with each window's best bias, of the scatter the drift model explains, and of
    /// the readings' scatter.
    explained: [f64; READINGS],
    given: [BiasTerms; READINGS],
    given_per_window: [f64; READINGS],
    drift: [f64; READINGS],
    scatter: [f64; READINGS],
}

impl MagCheck {
    pub(crate) const EMPTY: Self = Self {
        window: WindowSums::EMPTY,
        pending: Pending::NONE,
        typical_log_norm: 0.0,
        norms: 0.0,
        explained: [0.0; READINGS],
        given: [BiasTerms::ZERO; READINGS],
        given_per_window: [0.0; READINGS],
        drift: [0.0; READINGS],
        scatter: [0.0; READINGS],
    };

    /// Adds a reading `m` (of a finite, positive square) taken at `t` (s), at the orientations
    /// of the next [`Self::flush`], unless it is a glitch ([`GLITCH_RATIO`]).
    pub(crate) fn add(&mut self, m: [f64; 3], t: f64) {
        let log_norm = 0.5 * (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).ln();
        let glitch = log_norm > self.typical_log_norm + GLITCH_RATIO.ln();
        self.norms += 1.0;
        // every reading moves the typical norm, glitches too (a burst of them moves it by a
        // NORM_MEMORYth of theirs each)
        let gain = f64::max(1.0 / self.norms, 1.0 / NORM_MEMORY);
        self.typical_log_norm += (log_norm - self.typical_log_norm) * gain;
        if self.norms <= NORM_WARM_UP || glitch {
            return;
        }
        let w = &mut self.window;
        w.n += 1.0;
        self.pending.n += 1.0;
        // a time before the window's first (a restarted clock) counts as that time, as does a
        // time that is not finite
        let tau = if t.is_finite() {
            f64::max(t - *w.start.get_or_insert(t), 0.0)
        } else {
            0.0
        };
        w.tau += tau;
        w.tau_square += tau * tau;
        for (k, v) in m.iter().enumerate() {
            w.m[k] += v;
            w.square += v * v;
            w.tau_m[k] += tau * v;
            self.pending.m[k] += v;
        }
    }

    /// Advances the integral `A = ∫R dt` of the orientation as given by `dt` s at `r`.
    pub(crate) fn advance(&mut self, r: &Matrix, dt: f64) {
        self.window.bias.advance(r, dt);
    }

    /// Whether readings wait for [`Self::flush`].
    pub(crate) fn has_pending(&self) -> bool {
        self.pending.n > 0.0
    }

    /// Adds the readings since the last flush at the orientations `r` (body → window start) of
    /// the integrations of [`crate::UnitCheck`], where they were all taken.
    pub(crate) fn flush(&mut self, r: &[Matrix; INTEGRATIONS]) {
        let Pending { n, m } = core::mem::replace(&mut self.pending, Pending::NONE);
        let w = &mut self.window;
        for (moments, integration) in w.moments.iter_mut().zip([AS_GIVEN, REVERSED]) {
            for (i, row) in r[integration].iter().enumerate() {
                for (j, r_ij) in row.iter().enumerate() {
                    for (k, m_k) in m.iter().enumerate() {
                        moments[i][j][k] += r_ij * m_k;
                    }
                }
            }
        }
        for (turn, r) in w.turns.iter_mut().zip(r) {
            for (i, row) in r.iter().enumerate() {
                for (j, r_ij) in row.iter().enumerate() {
                    turn.r[i][j] += n * r_ij;
                    turn.rotated[i] += r_ij * m[j];
                }
            }
        }
        w.bias.add(n, &r[AS_GIVEN], m);
        w.bias.add_hard_iron(n, &r[AS_GIVEN]);
    }

    /// Adds the current window to the sums (when `keep`, it has enough readings and its fits
    /// are finite) and starts the next one.
    pub(crate) fn close_window(&mut self, keep: bool) {
        let w = core::mem::replace(&mut self.window, WindowSums::EMPTY);
        let scatter = w.scatter();
        if !keep || w.n < MIN_READINGS || !(scatter.is_finite() && scatter > 0.0) {
            return;
        }
        let Some(given) = w.bias_terms() else {
            return;
        };
        let drift = w.drift_explained();
        let mut explained = [None; READINGS];
        for reading in readings() {
            if let Some(k) = slot(reading) {
                explained[k] = w.explained(reading);
            }
        }
        let finite = |e: &f64| e.is_finite();
        if !(given.is_finite() && finite(&drift) && explained.iter().flatten().all(finite)) {
            return;
        }
        let given_per_window = given.explained_with(given.bias()).min(scatter);
        for (k, e) in explained.into_iter().enumerate() {
            if let Some(e) = e {
                self.explained[k] += e;
                self.given[k].add(&given);
                self.given_per_window[k] += given_per_window;
                self.drift[k] += drift;
                self.scatter[k] += scatter;
            }
        }
    }

    /// The fraction of the readings' scatter that `reading` explains in the completed windows
    /// where its integration and the gyro's as given turned enough ([`MIN_SPREAD`]); `None`
    /// before the first one, or for a reading the check does not try.
    pub(crate) fn explained(&self, reading: MagReading) -> Option<f64> {
        self.fraction(reading, &self.explained)
    }

    /// The fraction of `sums` (by [`slot`]) of the readings' scatter in the windows of
    /// [`Self::explained`].
    fn fraction(&self, reading: MagReading, sums: &[f64; READINGS]) -> Option<f64> {
        let k = slot(reading)?;
        (self.scatter[k] > 0.0).then(|| sums[k] / self.scatter[k])
    }

    /// The problem the recording shows, if any; `time_unit` as in [`MagProblem`]. Readings that
    /// `contradicted` (by the accelerometer's readings) are not tried.
    pub(crate) fn problem(
        &self,
        time_unit: TimeUnit,
        contradicted: impl Fn(MagReading) -> bool,
    ) -> Option<MagProblem> {
        let same_as_given = [AxisMap::IDENTITY, AxisMap::REVERSED].map(MagReading::Columns);
        // one bias for the recording, from the windows where the readings as given turned
        let beta = self.given[0].bias();
        let recording_wide = beta.norm() <= RECORDING_BIAS;
        let given = |r: MagReading| {
            let k = slot(r)?;
            let explained = if recording_wide {
                self.given[k].explained_with(beta).min(self.scatter[k])
            } else {
                self.given_per_window[k]
            };
            (self.scatter[k] > 0.0).then(|| explained / self.scatter[k])
        };
        // each reading against the readings as given (with a bias) over the same windows; a
        // reading that explains no more than the drift model does there shows no turn: it is
        // not tried
        let mut others: Vec<(MagReading, f64, f64)> = readings()
            .filter(|r| !same_as_given.contains(r) && !contradicted(*r))
            .filter_map(|r| {
                let e = self.explained(r)?;
                let drift = self.fraction(r, &self.drift)?;
                (e >= drift + MARGIN).then_some((r, e, given(r)?))
            })
            .collect();
        let clearly_better =
            |e: f64, given: f64| 1.0 - e <= RATIO * (1.0 - given) && e >= given + MARGIN;
        let (_, best, as_given) = others
            .iter()
            .copied()
            .filter(|(_, e, given)| clearly_better(*e, *given))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        // the most explaining first (the reading that undoes the mistake, on the recordings
        // of `tests/units_check.rs`), of equal ones the simpler: the sort is stable
        others.sort_by(|a, b| b.1.total_cmp(&a.1));
        let scored = others.into_iter().map(|(r, e, _)| (r, e));
        let negation = |r| match r {
            MagReading::Columns(map) => Some(MagReading::Columns(map.negated())),
            MagReading::Gyro(_) => None,
        };
        let (likely, more) = tied_with(best, scored, negation);
        Some(MagProblem {
            as_given,
            best,
            likely,
            more,
            gyro_ruled_out: false,
            time_unit,
        })
    }
}
