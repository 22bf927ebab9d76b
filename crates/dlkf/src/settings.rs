//! What the user tunes: [`Settings`], with every field's meaning, unit and default, and
//! [`Settings::validate`].

use crate::{NavigationFrame, Real, Rejection};

/// How the discrete process noise `Q` is formed from the gyro noise (paper Eq 17–18).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ProcessNoiseModel {
    /// `Q = dt² · L R_g Lᵀ` with `R_g = density²/dt` the per-sample gyro variance, i.e.
    /// `Q = dt · L S Lᵀ`: the correctly discretised form (method-notes §1.4). The default.
    #[default]
    Discretised,
    /// `Q = L R_g Lᵀ` exactly as printed in the paper (Eq 17, units inconsistent; about 1/dt² too
    /// large), kept to reproduce the paper literally.
    PaperLiteral,
}

/// Which gyro sample drives the propagation `Φ_k = exp(−[ω×]·dt)` (paper Eq 11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum GyroSample {
    /// The sample passed to `update_gyro`, taken as the mean rate over the interval that ends at
    /// it (how IMUs with internal averaging deliver it). The default.
    #[default]
    Current,
    /// The mean of the previous and the current sample (trapezoidal), for sensors that report
    /// instantaneous rates.
    MeanOfLastTwo,
}

/// Adaptive accelerometer covariance (method-notes §3), driven by the norm deviation
/// `e = | ‖a‖ − g |` (m/s²), a lower bound on the linear acceleration.
///
/// `R_a = σ_a²·I` when `e ≤ inflate_above`; `R_a = (σ_a² + inflation_gain·e²)·I` up to
/// `reject_above`; beyond it the update is skipped (gyro-only propagation).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelAdaptation<T> {
    /// Norm deviation below which the accelerometer gets its nominal covariance, m/s².
    /// Default 0.1 m/s² (≈ 5 σ_a).
    pub inflate_above: T,
    /// Norm deviation at or beyond which the sample is rejected, m/s². Default 1.5 m/s² (≈ 0.15 g).
    pub reject_above: T,
    /// Factor `c` of the inflation `c·e²` added to the variance, dimensionless. Default 1.
    pub inflation_gain: T,
    /// Angular rate above which the sample is rejected (centripetal terms), rad/s, at least
    /// 0.1 (a lower limit would reject samples at rest, whose rate is the gyro's noise).
    /// `None` (the default): no rate test.
    pub max_rate: Option<T>,
}

/// Where the magnetometer gate's reference field (magnitude `‖h‖` of Eq 14, and dip angle) comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FieldReference<T> {
    /// The magnetometer sample that initialised the magnetic stage (with the gravity estimate of
    /// that moment for the dip).
    FirstSample,
    /// Known values, e.g. from `dlkf calib mag`: magnitude in magnetometer units and dip in rad
    /// (positive when the field points below the horizon; `None`: taken from the first sample).
    Known {
        /// Field magnitude `‖h‖`, magnetometer units.
        norm: T,
        /// Dip (inclination) angle, rad.
        dip: Option<T>,
    },
}

/// The magnetometer gate: Eq 14 on the norm, optionally a dip-angle gate (method-notes §1.5),
/// a reference learned online, a low-passed field for the test, and acceptance of a new steady
/// field. A sample outside the gate is skipped, never applied with a large covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagGate<T> {
    /// Norm gate width `ξ_m` as a fraction of the reference magnitude, dimensionless:
    /// accept when `| ‖m‖ − ‖h‖ | < norm_threshold·‖h‖`. Default 0.05.
    pub norm_threshold: T,
    /// Dip gate width, rad: accept when the field's dip below the estimated horizontal plane is
    /// within this of the reference dip. `None`: no dip gate. Default 4° (0.0698 rad).
    pub dip_threshold: Option<T>,
    /// Where the reference starts from. Default [`FieldReference::FirstSample`].
    pub reference: FieldReference<T>,
    /// Time constant with which the reference follows accepted samples, s (online learning of
    /// the local field, so no calibration file is needed). `None`: fixed reference. Default 10 s.
    pub learning_time: Option<T>,
    /// Time constant of the low-pass (in the gyro-propagated frame) of the field that the gate
    /// tests, s: a disturbance must persist to pass. `None`: test raw samples. Default 0.3 s.
    pub filter_time: Option<T>,
    /// Accept a new steady field ("moved to another room") after this long, s: when the gate has
    /// rejected every sample for this long while they agreed with each other (norm and dip within
    /// the gate widths of their own running mean), that mean becomes the reference.
    /// `None`: never. Default 30 s.
    pub new_field_time: Option<T>,
    /// A sample whose magnitude exceeds this many times both the reference magnitude and the
    /// gate's low-passed field, or (with `filter_time`) lies below the low-passed field divided
    /// by it, is a glitch (no magnetometer reads 1000 times the Earth's field; the widest
    /// common range, ±4900 µT, is about 100 times it): rejected as
    /// [`crate::Rejection::MagneticRange`] before it reaches the low-pass, the timers or the
    /// reference, so it changes nothing but the remembered previous sample and the count of
    /// such samples in a row. Without it, one reading of 1e10 µT kept the default gate
    /// rejecting good samples for 5 s (1e30: 19 s, 1e100: 66 s). A run of such samples (two or
    /// more) that has lasted [`crate::MAG_GLITCH_RUN_TIME`] (1 s) is the field, not glitches:
    /// the low-pass restarts at it and its samples go to the gate, so nothing (a reference in
    /// another unit, a low first reading) can lock the stage out for good, while a burst of
    /// glitches shorter than that changes nothing. When the field comes back after a run that
    /// lasted, its samples lie below the lower limit of the low-pass (which restarted at the
    /// run): they are glitches until they too have lasted 1 s (without the lower limit the
    /// low-pass decayed from the run's magnitude, 0.7 s per factor of 10: a minute after
    /// 1e100 µT). Without a low-pass there is no lower limit (nothing remembers the run).
    /// `None` (paper): no limit. Default 1000, dimensionless; at least 10.
    pub glitch_ratio: Option<T>,
}

/// The magnetic stage's model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum MagneticModel<T> {
    /// The paper's 3-state linear Kalman filter on `m^b` with `H = I` (Eqs 8–13).
    Vector,
    /// Heading only (beyond the paper): `m^b` is propagated by the gyro and turned with the
    /// gravity stage's tilt corrections; a magnetometer sample only rotates it about the estimated
    /// vertical, through a scalar Kalman filter on the heading error. The magnetometer can then
    /// never change tilt, and a tilt error cannot leak into heading (by `tan(dip)`).
    Heading(HeadingModel<T>),
}

/// Parameters of [`MagneticModel::Heading`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HeadingModel<T> {
    /// Extra heading process noise, rad²/s, added to the gyro's (absorbs gyro scale-factor and
    /// vertical-bias errors). Default 5e-8 rad²/s (heading time constant ≈ 10 s).
    pub process_noise: T,
    /// Uncertainty of the magnetometer sample's timing in gyro sample periods: the heading
    /// measurement variance grows by `(timing·dt·‖ω‖)²` during fast rotation. `None`: off.
    /// Default 1 sample.
    pub timing_uncertainty: Option<T>,
    /// Heading-innovation gate, rad: skip samples whose heading disagrees with the
    /// gyro-propagated one by more than this (a disturbance that keeps norm and dip).
    /// `None`: off. Default 20° (0.349 rad).
    pub innovation_gate: Option<T>,
    /// Longest time heading may run on the gyro alone because of the innovation gate, s; then
    /// samples are accepted again. Default 20 s.
    pub max_gyro_only_time: T,
}

/// Gyro bias estimation from rest phases (beyond the paper): a rest detector on gyro and
/// accelerometer steadiness, and a Kalman filter on the bias fed by the gyro at rest.
/// Uses gyro and accelerometer only, so roll and pitch never depend on the magnetometer.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RestBias<T> {
    /// Time constant of the low-passes of gyro and accelerometer that the detector compares
    /// against, s. Default 0.5 s.
    pub filter_time: T,
    /// Largest deviation of a gyro sample from its low-pass at rest, rad/s. Default 2 °/s.
    pub max_gyro_deviation: T,
    /// Largest deviation of an accelerometer sample from its low-pass at rest, m/s². Default 0.5 m/s².
    pub max_accel_deviation: T,
    /// Largest low-passed angular rate at rest (bias included), rad/s. Default 3 °/s.
    pub max_rate: T,
    /// How long the sensor must be steady before it counts as at rest, s. Default 1.5 s.
    pub min_duration: T,
    /// One-sigma noise of a gyro sample as a bias measurement at rest, rad/s: the gyro's
    /// per-sample white noise (it also sets the width of the bias filter's innovation gate).
    /// Default 2.2e-3 rad/s (the default `gyro_noise_density` at 100 Hz, 2.157e-4·√100).
    pub measurement_std: T,
    /// Bias random walk, rad/s/√s. Default 1e-4.
    pub random_walk: T,
    /// Initial one-sigma bias uncertainty, rad/s. Default 0.5 °/s. It also sets how far from zero
    /// the first samples at rest may lie (4σ on every axis: 3.5 °/s in all), so keep it at least
    /// a quarter of `clip`.
    pub initial_std: T,
    /// Largest plausible bias magnitude per axis, rad/s; the filter's estimates (at rest and in
    /// motion) are clipped to it, and an axis set beyond it with `Dlkf::set_bias` is left as set.
    /// Default 2 °/s.
    pub clip: T,
}

/// Gyro bias estimation in motion (beyond the paper): the gravity stage's corrections, which a
/// gyro bias makes systematic, are integrated into the bias estimate of [`RestBias`]. A residual
/// bias `e` (rad/s) turns the predicted gravity `x⁻` by `−e × x⁻` per second, which the
/// accelerometer's corrections `Δx = x⁺ − x⁻` undo: on average `x⁻ × Δx / ‖x⁻‖² = e⊥·dt`, the part
/// of `e` across gravity (the vertical part is unobservable from the accelerometer). Each
/// accepted correction therefore adds `x⁻ × Δx / (‖x⁻‖²·time_constant)` to the bias (its rate,
/// the same over `dt` instead of `time_constant`, first clipped to `rest_bias.clip` per axis): an
/// integral feedback, as in a Mahony filter, on the paper's linear stage.
/// Learned only from corrections that an acceleration is unlikely to have caused: accepted
/// inside the innovation gate, after the start-up phase, not at rest (where `rest_bias`
/// measures the bias directly), while the sensor turns slower than `max_rate`, from a sample
/// whose norm lies within `max_norm_deviation` of `g` (or of the accelerometer's norm at the
/// last rest, see [`LowpassNormGate`]). A sustained turn, whose centripetal acceleration tilts
/// the estimate while the gyro turns it, looks like a bias to any such rule: the norm test
/// keeps out turns whose lateral acceleration exceeds about 2.4 m/s² (a bank beyond about 14°),
/// the rate limit fast ones; gentler, slower curves are learned (docs/extensions.md §2b), unless
/// [`SteadyTurn`] holds the estimate on a steady turn's axis, where nothing is left to learn. Each
/// axis is clipped to `rest_bias.clip` (one set beyond it with `Dlkf::set_bias` keeps its
/// value), and what it changes widens the rest filter's gate at the next rest. Has no effect
/// without `rest_bias` (whose estimate it changes); uses gyro and accelerometer only.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MotionBias<T> {
    /// Time constant of the integral feedback, s: a constant residual bias is learned in about
    /// this time plus the gravity stage's own. Default 60 s.
    pub time_constant: T,
    /// Largest norm deviation of an accelerometer sample whose correction is learned from, from
    /// `g` or from the accelerometer's norm at the last rest, whichever is nearer, m/s².
    /// Default 0.3 m/s².
    pub max_norm_deviation: T,
    /// Largest angular rate (bias subtracted) at which corrections are learned from, rad/s.
    /// Default 30 °/s: in a faster rotation any tilt offset (a centripetal acceleration, a
    /// misaligned accelerometer, a gyro scale error) looks like a bias of the rate times the
    /// offset, while the tilt error of a true bias across the rotation axis averages out.
    pub max_rate: T,
}

/// Gravity along the axis of a steady turn (beyond the paper). While the sensor turns steadily
/// about a fixed axis, a vector that stays fixed in the body frame cannot be gravity unless it
/// lies along that axis: gravity is fixed in the navigation frame, so in the body frame it turns
/// about the rotation axis, and only its component along the axis stays put. A turning car, a
/// coordinated turn of an aircraft or a rotor keeps its centripetal acceleration fixed in the body
/// frame, across the vertical rotation axis: the accelerometer then reads a constant vector
/// tilted from gravity by `atan(a_c/g)` (24° for 4.5 m/s²), which the low-pass cannot average out
/// and a gentle turn's norm (10.8 m/s² for that one) does not give away, and the gravity stage
/// would follow it. So once the body-frame low-passes of `rest_bias`'s detector have stayed steady
/// while the sensor turned through `min_angle` at `min_rate` or more (the low-passed
/// accelerometer within `max_accel_change` of where it was when the turn began, the rotation
/// axis within `max_axis_change` of its direction then), the gravity measurement is the low-passed
/// accelerometer vector projected on the rotation axis, with the variance of the axis's direction
/// error, `g²·(rate_error² + σ_b²)/‖ω‖²` (σ_b²: `rest_bias`'s variance), added to the nominal
/// `accel_noise_std²` (no norm rule or gate, nor the innovation gate: the turn's steadiness and
/// the tests below stand for them). A true gravity component `g⊥` across the axis
/// would have turned with the sensor and moved the low-passed vector by `2·g⊥·sin(min_angle/2)`,
/// shrunk by the low-pass's `1/√(1 + (‖ω‖τ)²)` (τ: `rest_bias.filter_time`), which the test
/// scales back: within `max_accel_change` it is at most 0.39 m/s² (2.3°) with the defaults. A
/// turn about an axis that is not vertical (a tilted turntable, a wheel) therefore turns the
/// accelerometer's reading in the body frame and is not steady. The axis is used only when the
/// tilt it removes exceeds three standard deviations of its direction error,
/// `√(rate_error² + σ_b²)/‖ω‖`, only while σ_b² is below half `rest_bias.initial_std²` (after a
/// rest has measured the bias, or a `Dlkf::set_bias` with a small std; about an hour after the
/// last rest it has regrown to that), and only when the projection brings the norm nearer to
/// `g` (or to the accelerometer's norm at the last rest) than the vector itself, as a centripetal
/// acceleration does. (A sensor turning without one, whose gyro has a bias `b` across the axis
/// that the filter does not know, sees an axis tilted by `b/‖ω‖` and a vector of norm `g`, which
/// the projection would shorten.) With a centripetal acceleration the norm cannot tell such a
/// bias: the estimate is then `b/‖ω‖` off instead of about the centripetal tilt, worse when the
/// bias's is the larger (a bias of 2 °/s that appeared after the rest, in a turn of 5 °/s with
/// 1.5 m/s²: 20° against 9°). Has no effect without
/// `rest_bias` (whose low-passes it reads); uses gyro and accelerometer only
/// (docs/extensions.md §1c).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SteadyTurn<T> {
    /// Smallest low-passed angular rate (bias subtracted) of a steady turn, rad/s (≥ 0.01: a
    /// lower one is the gyro's noise, not an axis). Default 5 °/s.
    pub min_rate: T,
    /// How far the sensor must have turned steadily before the axis is used, rad (> 0).
    /// Default 45°.
    pub min_angle: T,
    /// Largest change of the low-passed accelerometer vector (body axes) since the steady turn
    /// began, after scaling it back by `√(1 + (‖ω‖·rest_bias.filter_time)²)` (the low-pass's
    /// shrinking of a component turning with the sensor), m/s² (> 0). Default 0.3 m/s².
    pub max_accel_change: T,
    /// Largest change of the low-passed rotation axis's direction since the steady turn began,
    /// rad (> 0, at most π/2). Default 10°.
    pub max_axis_change: T,
    /// One-sigma error of the bias-corrected angular rate across the axis besides the bias
    /// filter's own uncertainty (a bias drift since the last rest, misalignment), rad/s (> 0, its
    /// square a finite normal float): with the bias filter's variance σ_b² it tilts the axis by
    /// `√(rate_error² + σ_b²)/‖ω‖`, whose variance the measurement carries. Default 0.2 °/s.
    pub rate_error: T,
}

/// When the accelerometer low-pass stands aside (beyond the paper): samples that agree with the
/// predicted gravity within their noise for `min_duration` carry no linear acceleration, so they
/// are used directly, with the sensor's noise `accel_noise_std`; otherwise the low-passed vector is
/// used with its own error `lowpass_std`. Within `norm_gate_time` after such a consistent phase
/// (e.g. the swing of a foot between two stance phases) samples whose norm deviation reaches
/// `reject_above` are skipped: the gyro alone is then better than a strongly accelerated sample.
/// Outside the consistent phases the low-passed vector's `lowpass_std` replaces the variance of
/// `accel_adaptation` (whose norm rule still applies). During the start-up phase every sample is
/// used, with `accel_noise_std`. The timers advance by the time since the previous
/// accelerometer sample (so they run in seconds whatever the accelerometer's rate). Has no
/// effect without `accel_lowpass_time`; uses gyro and accelerometer only.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelConsistency<T> {
    /// Width of the consistency test in standard deviations, dimensionless: a sample `z` is
    /// consistent when `‖z − x⁻‖² < width²·(3σ_a² + tr P⁻)` (x⁻, P⁻: the predicted gravity
    /// stage, σ_a = `accel_noise_std`). Default 3.
    pub width: T,
    /// How long consecutive samples must be consistent before they are used directly, s
    /// (> 0). Default 0.1 s.
    pub min_duration: T,
    /// One-sigma error per axis of the low-passed vector, m/s² (`R_a` when it is used).
    /// Default 0.043 m/s² (keeps the gyro-to-accelerometer noise ratio of the filtered phases
    /// before this extension, 1e-4/0.02, at the gyro density 2.157e-4).
    pub lowpass_std: T,
    /// How long after the last consistent sample the norm gate applies, s. Default 1 s.
    pub norm_gate_time: T,
    /// Norm deviation `| ‖a‖ − g |` at or beyond which a sample is skipped within
    /// `norm_gate_time`, m/s². Default 1.5 m/s² (the paper's `reject_above`).
    pub reject_above: T,
}

/// The gate on the low-passed accelerometer vector's norm (beyond the paper): a low-passed
/// vector whose norm has stayed away from `g` is not gravity. A turn, an aerobatic loop or a
/// swing keeps a linear acceleration for longer than the low-pass averages (its direction
/// rotates with the vehicle in the gyro-propagated frame): the low-passed vector then points
/// tens of degrees, in slow loops up to 180°, away from gravity, and the gravity stage followed
/// it. The deviation `| ‖a_f‖ − g_ref |` is itself low-passed with `averaging_time` (so that a
/// shock, which the low-pass spreads over its time constant, does not close the gate); at
/// `max_deviation` or beyond, the low-passed vector is skipped
/// ([`crate::Rejection::SustainedAcceleration`]) and the gyro carries the attitude; so is a
/// low-passed vector more than 90° from the predicted gravity (in a slow loop it passes through
/// a norm of about `g` while pointing nearly opposite gravity), whatever its norm, for at most
/// [`crate::MAX_OPPOSITE_TIME`] in a row (then the estimate is taken to be wrong). `g_ref` is
/// the nearer of `gravity` and the accelerometer's own magnitude at the last rest phase
/// (`rest_bias`'s detector), so that an accelerometer whose norm is off passes; before the
/// first rest it is `gravity`, and the gate then lets samples through again after
/// `max_skip_time`. Not for a raw sample on the far side of the prediction with a quiet gyro
/// (a turn the gyro missed, which must restart the stage). Samples used directly
/// ([`AccelConsistency`]) and the start-up phase are not gated. Has no effect without
/// `accel_lowpass_time`; uses gyro and accelerometer only.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LowpassNormGate<T> {
    /// The averaged deviation `| ‖a_f‖ − g_ref |` at or beyond which the low-passed vector is
    /// skipped, m/s² (> 0). Default 0.8 m/s² (tuned: 0.7 and below made the BROAD trials worse,
    /// 1.2 lets a 1.5 g loop of 40 s through; docs/extensions.md §1b).
    pub max_deviation: T,
    /// Time constant of the deviation's own low-pass, s (> 0). Default 1 s.
    pub averaging_time: T,
    /// Before the first rest phase (or without `rest_bias`), when `g_ref` is `gravity` alone: after
    /// the averaged deviation has stayed at `max_deviation` or beyond for this long, s, samples
    /// are used again until it falls below (an accelerometer whose norm is off by more than
    /// `max_deviation` and that is never at rest is then corrected with, as without the gate).
    /// Default 60 s.
    pub max_skip_time: T,
}

/// Accelerometer innovation gate with a bounded gyro-only time (beyond the paper; off by
/// default: on the BROAD recordings it made the filter worse, see docs/extensions.md).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AccelInnovationGate<T> {
    /// Skip the update when the angle between the measured and the predicted gravity exceeds
    /// this, rad. Suggested 10°.
    pub max_angle: T,
    /// After this long of consecutive skips, s, samples are used again (recovery) until one
    /// falls inside the gate. Suggested 2 s.
    pub max_gyro_only_time: T,
}

/// Fast convergence after initialisation (beyond the paper).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Startup<T> {
    /// Length of the start-up phase after the first accelerometer sample, s. During it the
    /// magnetometer gates are bypassed and the heading gain is at least `dt/fast_time`.
    /// Default 5 s.
    pub duration: T,
    /// Initial one-sigma of each gravity-state component, m/s². Default 1 m/s².
    pub gravity_std: T,
    /// Initial one-sigma heading uncertainty for [`MagneticModel::Heading`], rad. Default 1 rad.
    pub heading_std: T,
    /// Fastest time constant used during start-up (heading gain floor, field reference), s.
    /// Default 1 s.
    pub fast_time: T,
}

/// Standard gravity `g₀` = 9.80665 m/s² (the default [`Settings::gravity`], and the `g` of
/// accelerometer units in g and mg).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Every tunable parameter of the dual-linear Kalman filter (Method A).
///
/// [`Settings::default`] is the recommended configuration; [`Settings::paper`] is the filter as
/// printed in the paper (with its errors corrected, method-notes §8). Units: SI (rad, s, m/s²);
/// magnetometer quantities in whatever unit the magnetometer samples use (µT in the CLI).
///
/// With the `serde` feature, a field left out takes [`Settings::default`]'s value, but an
/// optional part left out is off (`None`, which serialisation leaves out), so that serialised
/// settings read back the same in any format; an unknown field is an error. Deserialising a
/// partial description therefore leaves the optional parts it does not name off, not at their
/// defaults. The CLI's settings files (`dlkf_io::FilterSettings`) follow the other rule: an
/// omitted part keeps its default and `name = false` switches it off, so write them with
/// `dlkf settings --print-default` or `--print-paper` (or `dlkf_io::settings_toml`), not with
/// a serde serialiser, which leaves switched-off parts out.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct Settings<T> {
    /// Navigation frame of the outputs (quaternion, Euler angles). Default [`NavigationFrame::Ned`].
    pub frame: NavigationFrame,
    /// Local gravity magnitude `g`, m/s². Default 9.80665. The filter initialises from the
    /// first accelerometer sample whose magnitude lies within `g/2` of it (0.5 g … 1.5 g: a
    /// sample taken at rest or nearly so); one further off is rejected as
    /// [`crate::Rejection::AccelerationNorm`], since the gravity estimate's magnitude, once
    /// set, is only slowly corrected.
    pub gravity: T,
    /// Gyro white-noise density (angle random walk) per body axis, rad/s/√Hz (= rad/√s).
    /// The per-sample variance of Eq 18 is `R_g = density²/dt`. Paper 2.157e-4 on every axis
    /// (Table 1 Model 1, σ² = 4.654e-6 (rad/s)² at 100 Hz; 0.74 °/√h), also the default.
    pub gyro_noise_density: [T; 3],
    /// Largest plausible angular rate, rad/s. A gyro sample faster than this is a glitch (a
    /// corrupted reading) and is rejected as [`crate::Rejection::GyroRange`]: its time step is
    /// not taken and nothing changes, where it would have turned the estimate by an arbitrary
    /// angle. `None` (paper): no limit. Default 125 rad/s (7,160 °/s): a ±4000 °/s gyro, the
    /// widest range of common MEMS parts, reads at most 4000·√3 ≈ 6,930 °/s (BROAD's fastest
    /// trial reaches 1,450 °/s). For a faster sensor, set it above its range times √3. At
    /// least 2 rad/s (the smallest range of common gyros, ±125 °/s, is 2.2 rad/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub gyro_max_rate: Option<T>,
    /// Longest time step the gyro propagation takes, s. A longer one is a gap in the data
    /// (dropped samples, a sensor that slept, a garbled timestamp), across which one gyro reading
    /// cannot tell how the sensor turned: it is rejected as [`crate::Rejection::TimeGap`], the
    /// estimate is dropped, and the next accelerometer sample initialises the filter again (the
    /// next magnetometer sample the heading), as at the start, start-up phase included. The gyro
    /// bias estimate is kept, its variance grown over the gap. `None` (paper): every positive
    /// finite step is taken, and the estimate is turned by the one reading after a gap over the
    /// whole of it. Default 1.5 s (the step above which `dlkf filter` has always warned of a
    /// gap).
    #[cfg_attr(feature = "serde", serde(default))]
    pub max_time_step: Option<T>,
    /// How `Q` is discretised (Eq 17). Default [`ProcessNoiseModel::Discretised`].
    pub process_noise: ProcessNoiseModel,
    /// Which gyro sample drives `Φ` (Eq 11). Default [`GyroSample::Current`].
    pub gyro_sample: GyroSample,
    /// Accelerometer noise, one sigma per axis per sample at the data rate, m/s². `R_a = σ_a²·I`.
    /// With `accel_lowpass_time` but without `accel_consistency`, the one-sigma error of the
    /// low-passed vector. Paper and default 0.02 m/s².
    pub accel_noise_std: T,
    /// Largest plausible accelerometer magnitude, in multiples of `gravity` (dimensionless). A
    /// sample above it is a glitch (a corrupted reading: no motion an attitude filter follows
    /// produces it) and is rejected as [`crate::Rejection::AccelerationRange`] before it reaches
    /// the low-pass, the timers or the rest detector, so it changes nothing; without the limit,
    /// one reading of 1e10 m/s² left the default preset's roll 0.2 rad off after 300 s. `None`
    /// (paper): no limit. Default 32: a ±16 g accelerometer, the widest range of common MEMS parts, reads at
    /// most 16√3 ≈ 27.7 g (BROAD's tapping trial reaches 16.2 g). For a wider-range sensor, set
    /// it above its range times √3. At least 1.5 (the largest magnitude that initialises).
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_max_g: Option<T>,
    /// Adaptive accelerometer covariance on the norm deviation (method-notes §3); `None`: always
    /// `R_a = σ_a²·I`. Paper: `Some` with the [`AccelAdaptation`] defaults. Default `None`
    /// (the low-pass below handles linear accelerations better).
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_adaptation: Option<AccelAdaptation<T>>,
    /// Time constant of the accelerometer low-pass in the gyro-propagated frame, s: the gravity
    /// stage is corrected with `a_f ← Φa_f + (dt/τ)(z₁ − Φa_f)` instead of the raw sample, so a
    /// linear acceleration (whose mean over τ is bounded by Δv/τ) is averaged out while rotation
    /// is not smeared. `None` (paper): raw samples. Default 2 s (its error is
    /// `accel_consistency.lowpass_std`, or `accel_noise_std` without `accel_consistency`).
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_lowpass_time: Option<T>,
    /// Consistent samples bypass the low-pass, which is then used with its own error; a norm
    /// gate after consistent phases. `None` (paper): off. Default `Some` with the
    /// [`AccelConsistency`] defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_consistency: Option<AccelConsistency<T>>,
    /// The gate on the low-passed vector's norm, for sustained accelerations (turns, loops).
    /// With `rest_bias`, it also accepts the accelerometer's own norm at rest as a reference.
    /// `None` (paper): off. Default `Some` with the [`LowpassNormGate`] defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_lowpass_norm_gate: Option<LowpassNormGate<T>>,
    /// Innovation gate with bounded gyro-only time. `None` (paper and default): off.
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_innovation_gate: Option<AccelInnovationGate<T>>,
    /// Gyro bias estimation at rest. `None` (paper): the gyro is used as it comes.
    /// Default `Some` with the [`RestBias`] defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rest_bias: Option<RestBias<T>>,
    /// Gyro bias estimation in motion, from the gravity stage's corrections; no effect without
    /// `rest_bias`.
    /// `None` (paper): the bias changes only at rest. Default `Some` with the [`MotionBias`]
    /// defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub motion_bias: Option<MotionBias<T>>,
    /// Gravity along the axis of a steady turn, for a turning vehicle's centripetal
    /// acceleration; no effect without `rest_bias`. `None` (paper): off. Default `Some` with the
    /// [`SteadyTurn`] defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub steady_turn: Option<SteadyTurn<T>>,
    /// Magnetometer noise, one sigma per axis per sample, magnetometer units. `R_m = σ_m²·I`.
    /// Paper 0.5, default 0.7 (µT).
    pub mag_noise_std: T,
    /// The magnetic stage's model. Paper [`MagneticModel::Vector`]; default
    /// [`MagneticModel::Heading`] with the [`HeadingModel`] defaults.
    pub magnetic_model: MagneticModel<T>,
    /// The magnetometer gate; `None`: every finite non-zero sample is used. Paper: Eq 14 only
    /// (5 % of the first sample's norm); default: norm and dip against a reference learned online
    /// from a low-passed field, with new-field acceptance (the [`MagGate`] defaults).
    #[cfg_attr(feature = "serde", serde(default))]
    pub mag_gate: Option<MagGate<T>>,
    /// Skip a magnetometer sample that is bit-identical to the previous one (a sensor that
    /// repeats its last value between readings delivers no new measurement). Paper `false`,
    /// default `true`.
    pub skip_repeated_mag: bool,
    /// Fast start-up. `None` (paper): initial covariances as below. Default `Some` with the
    /// [`Startup`] defaults.
    #[cfg_attr(feature = "serde", serde(default))]
    pub startup: Option<Startup<T>>,
    /// Magnetic declination added to the magnetic heading to give true heading, rad, positive
    /// east, within ±π. Default 0 (magnetic heading).
    pub declination: T,
    /// Initial one-sigma uncertainty of each gravity-state component, m/s² (`P₁,₀ = σ²·I`),
    /// unless `startup` sets its own. Default 0.02 m/s² (= `R_a`, method-notes §1.6).
    pub initial_gravity_std: T,
    /// Initial one-sigma uncertainty of each magnetic-state component for
    /// [`MagneticModel::Vector`], magnetometer units (`P₂,₀ = σ²·I`). Default 0.5 (= `R_m`).
    pub initial_mag_std: T,
    /// Whether the magnetic (heading) stage runs; it can also be switched at run time.
    /// Default `true`.
    pub magnetic_stage: bool,
}

/// A setting that [`Settings::validate`] refused, with the field's name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SettingsError {
    /// The offending field, e.g. `"accel_noise_std"`.
    pub field: &'static str,
    /// What the field must satisfy.
    pub requirement: &'static str,
}

impl core::error::Error for SettingsError {}

impl core::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "setting `{}` must be {}", self.field, self.requirement)
    }
}

impl<T: Real> Default for AccelAdaptation<T> {
    fn default() -> Self {
        Self {
            inflate_above: T::lit(0.1),
            reject_above: T::lit(1.5),
            inflation_gain: T::one(),
            max_rate: None,
        }
    }
}

impl<T: Real> Default for AccelConsistency<T> {
    fn default() -> Self {
        Self {
            width: T::lit(3.0),
            min_duration: T::lit(0.1),
            lowpass_std: T::lit(0.043),
            norm_gate_time: T::one(),
            reject_above: T::lit(1.5),
        }
    }
}

impl<T: Real> Default for LowpassNormGate<T> {
    fn default() -> Self {
        Self {
            max_deviation: T::lit(0.8),
            averaging_time: T::one(),
            max_skip_time: T::lit(60.0),
        }
    }
}

impl<T: Real> Default for MagGate<T> {
    fn default() -> Self {
        Self {
            norm_threshold: T::lit(0.05),
            dip_threshold: Some(T::lit(4.0_f64.to_radians())),
            reference: FieldReference::FirstSample,
            learning_time: Some(T::lit(10.0)),
            filter_time: Some(T::lit(0.3)),
            new_field_time: Some(T::lit(30.0)),
            glitch_ratio: Some(T::lit(1000.0)),
        }
    }
}

impl<T: Real> MagGate<T> {
    /// Whether the gate computes the dip angle (the dip threshold, the new-field rule and the
    /// reference learning use it; the paper's norm gate alone does not).
    pub(crate) fn uses_dip(&self) -> bool {
        self.dip_threshold.is_some()
            || self.new_field_time.is_some()
            || self.learning_time.is_some()
    }

    /// The paper's Eq 14: a 5 % norm gate around the first sample's magnitude, nothing else.
    pub fn paper() -> Self {
        Self {
            norm_threshold: T::lit(0.05),
            dip_threshold: None,
            reference: FieldReference::FirstSample,
            learning_time: None,
            filter_time: None,
            new_field_time: None,
            glitch_ratio: None,
        }
    }
}

impl<T: Real> Default for HeadingModel<T> {
    fn default() -> Self {
        Self {
            process_noise: T::lit(5e-8),
            timing_uncertainty: Some(T::one()),
            innovation_gate: Some(T::lit(20.0_f64.to_radians())),
            max_gyro_only_time: T::lit(20.0),
        }
    }
}

impl<T: Real> Default for RestBias<T> {
    fn default() -> Self {
        let dps = |x: f64| T::lit(x.to_radians());
        Self {
            filter_time: T::lit(0.5),
            max_gyro_deviation: dps(2.0),
            max_accel_deviation: T::lit(0.5),
            max_rate: dps(3.0),
            min_duration: T::lit(1.5),
            measurement_std: T::lit(2.2e-3),
            random_walk: T::lit(1e-4),
            initial_std: dps(0.5),
            clip: dps(2.0),
        }
    }
}

impl<T: Real> Default for MotionBias<T> {
    fn default() -> Self {
        Self {
            time_constant: T::lit(60.0),
            max_norm_deviation: T::lit(0.3),
            max_rate: T::lit(30f64.to_radians()),
        }
    }
}

impl<T: Real> Default for SteadyTurn<T> {
    fn default() -> Self {
        let deg = |x: f64| T::lit(x.to_radians());
        Self {
            min_rate: deg(5.0),
            min_angle: deg(45.0),
            max_accel_change: T::lit(0.3),
            max_axis_change: deg(10.0),
            rate_error: deg(0.2),
        }
    }
}

impl<T: Real> Default for Startup<T> {
    fn default() -> Self {
        Self {
            duration: T::lit(5.0),
            gravity_std: T::one(),
            heading_std: T::one(),
            fast_time: T::one(),
        }
    }
}

impl<T: Real> Default for Settings<T> {
    /// The recommended settings: the paper's filter plus the extensions of docs/extensions.md
    /// (accelerometer low-pass that stands aside while the samples agree with the prediction,
    /// rest bias estimation, heading-only magnetic stage with learned gates, fast start-up),
    /// chosen once for all recordings.
    fn default() -> Self {
        Self {
            accel_noise_std: T::lit(0.02),
            gyro_max_rate: Some(T::lit(125.0)),
            max_time_step: Some(T::lit(1.5)),
            accel_max_g: Some(T::lit(32.0)),
            accel_adaptation: None,
            accel_lowpass_time: Some(T::lit(2.0)),
            accel_consistency: Some(AccelConsistency::default()),
            accel_lowpass_norm_gate: Some(LowpassNormGate::default()),
            rest_bias: Some(RestBias::default()),
            motion_bias: Some(MotionBias::default()),
            steady_turn: Some(SteadyTurn::default()),
            mag_noise_std: T::lit(0.7),
            magnetic_model: MagneticModel::Heading(HeadingModel::default()),
            mag_gate: Some(MagGate::default()),
            skip_repeated_mag: true,
            startup: Some(Startup::default()),
            ..Self::paper()
        }
    }
}

impl<T: Real> Settings<T> {
    /// The paper's filter as printed (Eqs 4–18, with the corrections of method-notes §8: `Q` with
    /// `dt²`, `z₁ = −f`, atan2), the §3 adaptive accelerometer covariance and the Eq 14 gate, with
    /// the paper's Table 1 gyro noise. No extension is enabled.
    pub fn paper() -> Self {
        Self {
            frame: NavigationFrame::Ned,
            gravity: T::lit(STANDARD_GRAVITY),
            gyro_noise_density: [T::lit(2.157e-4); 3],
            gyro_max_rate: None,
            max_time_step: None,
            process_noise: ProcessNoiseModel::Discretised,
            gyro_sample: GyroSample::Current,
            accel_noise_std: T::lit(0.02),
            accel_max_g: None,
            accel_adaptation: Some(AccelAdaptation::default()),
            accel_lowpass_time: None,
            accel_consistency: None,
            accel_lowpass_norm_gate: None,
            accel_innovation_gate: None,
            rest_bias: None,
            motion_bias: None,
            steady_turn: None,
            mag_noise_std: T::lit(0.5),
            magnetic_model: MagneticModel::Vector,
            mag_gate: Some(MagGate::paper()),
            skip_repeated_mag: false,
            declination: T::zero(),
            initial_gravity_std: T::lit(0.02),
            initial_mag_std: T::lit(0.5),
            startup: None,
            magnetic_stage: true,
        }
    }

    /// Checks every field, returning the first one that is out of range. Standard deviations and
    /// noise densities enter the filter squared, so they must lie within about 1.5e-154 …
    /// 1.3e154 in `f64` (1.1e-19 … 1.8e19 in `f32`), where their squares are finite normal floats;
    /// within that, any unit works (a magnetometer in tesla, nanotesla or counts).
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive = |x: T| x.is_finite() && x > T::zero();
        let non_negative = |x: T| x.is_finite() && x >= T::zero();
        let opt_positive = |x: Option<T>| x.is_none_or(positive);
        let at_least = |low: f64| move |x: T| x.is_finite() && x >= T::lit(low);
        let opt_at_least = |x: Option<T>, low: f64| x.is_none_or(at_least(low));
        // a standard deviation (or density) enters the filter as its square, which must be a
        // finite normal float: the value within ≈ 1.5e-154 … 1.3e154 in f64, 1.1e-19 … 1.8e19
        // in f32
        let sigma = |x: T| positive(x) && x * x >= T::MIN_POSITIVE && (x * x).is_finite();
        macro_rules! with_square {
            ($what:literal) => {
                concat!(
                    $what,
                    " within 1.5e-154 … 1.3e154 in f64, 1.1e-19 … 1.8e19 in f32 (its square a \
                     finite normal float)"
                )
            };
        }
        const SIGMA_ACCEL: &str = with_square!("finite and > 0 (m/s²),");
        const SIGMA_MAG: &str = with_square!("finite and > 0 (magnetometer units),");
        const SIGMA_RATE: &str = with_square!("finite and > 0 (rad/s),");
        let check = |ok: bool, field, requirement| {
            if ok {
                Ok(())
            } else {
                Err(SettingsError { field, requirement })
            }
        };
        check(positive(self.gravity), "gravity", "finite and > 0 (m/s²)")?;
        check(
            self.gyro_noise_density.iter().all(|&d| sigma(d)),
            "gyro_noise_density",
            with_square!("on every axis (rad/s/√Hz) finite and > 0,"),
        )?;
        check(
            opt_at_least(self.gyro_max_rate, 2.0),
            "gyro_max_rate",
            "finite and ≥ 2 rad/s (the smallest range of common gyros, ±125 °/s, is 2.2 rad/s)",
        )?;
        check(
            opt_positive(self.max_time_step),
            "max_time_step",
            "finite and > 0 (s)",
        )?;
        check(sigma(self.accel_noise_std), "accel_noise_std", SIGMA_ACCEL)?;
        check(
            opt_at_least(self.accel_max_g, 1.5),
            "accel_max_g",
            "finite and ≥ 1.5 (multiples of gravity)",
        )?;
        check(sigma(self.mag_noise_std), "mag_noise_std", SIGMA_MAG)?;
        check(
            self.declination.abs() <= T::pi(),
            "declination",
            "within ±π (rad)",
        )?;
        check(
            sigma(self.initial_gravity_std),
            "initial_gravity_std",
            SIGMA_ACCEL,
        )?;
        check(sigma(self.initial_mag_std), "initial_mag_std", SIGMA_MAG)?;
        check(
            opt_positive(self.accel_lowpass_time),
            "accel_lowpass_time",
            "finite and > 0 (s)",
        )?;
        if let Some(a) = &self.accel_adaptation {
            check(
                non_negative(a.inflate_above),
                "accel_adaptation.inflate_above",
                "finite and ≥ 0",
            )?;
            check(
                positive(a.reject_above)
                    && a.reject_above >= a.inflate_above
                    && a.reject_above >= self.accel_noise_std * T::lit(0.1),
                "accel_adaptation.reject_above",
                "finite, > 0, ≥ inflate_above and ≥ accel_noise_std/10 (m/s²)",
            )?;
            check(
                non_negative(a.inflation_gain),
                "accel_adaptation.inflation_gain",
                "finite and ≥ 0",
            )?;
            check(
                opt_at_least(a.max_rate, 0.1),
                "accel_adaptation.max_rate",
                "finite and ≥ 0.1 rad/s (above a gyro's noise at rest)",
            )?;
        }
        if let Some(c) = &self.accel_consistency {
            check(
                positive(c.width),
                "accel_consistency.width",
                "finite and > 0",
            )?;
            check(
                positive(c.min_duration),
                "accel_consistency.min_duration",
                "finite and > 0 (s)",
            )?;
            check(
                sigma(c.lowpass_std),
                "accel_consistency.lowpass_std",
                SIGMA_ACCEL,
            )?;
            check(
                non_negative(c.norm_gate_time),
                "accel_consistency.norm_gate_time",
                "finite and ≥ 0 (s)",
            )?;
            check(
                positive(c.reject_above) && c.reject_above >= self.accel_noise_std * T::lit(0.1),
                "accel_consistency.reject_above",
                "finite, > 0 and ≥ accel_noise_std/10 (m/s²)",
            )?;
        }
        if let Some(g) = &self.accel_lowpass_norm_gate {
            check(
                positive(g.max_deviation),
                "accel_lowpass_norm_gate.max_deviation",
                "finite and > 0 (m/s²)",
            )?;
            check(
                positive(g.averaging_time),
                "accel_lowpass_norm_gate.averaging_time",
                "finite and > 0 (s)",
            )?;
            check(
                non_negative(g.max_skip_time),
                "accel_lowpass_norm_gate.max_skip_time",
                "finite and ≥ 0 (s)",
            )?;
        }
        if let Some(g) = &self.accel_innovation_gate {
            check(
                positive(g.max_angle),
                "accel_innovation_gate.max_angle",
                "finite and > 0 (rad)",
            )?;
            check(
                non_negative(g.max_gyro_only_time),
                "accel_innovation_gate.max_gyro_only_time",
                "finite and ≥ 0 (s)",
            )?;
        }
        if let Some(r) = &self.rest_bias {
            for (ok, field, requirement) in [
                (
                    positive(r.filter_time),
                    "rest_bias.filter_time",
                    "finite and > 0 (s)",
                ),
                (
                    positive(r.max_gyro_deviation),
                    "rest_bias.max_gyro_deviation",
                    "finite and > 0 (rad/s)",
                ),
                (
                    positive(r.max_accel_deviation),
                    "rest_bias.max_accel_deviation",
                    "finite and > 0 (m/s²)",
                ),
                (
                    positive(r.max_rate),
                    "rest_bias.max_rate",
                    "finite and > 0 (rad/s)",
                ),
                (
                    positive(r.min_duration),
                    "rest_bias.min_duration",
                    "finite and > 0 (s)",
                ),
                (
                    sigma(r.measurement_std),
                    "rest_bias.measurement_std",
                    SIGMA_RATE,
                ),
                (
                    sigma(r.random_walk),
                    "rest_bias.random_walk",
                    with_square!("finite and > 0 (rad/s/√s),"),
                ),
                (sigma(r.initial_std), "rest_bias.initial_std", SIGMA_RATE),
                (positive(r.clip), "rest_bias.clip", "finite and > 0 (rad/s)"),
            ] {
                check(ok, field, requirement)?;
            }
        }
        if let Some(m) = &self.motion_bias {
            check(
                positive(m.time_constant),
                "motion_bias.time_constant",
                "finite and > 0 (s)",
            )?;
            check(
                positive(m.max_norm_deviation),
                "motion_bias.max_norm_deviation",
                "finite and > 0 (m/s²)",
            )?;
            check(
                positive(m.max_rate),
                "motion_bias.max_rate",
                "finite and > 0 (rad/s)",
            )?;
        }
        if let Some(t) = &self.steady_turn {
            check(
                at_least(0.01)(t.min_rate),
                "steady_turn.min_rate",
                "finite and ≥ 0.01 rad/s (below it the gyro's noise is no axis)",
            )?;
            check(
                positive(t.min_angle),
                "steady_turn.min_angle",
                "finite and > 0 (rad)",
            )?;
            check(
                positive(t.max_accel_change),
                "steady_turn.max_accel_change",
                "finite and > 0 (m/s²)",
            )?;
            check(
                positive(t.max_axis_change) && t.max_axis_change <= T::frac_pi_2(),
                "steady_turn.max_axis_change",
                "finite, > 0 and ≤ π/2 (rad)",
            )?;
            check(sigma(t.rate_error), "steady_turn.rate_error", SIGMA_RATE)?;
        }
        if let MagneticModel::Heading(h) = &self.magnetic_model {
            check(
                non_negative(h.process_noise),
                "magnetic_model.process_noise",
                "finite and ≥ 0",
            )?;
            check(
                h.timing_uncertainty.is_none_or(sigma),
                "magnetic_model.timing_uncertainty",
                with_square!("finite and > 0 (gyro sample periods),"),
            )?;
            check(
                opt_positive(h.innovation_gate),
                "magnetic_model.innovation_gate",
                "finite and > 0 (rad)",
            )?;
            check(
                non_negative(h.max_gyro_only_time),
                "magnetic_model.max_gyro_only_time",
                "finite and ≥ 0",
            )?;
        }
        if let Some(g) = &self.mag_gate {
            check(
                at_least(1e-3)(g.norm_threshold),
                "mag_gate.norm_threshold",
                "finite and ≥ 0.001 (below a magnetometer's noise, every sample is rejected)",
            )?;
            check(
                opt_at_least(g.dip_threshold, 1e-3),
                "mag_gate.dip_threshold",
                "finite and ≥ 0.001 rad (below a magnetometer's noise, every sample is rejected)",
            )?;
            check(
                opt_positive(g.learning_time),
                "mag_gate.learning_time",
                "finite and > 0 (s)",
            )?;
            check(
                opt_positive(g.filter_time),
                "mag_gate.filter_time",
                "finite and > 0 (s)",
            )?;
            check(
                opt_positive(g.new_field_time),
                "mag_gate.new_field_time",
                "finite and > 0 (s)",
            )?;
            check(
                opt_at_least(g.glitch_ratio, 10.0),
                "mag_gate.glitch_ratio",
                "finite and ≥ 10 (a magnet can multiply the field by 100)",
            )?;
            if let FieldReference::Known { norm, dip } = g.reference {
                check(positive(norm), "mag_gate.reference.norm", "finite and > 0")?;
                let dip_ok = dip.is_none_or(|d| d.is_finite() && d.abs() <= T::frac_pi_2());
                check(
                    dip_ok,
                    "mag_gate.reference.dip",
                    "finite and within ±π/2 (rad)",
                )?;
            }
        }
        if let Some(s) = &self.startup {
            for (ok, field, requirement) in [
                (
                    positive(s.duration),
                    "startup.duration",
                    "finite and > 0 (s)",
                ),
                (sigma(s.gravity_std), "startup.gravity_std", SIGMA_ACCEL),
                (
                    sigma(s.heading_std),
                    "startup.heading_std",
                    with_square!("finite and > 0 (rad),"),
                ),
                (
                    positive(s.fast_time),
                    "startup.fast_time",
                    "finite and > 0 (s)",
                ),
            ] {
                check(ok, field, requirement)?;
            }
        }
        Ok(())
    }
}

impl<T: Real> Settings<T> {
    /// Whether the magnetometer update uses the unit down vector (the dip and the heading model).
    pub(crate) fn uses_down(&self) -> bool {
        self.mag_gate.as_ref().is_some_and(MagGate::uses_dip)
            || matches!(self.magnetic_model, MagneticModel::Heading(_))
    }

    /// The `Q` scale for one step of `dt` seconds: `dt` for the discretised model, `1/dt` for the
    /// paper-literal one (method-notes §1.4), so that `Q = scale · L S Lᵀ`.
    pub(crate) fn q_scale(&self, dt: T) -> T {
        match self.process_noise {
            ProcessNoiseModel::Discretised => dt,
            ProcessNoiseModel::PaperLiteral => T::one() / dt,
        }
    }

    /// The deviation `| ‖z‖ − g |` of a gravity measurement of norm `z_norm` from the local
    /// gravity, m/s² (the statistic of the norm rules).
    pub(crate) fn norm_deviation(&self, z_norm: T) -> T {
        (z_norm - self.gravity).abs()
    }

    /// Whether an accelerometer sample of squared magnitude `norm_squared` ((m/s²)²) may
    /// initialise the gravity stage: within `g/2` of `g` (see [`Settings::gravity`]).
    pub(crate) fn initialises(&self, norm_squared: T) -> bool {
        crate::real::near_length(norm_squared, self.gravity)
    }

    /// [`Settings::accel_max_g`]'s test of an accelerometer sample whose squared magnitude
    /// is `norm_squared` ((m/s²)²).
    pub(crate) fn plausible_accel(&self, norm_squared: T) -> Result<(), Rejection> {
        let max = self.accel_max_g.map(|m| m * self.gravity);
        match max {
            Some(max) if norm_squared > max * max => Err(Rejection::AccelerationRange),
            _ => Ok(()),
        }
    }

    /// The accelerometer variance `R_a` (per axis) for a gravity measurement of norm `z_norm`
    /// (m/s²) at squared angular rate `rate_squared` ((rad/s)²), or why the sample is rejected
    /// (method-notes §3).
    pub(crate) fn accel_variance(
        &self,
        z_norm: T,
        rate_squared: Option<T>,
    ) -> Result<T, Rejection> {
        let base = self.accel_noise_std * self.accel_noise_std;
        let Some(a) = &self.accel_adaptation else {
            return Ok(base);
        };
        let e = self.norm_deviation(z_norm);
        if a.max_rate
            .zip(rate_squared)
            .is_some_and(|(max, w2)| w2 > max * max)
        {
            Err(Rejection::AccelerationRate)
        } else if e >= a.reject_above {
            Err(Rejection::AccelerationNorm)
        } else if e > a.inflate_above {
            Ok(base + a.inflation_gain * e * e)
        } else {
            Ok(base)
        }
    }
}
