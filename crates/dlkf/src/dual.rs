//! Method A: the dual-linear Kalman filter (paper §3, Fig 2): a gravity stage and a magnetic
//! stage, two independent filters sharing one gyro propagation, plus the extensions of
//! docs/extensions.md, each a setting.

use crate::frame::declination_sin_cos;
use crate::magnetic::Context;
use crate::real::{all_finite, checked_gyro, checked_vector, min};
use crate::rest::{growing_memory_gain, lowpass_gain};
use crate::stage::{transition, Restart, StageState, VectorKf};
use crate::state::{
    BiasState, FieldState, GravityState, MagneticState, RestState, State, TurnState,
};
use crate::vector::{cov_to_na, from_na, product, to_na};
use crate::{
    AccelConsistency, Estimate, GyroSample, LowpassNormGate, MagneticModel, OrientationFilter,
    Outcome, Real, Rejection, Report, Settings, SettingsError, Vec3,
};
use nalgebra::{Matrix3, Vector3};

/// How long the gravity measurements must point into the other hemisphere than the predicted
/// gravity, in a row and with the gyro below [`FAR_SIDE_MAX_RATE`], before the gravity stage
/// starts again from them, s (see [`Outcome::Restarted`]).
///
/// Gravity more than 90° from the accelerometer's specific force takes an acceleration of more
/// than `g` downwards. A loop (the top of an aerobatic loop or a swing, a sensor on a turning
/// arm) has that for seconds, but turns the sensor while it does: with the gyro quiet, a second
/// of it means the gyro missed a turn (it was off, lost or saturated). A stage whose gain is
/// small (the default's low-pass while the samples disagree with the prediction) would take tens
/// of seconds to rotate its vector that far; a restart after this long mends it at once.
pub const FAR_SIDE_RESTART_TIME: f64 = 1.0;

/// The largest gyro rate (bias subtracted, rad/s) at which measurements on the far side count
/// towards [`FAR_SIDE_RESTART_TIME`]: 5°/s. A loop with more than `g` of centripetal
/// acceleration at less than that needs a speed above 110 m/s (`a = ω·v`), beyond a sensor
/// this filter is made for; a gyro bias above it (an uncalibrated MEMS gyro can have 5°/s)
/// keeps this restart from acting, not the one after a collapse.
pub const FAR_SIDE_MAX_RATE: f64 = 0.087;

/// The longest the low-pass norm gate ([`crate::LowpassNormGate`]) skips a low-passed vector
/// for pointing into the other hemisphere than the predicted gravity, in a row, s; after that
/// the estimate, not the low-pass, is taken to be wrong and the vector is used again.
///
/// In a slow loop the low-passed vector passes through a norm of about `g` while pointing nearly
/// opposite gravity, for 10–23 s in the 1.5–3 g loops of 40–60 s a review measured (34 s in a
/// 2 g loop of 70 s). But an estimate more than 90° off (a turn the gyro missed, a stale state
/// restored) sees the same while the sensor keeps turning faster than [`FAR_SIDE_MAX_RATE`]
/// (below it, [`FAR_SIDE_RESTART_TIME`] restarts the stage): without a limit it stayed wrong
/// for as long as the sensor moved.
pub const MAX_OPPOSITE_TIME: f64 = 30.0;

/// Values derived once from [`Settings`] (VQF's "coefficients"): what the update equations use.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Coefficients<T> {
    /// Gyro white-noise power spectral density per axis, (rad/s)²/Hz: `density²` (`S` of Eq 18).
    pub gyro_psd: Vec3<T>,
    /// Nominal accelerometer variance `σ_a²`, (m/s²)².
    pub accel_variance: T,
    /// Magnetometer variance `σ_m²`, magnetometer units².
    pub mag_variance: T,
    /// Sine and cosine of the heading-innovation gate width, when that gate is on.
    pub heading_gate: Option<[T; 2]>,
    /// Sine and cosine of the declination (`[0, 1]` for none).
    pub declination: [T; 2],
    /// Cosine of the accelerometer innovation gate's `max_angle`, when that gate is on.
    pub accel_gate_cos: Option<T>,
    /// Cosine of [`crate::SteadyTurn::max_axis_change`], when steady turns are on.
    pub turn_axis_cos: Option<T>,
}

/// A [`State`] that [`Dlkf::set_state`] refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateError;

impl core::error::Error for StateError {}

impl core::fmt::Display for StateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(
            "state has a non-finite value, a covariance that is not symmetric positive definite, a vector without a direction or too short to be an estimate, or a magnetic stage the settings do not have (another model, or the stage switched off)",
        )
    }
}

/// Method A: the dual-linear Kalman filter of Zhang et al. (Sensors 2016).
///
/// ```
/// use dlkf::{Dlkf, OrientationFilter, Settings};
/// let mut f = Dlkf::<f64>::new(Settings::default()).unwrap();
/// // level and at rest, x pointing to magnetic north (FRD body, NED frame):
/// let (gyro, accel, mag) = ([0.0; 3], [0.0, 0.0, -9.81], [20.0, 0.0, 40.0]);
/// for _ in 0..100 {
///     f.update(gyro, accel, Some(mag), 0.01);
/// }
/// let e = f.estimate().unwrap();
/// assert!(e.roll().abs() < 1e-9 && e.pitch().abs() < 1e-9 && e.heading().unwrap().abs() < 1e-9);
/// ```
#[derive(Clone, Debug)]
pub struct Dlkf<T: Real> {
    settings: Settings<T>,
    coefficients: Coefficients<T>,
    state: State<T>,
}

impl<T: Real> Dlkf<T> {
    /// A filter with the given settings, not yet initialised.
    pub fn new(settings: Settings<T>) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self::uninitialised(settings))
    }

    /// A filter with validated settings and no estimate yet.
    fn uninitialised(settings: Settings<T>) -> Self {
        Self {
            coefficients: Coefficients {
                gyro_psd: settings.gyro_noise_density.map(|d| d * d),
                accel_variance: settings.accel_noise_std * settings.accel_noise_std,
                mag_variance: settings.mag_noise_std * settings.mag_noise_std,
                heading_gate: match settings.magnetic_model {
                    MagneticModel::Heading(h) => h.innovation_gate.map(|t| [t.sin(), t.cos()]),
                    MagneticModel::Vector => None,
                },
                declination: declination_sin_cos(settings.declination),
                accel_gate_cos: settings.accel_innovation_gate.map(|g| g.max_angle.cos()),
                turn_axis_cos: settings.steady_turn.map(|t| t.max_axis_change.cos()),
            },
            state: State {
                bias: settings
                    .rest_bias
                    .map(|r| BiasState::initial(&r))
                    .unwrap_or_default(),
                ..State::default()
            },
            settings,
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings<T> {
        &self.settings
    }

    /// The coefficients derived from the settings.
    pub fn coefficients(&self) -> &Coefficients<T> {
        &self.coefficients
    }

    /// The current state (for inspection, logging, or resuming later with [`Dlkf::set_state`]).
    pub fn state(&self) -> &State<T> {
        &self.state
    }

    /// Restores a state saved with [`Dlkf::state`]. Refuses (and changes nothing) when it is not
    /// [`State::is_valid`] or does not fit the settings: a magnetic stage of the other
    /// [`MagneticModel`], or one while [`Settings::magnetic_stage`] is off (as it is now: a
    /// filter built with it off takes a state with a magnetic stage after
    /// `set_magnetic_stage(true)`); a vector the filter could not recover from: a gravity vector
    /// shorter than a tenth of [`Settings::gravity`], or (with [`Settings::mag_gate`] on) a field
    /// vector shorter than a thousandth of the gate's reference magnitude (no estimate: a stage's
    /// uncertainty is capped at its vector's length, so such a vector could not be corrected,
    /// only started again at a measurement, [`Outcome::Restarted`]).
    pub fn set_state(&mut self, state: &State<T>) -> Result<(), StateError> {
        let fits = state.magnetic.is_none_or(|m| {
            self.settings.magnetic_stage
                && matches!(
                    (&m.field, &self.settings.magnetic_model),
                    (FieldState::Vector(_), MagneticModel::Vector)
                        | (FieldState::Heading { .. }, MagneticModel::Heading(_))
                )
                && (self.settings.mag_gate.is_none()
                    || m.vector().norm() >= m.reference_norm * T::lit(1e-3))
        });
        let gravity_long = state
            .gravity
            .is_none_or(|g| to_na(g.kf.vector).norm() >= self.settings.gravity * T::lit(0.1));
        if !(state.is_valid() && fits && gravity_long) {
            return Err(StateError);
        }
        self.state = *state;
        Ok(())
    }

    /// Forgets the estimate; the next accelerometer sample initialises the filter again.
    /// The gyro bias estimate is kept (it belongs to the sensor, not to the motion).
    pub fn reset(&mut self) {
        let bias = self.state.bias;
        *self = Self::uninitialised(self.settings);
        self.state.bias = bias;
    }

    /// The gyro bias estimate, rad/s per body axis, subtracted from every gyro sample: zero when
    /// bias estimation is off, unless set with [`Self::set_bias`].
    pub fn bias(&self) -> Vec3<T> {
        self.state.bias.bias
    }

    /// The one-sigma uncertainty of each bias component, rad/s.
    pub fn bias_std(&self) -> T {
        self.state.bias.variance.sqrt()
    }

    /// Sets the gyro bias (rad/s) and its one-sigma uncertainty (rad/s), e.g. restored from
    /// non-volatile memory or measured by `dlkf calib gyro`; it is subtracted from every gyro
    /// sample, also when bias estimation ([`Settings::rest_bias`]) is off, and it is not clipped
    /// to [`crate::RestBias::clip`] (which bounds only the filter's own updates, at rest and in
    /// motion: an axis set beyond it keeps its value). Refuses
    /// non-finite or negative values, and a `std` whose square (the variance kept in the state)
    /// overflows.
    pub fn set_bias(&mut self, bias: Vec3<T>, std: T) -> Result<(), StateError> {
        if !(all_finite(&bias) && (std * std).is_finite() && std >= T::zero()) {
            return Err(StateError);
        }
        self.state.bias = BiasState {
            bias,
            variance: std * std,
            ..BiasState::default()
        };
        Ok(())
    }

    /// Whether the rest detector currently reports the sensor at rest.
    pub fn at_rest(&self) -> bool {
        self.state.rest.at_rest
    }

    /// Whether the steady-turn detector ([`crate::SteadyTurn`]) reports a steady turn through
    /// at least `min_angle` at the last accelerometer sample; its axis is then used when, in
    /// addition, the bias has been measured, the tilt removed exceeds 3σ of the axis's error and
    /// the projection brings the norm nearer to `g` or to the norm at the last rest. Always
    /// `false` without [`Settings::rest_bias`].
    pub fn in_steady_turn(&self) -> bool {
        self.settings
            .steady_turn
            .is_some_and(|t| self.state.turn.is_steady(&t))
    }

    /// Whether the filter is in its start-up phase (fast convergence, gates bypassed).
    pub fn in_startup(&self) -> bool {
        self.startup_fast_time().is_some()
    }

    /// `Some(fast_time)` while in the start-up phase.
    fn startup_fast_time(&self) -> Option<T> {
        let s = self.settings.startup?;
        (self.state.gravity.is_some() && self.state.time < s.duration).then_some(s.fast_time)
    }

    #[inline(always)]
    fn magnetic_context(&self, gravity: Vector3<T>, sample_dt: T) -> Context<T> {
        Context {
            gravity,
            sample_dt,
            gyro_dt: self.state.last_dt,
            rate: to_na(self.state.last_rate).norm(),
            startup_fast_time: self.startup_fast_time(),
            growing_memory: self.settings.startup.is_some(),
            down: self
                .settings
                .uses_down()
                .then(|| crate::vector::unit(&gravity)),
        }
    }

    /// The gravity measurement: the raw `z₁`, or the low-passed one (E1) after feeding `z`
    /// (which replaces the low-pass state when `direct`).
    #[inline(always)]
    fn gravity_measurement(
        &self,
        g: &mut GravityState<T>,
        z: &Vector3<T>,
        direct: bool,
    ) -> Vector3<T> {
        let Some(tau) = self.settings.accel_lowpass_time else {
            return *z;
        };
        g.samples += T::one();
        let a = if direct {
            T::one()
        } else if self.settings.startup.is_some() {
            growing_memory_gain(lowpass_gain(g.since_sample, tau), g.samples)
        } else {
            lowpass_gain(g.since_sample, tau)
        };
        let f = to_na(g.filtered);
        let f = f + (z - f) * a;
        g.filtered = from_na(&f);
        f
    }

    /// The consistency settings, when they apply: [`crate::AccelConsistency`] decides when the
    /// low-pass stands aside, so without `accel_lowpass_time` it has no effect.
    fn consistency(&self) -> Option<&AccelConsistency<T>> {
        self.settings.accel_lowpass_time?;
        self.settings.accel_consistency.as_ref()
    }

    /// The gate on the low-passed vector's norm, when it applies (with `accel_lowpass_time`).
    fn norm_gate(&self) -> Option<&LowpassNormGate<T>> {
        self.settings.accel_lowpass_time?;
        self.settings.accel_lowpass_norm_gate.as_ref()
    }

    /// The [`LowpassNormGate`]'s state after the gravity measurement `measurement` (the
    /// low-passed vector, or the raw sample that replaced it) with the rest detector's new state
    /// `rest`: the accelerometer's norm at rest [`GravityState::rest_norm`] (m/s², from a
    /// reading within `g/2` of `g`), the deviation of `‖measurement‖` from the nearer of it and
    /// `gravity` (m/s²) low-passed with `averaging_time`, how long that has stayed beyond
    /// `max_deviation` (s), and how long `measurement` has pointed into the other hemisphere than
    /// the predicted gravity ([`GravityState::opposite_time`], s). Nothing without the gate.
    #[inline(always)]
    fn update_norm_gate(
        &self,
        g: &mut GravityState<T>,
        measurement: &Vector3<T>,
        rest: &RestState<T>,
    ) {
        let Some(gate) = self.norm_gate() else {
            return;
        };
        // a magnitude that could initialise the filter (within g/2 of g), as at rest it must be
        if let (true, Some(a)) = (rest.at_rest, rest.accel_lowpass.map(to_na)) {
            if self.settings.initialises(a.norm_squared()) {
                g.rest_norm = Some(a.norm());
            }
        }
        // the nearer reference: a miscalibrated sensor passes, and so does a good one after the
        // rest detector took a steady acceleration for rest
        let deviation = self.reference_deviation(g, measurement.norm());
        let a = lowpass_gain(g.since_sample, gate.averaging_time);
        g.lowpass_norm_deviation =
            g.lowpass_norm_deviation + (deviation - g.lowpass_norm_deviation) * a;
        g.sustained_time = if g.lowpass_norm_deviation >= gate.max_deviation {
            g.sustained_time + g.since_sample
        } else {
            T::zero()
        };
        g.opposite_time = if measurement.dot(&to_na(g.kf.vector)) < T::zero() {
            g.opposite_time + g.since_sample
        } else {
            T::zero()
        };
    }

    /// The deviation of an accelerometer norm `norm` (m/s²) from the nearer of `gravity` and the
    /// accelerometer's norm at the last rest ([`GravityState::rest_norm`]), m/s².
    #[inline(always)]
    fn reference_deviation(&self, g: &GravityState<T>, norm: T) -> T {
        let deviation = self.settings.norm_deviation(norm);
        g.rest_norm
            .map_or(deviation, |n| min(deviation, (norm - n).abs()))
    }

    /// [`crate::MotionBias`]: learns the gyro bias from the gravity stage's accepted correction
    /// from `before` to `g`'s corrected vector, unless at rest (the rest detector's new state
    /// `rest`), in the start-up phase, turning faster than `max_rate`, or with the raw gravity
    /// sample's norm `norm` (m/s²) off the reference.
    #[inline(always)]
    fn learn_bias_in_motion(
        &self,
        bias: &mut BiasState<T>,
        g: &GravityState<T>,
        norm: T,
        before: &Vector3<T>,
        rest: &RestState<T>,
    ) {
        let (Some(m), Some(r)) = (&self.settings.motion_bias, &self.settings.rest_bias) else {
            return;
        };
        let rate_squared = to_na(self.state.last_rate).norm_squared();
        if rest.at_rest || self.in_startup() || rate_squared > m.max_rate * m.max_rate {
            return;
        }
        if self.reference_deviation(g, norm) < m.max_norm_deviation {
            bias.learn_in_motion(m, r.clip, before, &to_na(g.kf.vector), g.since_sample);
        }
    }

    /// [`crate::SteadyTurn`]: the turn detector's new state after the rest detector's new state
    /// `rest`, and, in a steady turn, the gravity measurement along its axis (the low-passed
    /// gravity measurement projected on it) with its variance, unless the bias is not known well
    /// enough, the tilt removed is within 3σ of the axis's error, or the projection leaves the
    /// norm no nearer to the reference (see [`Self::reference_deviation`]) than it was.
    #[inline(always)]
    fn steady_turn(
        &self,
        g: &GravityState<T>,
        rest: &RestState<T>,
    ) -> (TurnState<T>, Option<(Vector3<T>, T)>) {
        let mut turn = self.state.turn;
        let (Some(s), Some(cos), Some(f), Some(r)) = (
            &self.settings.steady_turn,
            self.coefficients.turn_axis_cos,
            rest.accel_lowpass.map(to_na),
            &self.settings.rest_bias,
        ) else {
            return (turn, None);
        };
        let bias = &self.state.bias;
        let rate = to_na(rest.gyro_lowpass) - to_na(bias.bias);
        let tau = r.filter_time;
        let Some((axis, speed)) = turn.feed(s, cos, &f, &rate, g.since_sample, tau) else {
            return (turn, None);
        };
        // the axis's direction variance (rad²), from the rate error and the bias's variance; not
        // before the bias has been measured at rest (nor long after: its variance regrows)
        let unknown = bias.variance * T::lit(2.0) >= r.initial_std * r.initial_std;
        let axis_variance = (s.rate_error * s.rate_error + bias.variance) / (speed * speed);
        let z = -f; // the low-passed gravity measurement (z = −f)
        let (along, norm) = (axis.dot(&z), z.norm());
        // the tilt the projection removes, squared sine, must exceed 3σ of the axis's error
        let removed = T::one() - along * along / (norm * norm);
        let nearer = self.reference_deviation(g, along.abs()) < self.reference_deviation(g, norm);
        if unknown || removed < T::lit(9.0) * axis_variance || !nearer {
            return (turn, None);
        }
        let gravity = self.settings.gravity;
        let r = self.coefficients.accel_variance + gravity * gravity * axis_variance;
        (turn, Some((axis * along, r)))
    }

    /// [`crate::AccelConsistency`]'s test of the raw gravity measurement `z` against the
    /// predicted stage: updates the consistency timers and returns whether `z` is to be used
    /// directly (consistent for `min_duration`); `false` when the extension does not apply.
    #[inline(always)]
    fn use_directly(&self, g: &mut GravityState<T>, z: &Vector3<T>) -> bool {
        let Some(c) = self.consistency() else {
            return false;
        };
        let dt = g.since_sample;
        let p = &g.kf.covariance;
        let expected = self.coefficients.accel_variance * T::lit(3.0) + p[0][0] + p[1][1] + p[2][2];
        let inside = (z - to_na(g.kf.vector)).norm_squared() < c.width * c.width * expected;
        g.consistent_time = if inside {
            g.consistent_time + dt
        } else {
            T::zero()
        };
        let direct = g.consistent_time >= c.min_duration;
        g.since_consistent = if direct {
            Some(T::zero())
        } else {
            g.since_consistent.map(|t| t + dt)
        };
        direct
    }

    /// The accelerometer variance for this sample and whether it lies inside the innovation
    /// gate, or why it is skipped: the consistency norm gate and the §3 norm rule on the raw
    /// sample, the low-passed vector's norm gate ([`Self::sustained`]), then the innovation
    /// gate, which after `max_gyro_only_time` of skips lets samples through again (recovery)
    /// until one falls inside the gate. `norm`: `‖z‖` (m/s²). `direct`: see
    /// [`Self::use_directly`]. During start-up every sample is used with `accel_noise_std`.
    #[inline(always)]
    fn accel_variance(
        &self,
        g: &GravityState<T>,
        z: &Vector3<T>,
        norm: T,
        measurement: &Vector3<T>,
        direct: bool,
    ) -> Result<(T, bool), Rejection> {
        if self.in_startup() {
            return Ok((self.coefficients.accel_variance, true));
        }
        let rate_squared = self.state.last_gyro.map(|w| to_na(w).norm_squared());
        let mut r = self.settings.accel_variance(norm, rate_squared)?;
        if let (Some(c), false) = (self.consistency(), direct) {
            let gated = g.since_consistent.is_some_and(|t| t <= c.norm_gate_time);
            if gated && self.settings.norm_deviation(norm) >= c.reject_above {
                return Err(Rejection::AccelerationNorm);
            }
            r = c.lowpass_std * c.lowpass_std;
        }
        if let (Some(gate), false) = (self.norm_gate(), direct) {
            if self.sustained(gate, g, z, measurement) {
                return Err(Rejection::SustainedAcceleration);
            }
        }
        let (Some(gate), Some(cos_max)) = (
            &self.settings.accel_innovation_gate,
            self.coefficients.accel_gate_cos,
        ) else {
            return Ok((r, true));
        };
        let x = to_na(g.kf.vector);
        let inside = z.dot(&x) >= cos_max * norm * x.norm();
        if !inside && g.gyro_only_time <= gate.max_gyro_only_time {
            return Err(Rejection::AccelerationInnovation);
        }
        Ok((r, inside))
    }

    /// Whether [`LowpassNormGate`] skips the low-passed vector `measurement` for the raw gravity
    /// sample `z`: its averaged deviation is beyond `max_deviation`, or it points into the other
    /// hemisphere than the prediction, for at most [`MAX_OPPOSITE_TIME`] in a row (in a slow loop
    /// the low-passed vector passes through a norm of about `g` while pointing nearly opposite
    /// gravity, docs/extensions.md §1b); except
    /// for a raw sample on the far side with a quiet gyro (the low-pass shrinks across a turn the
    /// gyro missed, and the stage must restart, §6: hence the raw sample, not the low-passed one)
    /// and, before a rest norm is known, after `max_skip_time` of a deviation beyond
    /// `max_deviation`.
    #[inline(always)]
    fn sustained(
        &self,
        gate: &LowpassNormGate<T>,
        g: &GravityState<T>,
        z: &Vector3<T>,
        measurement: &Vector3<T>,
    ) -> bool {
        let x = to_na(g.kf.vector);
        let recovering = g.rest_norm.is_none() && g.sustained_time > gate.max_skip_time;
        let opposite =
            measurement.dot(&x) < T::zero() && g.opposite_time <= T::lit(MAX_OPPOSITE_TIME);
        (g.lowpass_norm_deviation >= gate.max_deviation || opposite)
            && !recovering
            && !self.on_far_side(z, &x)
    }

    /// How the gravity stage starts at the raw gravity sample `z`: with the start-up's
    /// `gravity_std` when start-up is on, [`Settings::initial_gravity_std`] otherwise; at
    /// initialisation, and again after a turn the gyro did not report.
    fn gravity_restart(&self, z: &Vector3<T>) -> Restart<T> {
        let s = &self.settings;
        let std = s.startup.map_or(s.initial_gravity_std, |s| s.gravity_std);
        Restart {
            at: *z,
            overdue: false,
            length: s.gravity,
            variance: std * std,
        }
    }

    /// [`GravityState::far_side_time`] after the accepted gravity measurement `z` against the
    /// predicted vector `x`: grown by the sample's time step while `z` points into the other
    /// hemisphere, with a magnitude that could initialise the filter, and the gyro reports less
    /// than [`FAR_SIDE_MAX_RATE`] (a gyro that tracks a turn, as in a loop or on a turning
    /// arm, can see the specific force on the far side for seconds); zero otherwise.
    #[inline(always)]
    fn far_side_time(&self, g: &GravityState<T>, z: &Vector3<T>, x: &Vector3<T>) -> T {
        if self.on_far_side(z, x) {
            g.far_side_time + g.since_sample
        } else {
            T::zero()
        }
    }

    /// Whether the gravity measurement `z` points into the other hemisphere than the predicted
    /// `x`, with a magnitude that could initialise the filter, while the gyro reports less than
    /// [`FAR_SIDE_MAX_RATE`]: a turn the gyro did not report, if it lasts.
    #[inline(always)]
    fn on_far_side(&self, z: &Vector3<T>, x: &Vector3<T>) -> bool {
        let max_rate = T::lit(FAR_SIDE_MAX_RATE);
        let quiet = to_na(self.state.last_rate).norm_squared() < max_rate * max_rate;
        z.dot(x) < T::zero() && quiet && self.settings.initialises(z.norm_squared())
    }

    /// At a gap ([`Settings::max_time_step`]): the estimate is dropped, so that the next
    /// measurements initialise it, and the rest detector's time at rest and the steady turn's
    /// angle start again (nobody saw the sensor rest or turn steadily across the gap).
    #[inline(always)]
    fn drop_at_gap(&mut self) -> Report<T> {
        let s = &mut self.state;
        (s.gravity, s.magnetic) = (None, None);
        (s.rest.steady_time, s.rest.at_rest) = (T::zero(), false);
        s.turn.angle = T::zero(); // nor turn steadily
        Report::rejected(Rejection::TimeGap)
    }

    fn init_gravity(&mut self, z: &Vector3<T>, accel: &Vector3<T>) -> Report<T> {
        if !self.settings.initialises(z.norm_squared()) {
            return Report::rejected(Rejection::AccelerationNorm);
        }
        self.state.gravity = Some(GravityState {
            kf: VectorKf::new(*z, self.gravity_restart(z).variance).state(),
            filtered: from_na(z),
            samples: T::one(),
            gyro_only_time: T::zero(),
            consistent_time: T::zero(),
            since_consistent: None,
            since_sample: T::zero(),
            far_side_time: T::zero(),
            lowpass_norm_deviation: T::zero(),
            sustained_time: T::zero(),
            opposite_time: T::zero(),
            rest_norm: None,
        });
        self.state.time = T::zero();
        if self.settings.rest_bias.is_some() {
            self.state.rest.accel_lowpass = Some(from_na(accel));
        }
        Report::outcome(Outcome::Initialised)
    }

    /// Rest detection and the bias update at rest (gyro and accelerometer only), `dt` after the
    /// previous accelerometer sample: the new rest detector and bias states.
    #[inline(always)]
    fn rest_and_bias(&self, accel: &Vector3<T>, dt: T) -> (RestState<T>, BiasState<T>) {
        let (mut rest, mut bias) = (self.state.rest, self.state.bias);
        if let (Some(s), Some(gyro)) = (self.settings.rest_bias, self.state.last_gyro) {
            let gyro = to_na(gyro);
            if rest.feed_accel(&s, accel, &gyro, dt) {
                bias.update_at_rest(&s, &gyro, dt);
            } else {
                bias.candidate_time = T::zero();
            }
        }
        (rest, bias)
    }
}

/// The report of a measurement that a gate rejected, with the innovation it would have had.
fn gated<T: Real>(reason: Rejection, z: &Vector3<T>, x: &Vector3<T>) -> Report<T> {
    Report {
        outcome: Outcome::Rejected(reason),
        innovation: Some(from_na(&(z - x))),
    }
}

/// The report of a measurement used with `outcome` (accepted or restarted), with its innovation.
fn used<T: Real>(outcome: Outcome, z: &Vector3<T>, x: &Vector3<T>) -> Report<T> {
    Report {
        outcome,
        innovation: Some(from_na(&(z - x))),
    }
}

impl<T: Real> OrientationFilter<T> for Dlkf<T> {
    #[inline(always)]
    fn update_gyro(&mut self, gyro: Vec3<T>, dt: T) -> Report<T> {
        // a gap: the reading cannot tell how the sensor turned (`Rejection::TimeGap`); the gyro
        // low-pass of the rest detector (its gain `dt/τ` is 1) and the bias's time update take
        // the step below, unless the reading is a glitch, which is used for nothing
        let gap = self.settings.max_time_step.is_some_and(|max| dt > max);
        let raw = match checked_gyro(&gyro, dt, self.settings.gyro_max_rate) {
            Ok(w) => w,
            Err(Rejection::GyroRange) if gap => return self.drop_at_gap(),
            Err(r) => return Report::rejected(r),
        };
        let measured = match (self.settings.gyro_sample, self.state.last_gyro) {
            (GyroSample::MeanOfLastTwo, Some(prev)) => (to_na(prev) + raw) * T::lit(0.5),
            _ => raw,
        };
        let omega = measured - to_na(self.state.bias.bias);
        let phi: Matrix3<T> = transition(&omega, dt);
        let q_scale = self.settings.q_scale(dt);
        let psd = to_na(self.coefficients.gyro_psd);
        let lowpass = self.settings.accel_lowpass_time.is_some();
        let gravity = match self
            .state
            .gravity
            .as_ref()
            .filter(|_| !gap)
            .map(|g| predict_gravity(g, &phi, &psd, q_scale, lowpass))
        {
            Some(None) => return Report::rejected(Rejection::Numerical),
            g => g.flatten(),
        };
        let magnetic = match (&self.state.magnetic, &gravity) {
            (Some(m), Some(g)) => {
                match m.predicted(&self.settings, &phi, &psd, q_scale, dt, &to_na(g.kf.vector)) {
                    None => return Report::rejected(Rejection::Numerical),
                    some => some,
                }
            }
            _ => None,
        };
        let s = &mut self.state;
        s.last_gyro = Some(gyro);
        s.last_rate = from_na(&omega);
        s.last_dt = dt;
        if let Some(r) = self.settings.rest_bias {
            s.rest.feed_gyro(&r, &raw, dt);
            s.bias.predict(&r, dt);
        }
        let (Some(g), Some(p)) = (&mut s.gravity, gravity) else {
            if gap {
                return self.drop_at_gap();
            }
            return Report::rejected(Rejection::NotInitialised);
        };
        (g.kf, g.filtered) = (p.kf, p.filtered);
        g.gyro_only_time += dt;
        g.since_sample += dt;
        if let (Some(m), Some(predicted)) = (&mut s.magnetic, magnetic) {
            m.set_predicted(predicted, dt);
        }
        s.time += dt;
        Report::outcome(Outcome::Accepted)
    }

    #[inline(always)]
    fn update_accel(&mut self, accel: Vec3<T>) -> Report<T> {
        let f = match checked_vector(&accel) {
            Ok(f) => f,
            Err(r) => return Report::rejected(r),
        };
        let z = -f; // z₁ = −f: the gravity vector (method-notes §1.3)
        let Some(mut g) = self.state.gravity else {
            return self.init_gravity(&z, &f);
        };
        if let Err(reason) = self.settings.plausible_accel(z.norm_squared()) {
            return Report::rejected(reason);
        }
        let (rest, mut bias) = self.rest_and_bias(&f, g.since_sample);
        let (turn, along_axis) = self.steady_turn(&g, &rest);
        let direct = self.use_directly(&mut g, &z);
        let measurement = self.gravity_measurement(&mut g, &z, direct);
        self.update_norm_gate(&mut g, &measurement, &rest);
        let measurement = along_axis.map_or(measurement, |(m, _)| m);
        let before = to_na(g.kf.vector);
        let rest_finite =
            self.settings.rest_bias.is_none() || rest.is_finite() && all_finite(&bias.bias);
        let norm = z.norm();
        let variance = match along_axis {
            Some((_, r)) => Ok((r, true)),
            None => self.accel_variance(&g, &z, norm, &measurement, direct),
        };
        let report = match variance {
            Err(reason) => {
                g.far_side_time = T::zero(); // "in a row": a skipped sample breaks the run
                gated(reason, &measurement, &before)
            }
            Ok((r, inside)) => {
                let mut kf = VectorKf::from_state(&g.kf);
                if kf.correct(&measurement, r) {
                    g.far_side_time = self.far_side_time(&g, &measurement, &before);
                    let restart = Restart {
                        overdue: g.far_side_time >= T::lit(FAR_SIDE_RESTART_TIME),
                        ..self.gravity_restart(&z)
                    };
                    let outcome = restart.apply(&mut kf);
                    g.kf = kf.state();
                    if outcome == Outcome::Accepted && inside {
                        self.learn_bias_in_motion(&mut bias, &g, norm, &before, &rest);
                    }
                    if outcome == Outcome::Restarted {
                        g.filtered = from_na(&z); // a low-pass across the turn means nothing
                        (g.lowpass_norm_deviation, g.sustained_time) = (T::zero(), T::zero());
                        g.opposite_time = T::zero();
                        g.far_side_time = T::zero();
                        // the field estimate, propagated by the same gyro, is as wrong: the
                        // next magnetometer sample initialises the magnetic stage again. Now,
                        // unless the check below will reject the sample (the low-pass is the
                        // finite sample, and with no magnetic stage nothing is coupled)
                        if rest_finite {
                            self.state.magnetic = None;
                        }
                    }
                    if inside || outcome == Outcome::Restarted {
                        g.gyro_only_time = T::zero();
                    }
                    used(outcome, &measurement, &before)
                } else {
                    gated(Rejection::Numerical, &measurement, &before)
                }
            }
        };
        let coupled = self
            .state
            .magnetic
            .as_ref()
            .and_then(|m| m.tilt_coupled(&before, &to_na(g.kf.vector)));
        // the Kalman update checks its own result; the rest is checked here, before anything is
        // stored (finite inputs can still overflow)
        let finite =
            all_finite(&g.filtered) && rest_finite && coupled.is_none_or(|field| field.is_finite());
        if !finite {
            return gated(Rejection::Numerical, &measurement, &before);
        }
        g.since_sample = T::zero();
        let s = &mut self.state;
        s.gravity = Some(g);
        if self.settings.rest_bias.is_some() {
            (s.rest, s.bias, s.turn) = (rest, bias, turn);
        }
        if let (Some(m), Some(field)) = (&mut s.magnetic, coupled) {
            m.field = field;
        }
        report
    }

    #[inline(always)]
    fn update_mag(&mut self, mag: Vec3<T>) -> Report<T> {
        if !self.settings.magnetic_stage {
            return Report::rejected(Rejection::StageDisabled);
        }
        let m = match checked_vector(&mag) {
            Ok(m) => m,
            Err(r) => return Report::rejected(r),
        };
        let Some(gravity) = &self.state.gravity else {
            return Report::rejected(Rejection::NotInitialised);
        };
        let since_sample = self
            .state
            .magnetic
            .as_ref()
            .map_or(T::zero(), |m| m.since_sample);
        let ctx = self.magnetic_context(to_na(gravity.kf.vector), since_sample);
        let (settings, coefficients) = (&self.settings, &self.coefficients);
        let Some(stage) = &mut self.state.magnetic else {
            self.state.magnetic = Some(MagneticState::new(settings, &m, &ctx.down()));
            return Report::outcome(Outcome::Initialised);
        };
        let glitch = settings
            .mag_gate
            .as_ref()
            .is_some_and(|g| stage.is_glitch(g, &m));
        let repeated = stage.last_sample == mag;
        stage.last_sample = mag;
        if glitch {
            return Report::rejected(Rejection::MagneticRange);
        }
        let x = stage.vector();
        if repeated && settings.skip_repeated_mag {
            return gated(Rejection::RepeatedSample, &m, &x);
        }
        // each step below checks what it computes before storing it, so the stage stays finite
        let mut verdict = match &settings.mag_gate {
            Some(g) => stage.gate(g, &m, &ctx),
            None => Ok(()),
        };
        let gate_fed = settings.mag_gate.is_some() && verdict != Err(Rejection::Numerical);
        if let (Ok(()), MagneticModel::Heading(h), Some(gate)) =
            (verdict, &settings.magnetic_model, coefficients.heading_gate)
        {
            verdict = stage.heading_gate(gate, h.max_gyro_only_time, &ctx);
        }
        let result = verdict.and_then(|()| stage.correct(settings, &m, &ctx));
        if gate_fed || result != Err(Rejection::Numerical) {
            stage.since_sample = T::zero(); // this sample's time step has been taken in
        }
        match result {
            Ok(outcome) => used(outcome, &m, &x),
            Err(reason) => gated(reason, &m, &x),
        }
    }

    #[inline(always)]
    fn estimate(&self) -> Option<Estimate<T>> {
        let g = self.state.gravity.as_ref()?;
        let gv = to_na(g.kf.vector);
        let field = self.state.magnetic.map(|m| m.uncertainty());
        let s = &self.settings;
        Some(Estimate::new(
            s.frame,
            self.coefficients.declination,
            (gv, cov_to_na(&g.kf.covariance)),
            field,
        ))
    }

    fn set_magnetic_stage(&mut self, enabled: bool) {
        self.settings.magnetic_stage = enabled;
        if !enabled {
            self.state.magnetic = None;
        }
    }
}

/// The gravity stage's time update (what [`predict_gravity`] changes).
struct PredictedGravity<T> {
    /// The propagated Kalman filter.
    kf: StageState<T>,
    /// The propagated accelerometer low-pass, body axes, m/s².
    filtered: Vec3<T>,
}

/// The gravity stage's time update: the Kalman filter (Eq 10) and the rotation of the
/// accelerometer low-pass into the new body frame. `None` when not finite.
#[inline(always)]
fn predict_gravity<T: Real>(
    g: &GravityState<T>,
    phi: &Matrix3<T>,
    psd: &Vector3<T>,
    q_scale: T,
    lowpass: bool,
) -> Option<PredictedGravity<T>> {
    let kf = VectorKf::from_state(&g.kf)
        .predicted(phi, psd, q_scale)?
        .state();
    let filtered = if lowpass {
        from_na(&product(phi, &to_na(g.filtered)))
    } else {
        g.filtered
    };
    all_finite(&filtered).then_some(PredictedGravity { kf, filtered })
}
