//! What changes from sample to sample: the inspectable, restorable [`State`] of [`crate::Dlkf`].

use crate::stage::StageState;
use crate::{Real, Vec3};

/// The complete state of Method A. Everything the filter remembers is here, so a copy taken with
/// [`crate::Dlkf::state`] can be logged, inspected, saved and restored with
/// [`crate::Dlkf::set_state`] to resume exactly.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(deserialize = "T: serde::Deserialize<'de> + Default"))
)]
pub struct State<T> {
    /// The gravity stage; `None` until the first valid accelerometer sample.
    pub gravity: Option<GravityState<T>>,
    /// The magnetic stage; `None` until initialised, and while switched off.
    pub magnetic: Option<MagneticState<T>>,
    /// The gyro bias estimate (zero and unused when bias estimation is off).
    pub bias: BiasState<T>,
    /// The rest detector.
    pub rest: RestState<T>,
    /// The steady-turn detector ([`crate::SteadyTurn`]); all zero when absent from a serialised
    /// state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub turn: TurnState<T>,
    /// Time since initialisation (sum of the accepted gyro time steps), s. The filter uses it
    /// only to end the start-up phase ([`crate::Startup::duration`]). In `f32` the sum stops
    /// growing once a time step is less than half its rounding step, from about `dt·2²⁴` on
    /// (4.7 h at 1 kHz, 47 h at 100 Hz): keep a clock of your own for long runs.
    pub time: T,
    /// The last accepted gyro sample as given (bias included), rad/s.
    pub last_gyro: Option<Vec3<T>>,
    /// The bias-corrected rate of the last gyro update, rad/s (what drove `Φ`).
    pub last_rate: Vec3<T>,
    /// The time step of the last gyro update, s.
    pub last_dt: T,
}

/// The gravity stage: `x₁ = g^b` (m/s², body axes, pointing down) and its covariance, plus the
/// accelerometer low-pass.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GravityState<T> {
    /// The Kalman filter's vector and covariance (m/s², (m/s²)²).
    pub kf: StageState<T>,
    /// The low-passed gravity measurement `a_f` in body axes, m/s² (the first measurement when
    /// the low-pass is off).
    pub filtered: Vec3<T>,
    /// Number of accelerometer samples the low-pass has seen (for the growing-memory gain).
    pub samples: T,
    /// Time since the last accelerometer update that was inside the innovation gate (or since
    /// the last update, without that gate), s.
    pub gyro_only_time: T,
    /// How long the accelerometer samples have been consistent with the prediction
    /// ([`crate::AccelConsistency`]), s.
    pub consistent_time: T,
    /// Time since the last sample used directly by [`crate::AccelConsistency`], s; `None` before
    /// the first one.
    pub since_consistent: Option<T>,
    /// Time since the previous accelerometer sample (the sum of the gyro steps since then), s:
    /// the time step of the accelerometer's low-pass and timers, so that they keep their time
    /// constants when the accelerometer is slower than the gyro.
    pub since_sample: T,
    /// How long the accepted gravity measurements have pointed into the other hemisphere than
    /// the predicted gravity, in a row (more than 90° from it, of a magnitude that could
    /// initialise the filter, with the gyro below [`crate::FAR_SIDE_MAX_RATE`]), s; at [`crate::FAR_SIDE_RESTART_TIME`] the stage starts again. Zero when absent
    /// from a serialised state (one saved before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub far_side_time: T,
    /// The low-passed vector's norm deviation `| ‖a_f‖ − g_ref |` (`g_ref`: the nearer of
    /// `gravity` and [`Self::rest_norm`]), averaged over [`crate::LowpassNormGate`]'s `averaging_time`, m/s² (zero
    /// without that gate). Zero when absent from a serialised state (one saved before it existed).
    #[cfg_attr(feature = "serde", serde(default))]
    pub lowpass_norm_deviation: T,
    /// How long [`Self::lowpass_norm_deviation`] has stayed at the gate's `max_deviation` or
    /// beyond, s. Zero when absent from a serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub sustained_time: T,
    /// How long the low-passed vector has pointed into the other hemisphere than the predicted
    /// gravity, in a row, s (with [`crate::LowpassNormGate`]; see [`crate::MAX_OPPOSITE_TIME`]).
    /// Zero when absent from a serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub opposite_time: T,
    /// The accelerometer's magnitude the last time the rest detector reported rest (its
    /// low-passed reading, if within `g/2` of `g`), m/s², with [`crate::LowpassNormGate`]: the reference of its norm
    /// test, so that an accelerometer whose norm is off is measured against itself. `None`
    /// before the first rest, without `rest_bias`, and when absent from a serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub rest_norm: Option<T>,
}

/// The field estimate of the magnetic stage, by model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum FieldState<T> {
    /// [`crate::MagneticModel::Vector`]: the 3-state filter on `m^b`.
    Vector(StageState<T>),
    /// [`crate::MagneticModel::Heading`]: the carried field vector (magnetometer units, body
    /// axes) and the variance of its heading, rad².
    Heading {
        /// Field vector in body axes.
        vector: Vec3<T>,
        /// Heading error variance, rad².
        heading_variance: T,
    },
}

/// The magnetic stage: the field estimate and the gate's memory.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MagneticState<T> {
    /// The field estimate.
    pub field: FieldState<T>,
    /// The low-passed field the gate tests (body axes, magnetometer units); without a low-pass
    /// ([`crate::MagGate::filter_time`] `None`), the last sample the gate saw.
    pub filtered: Vec3<T>,
    /// The gate's reference magnitude `‖h‖`, magnetometer units.
    pub reference_norm: T,
    /// The gate's reference dip angle, rad.
    pub reference_dip: T,
    /// Number of magnetometer samples the gate accepted (for the growing-memory gain).
    pub accepted: T,
    /// Number of magnetometer samples seen by the gate.
    pub samples: T,
    /// A possible new steady field (see [`crate::MagGate::new_field_time`]).
    pub candidate: FieldCandidate<T>,
    /// Time during which the heading-innovation gate has rejected every sample, s.
    pub heading_rejected_time: T,
    /// The previous magnetometer sample (for skipping repeated samples).
    pub last_sample: Vec3<T>,
    /// Time since the previous magnetometer sample (the sum of the gyro steps since then), s:
    /// the time step of the gate's low-passes and timers, so that they keep their time constants
    /// when the magnetometer is slower than the gyro.
    pub since_sample: T,
    /// How many samples in a row have been outside the glitch limits
    /// ([`crate::MagGate::glitch_ratio`]), 0 after any other sample.
    pub outside_glitch_limits: T,
}

/// The field that might become the new reference: the steady field of the samples the gate
/// has been rejecting.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FieldCandidate<T> {
    /// Low-passed magnitude of the rejected samples, magnetometer units.
    pub norm: T,
    /// Low-passed dip of the rejected samples, rad.
    pub dip: T,
    /// How long the rejected samples have agreed with the candidate, s.
    pub steady_time: T,
}

/// The gyro bias estimate, rad/s, with an isotropic variance (rad/s)².
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BiasState<T> {
    /// Estimated gyro bias per body axis, rad/s (subtracted from every gyro sample).
    pub bias: Vec3<T>,
    /// Variance of each bias component, (rad/s)².
    pub variance: T,
    /// A possible new bias: the mean of the samples at rest that the bias filter's gate has
    /// rejected in a row while they agreed with each other, rad/s (see
    /// [`crate::BIAS_REOPEN_TIME`]). Zero when absent from a serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub candidate: Vec3<T>,
    /// How long those samples have agreed with [`Self::candidate`], s. Zero when absent from a
    /// serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub candidate_time: T,
    /// How far the bias estimation in motion ([`crate::MotionBias`]) has moved [`Self::bias`]
    /// since the last sample at rest, rad/s per body axis: at the next rest the variance is
    /// widened to at least its squared length (up to the initial one), so that the rest filter's
    /// gate lets the true bias in at once if motion taught a wrong one. Zero when absent from a
    /// serialised state.
    #[cfg_attr(feature = "serde", serde(default))]
    pub moved_in_motion: Vec3<T>,
}

/// The rest detector's memory.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RestState<T> {
    /// Low-passed gyro sample (bias included), rad/s.
    pub gyro_lowpass: Vec3<T>,
    /// Low-passed accelerometer sample, m/s²; `None` before the first one.
    pub accel_lowpass: Option<Vec3<T>>,
    /// How long the sensor has been steady, s.
    pub steady_time: T,
    /// Whether the sensor is currently at rest.
    pub at_rest: bool,
}

/// The steady-turn detector's memory ([`crate::SteadyTurn`]): where the body-frame low-passes of
/// the rest detector stood when the current steady turn began, and how far the sensor has turned
/// since.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TurnState<T> {
    /// The low-passed accelerometer sample when the turn began, m/s², body axes.
    pub start_accel: Vec3<T>,
    /// The low-passed bias-corrected angular rate when the turn began, rad/s, body axes.
    pub start_rate: Vec3<T>,
    /// The angle turned through since, rad, counted up to [`crate::SteadyTurn::min_angle`]
    /// (0: not in a steady turn; also after a gap).
    pub angle: T,
}

fn finite<T: Real>(v: &[T]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn non_negative<T: Real>(v: &[T]) -> bool {
    v.iter().all(|x| *x >= T::zero())
}

impl<T: Real> GravityState<T> {
    /// `true` when every number is finite (a cheap check; [`State::is_valid`] also checks the
    /// covariance).
    pub fn is_finite(&self) -> bool {
        let p = &self.kf.covariance;
        finite(&self.kf.vector)
            && finite(&p[0])
            && finite(&p[1])
            && finite(&p[2])
            && finite(&self.filtered)
            && finite(&[
                self.samples,
                self.gyro_only_time,
                self.consistent_time,
                self.since_sample,
                self.far_side_time,
                self.lowpass_norm_deviation,
                self.sustained_time,
                self.opposite_time,
            ])
            && self.since_consistent.is_none_or(|t| t.is_finite())
            && self.rest_norm.is_none_or(|n| n.is_finite())
    }
}

impl<T: Real> FieldState<T> {
    /// `true` when every number is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Self::Vector(s) => {
                let p = &s.covariance;
                finite(&s.vector) && finite(&p[0]) && finite(&p[1]) && finite(&p[2])
            }
            Self::Heading {
                vector,
                heading_variance,
            } => finite(vector) && heading_variance.is_finite(),
        }
    }
}

impl<T: Real> MagneticState<T> {
    /// `true` when every number is finite (a cheap check; [`State::is_valid`] also checks the
    /// covariance).
    pub fn is_finite(&self) -> bool {
        let c = &self.candidate;
        self.field.is_finite()
            && finite(&self.filtered)
            && finite(&self.last_sample)
            && finite(&[
                self.reference_norm,
                self.reference_dip,
                self.accepted,
                self.samples,
                self.heading_rejected_time,
                self.since_sample,
                self.outside_glitch_limits,
            ])
            && finite(&[c.norm, c.dip, c.steady_time])
    }
}

impl<T: Real> RestState<T> {
    /// `true` when every number is finite.
    pub fn is_finite(&self) -> bool {
        finite(&self.gyro_lowpass)
            && self.accel_lowpass.is_none_or(|a| finite(&a))
            && self.steady_time.is_finite()
    }
}

impl<T: Real> TurnState<T> {
    /// `true` when every number is finite.
    pub fn is_finite(&self) -> bool {
        finite(&self.start_accel) && finite(&self.start_rate) && self.angle.is_finite()
    }
}

impl<T: Real> State<T> {
    /// `true` when every number in the state is finite, every time and count is ≥ 0, every
    /// covariance is symmetric positive definite with room for the time update (sixteen times its
    /// largest entry finite), every stage's vector has a direction (a squared length neither zero
    /// nor overflowing; the heading model's field vector: a square that is not zero, but may
    /// overflow), the heading
    /// variance is not negative,
    /// the magnetometer gate's reference magnitude is positive, its dip angles lie within ±π/2,
    /// and a magnetic stage comes with a gravity stage.
    pub fn is_valid(&self) -> bool {
        let gravity_ok = self
            .gravity
            .is_none_or(|g| g.is_finite() && crate::stage::valid_stage_state(&g.kf));
        // within rounding: the gate's low-passes of dips may end one step beyond ±π/2
        let eps = T::default_epsilon();
        let dip_ok = |d: T| d.abs() <= T::frac_pi_2() * (T::one() + T::lit(4.0) * eps);
        let magnetic_ok = self.magnetic.is_none_or(|m| {
            m.is_finite()
                && self.gravity.is_some()
                && m.reference_norm > T::zero()
                && dip_ok(m.reference_dip)
                && dip_ok(m.candidate.dip)
                && match m.field {
                    FieldState::Vector(s) => crate::stage::valid_stage_state(&s),
                    FieldState::Heading {
                        vector,
                        heading_variance,
                    } => {
                        // a square that is not zero (1e-170 underflows to zero: the heading
                        // never came back) but may overflow: the filter's heading updates can
                        // lengthen a huge field (1e154 in f64) beyond that
                        crate::vector::to_na(vector).norm_squared() > T::zero()
                            && heading_variance >= T::zero()
                    }
                }
        });
        let bias_ok = finite(&self.bias.bias)
            && finite(&self.bias.candidate)
            && finite(&self.bias.moved_in_motion)
            && self.bias.variance.is_finite()
            && self.bias.variance >= T::zero()
            && self.bias.candidate_time.is_finite()
            && self.bias.candidate_time >= T::zero();
        let clock_ok = finite(&[self.time, self.last_dt])
            && finite(&self.last_rate)
            && self.last_gyro.is_none_or(|g| finite(&g));
        gravity_ok
            && magnetic_ok
            && bias_ok
            && self.rest.is_finite()
            && self.turn.is_finite()
            && clock_ok
            && self.counts_ok()
    }

    /// `true` when every time and count (the steady turn's angle included) is ≥ 0 (a negative one
    /// would turn a low-pass gain negative)
    /// and the low-pass norm gate's rest norm, if any, is positive.
    fn counts_ok(&self) -> bool {
        let gravity = self.gravity.is_none_or(|g| {
            non_negative(&[
                g.samples,
                g.gyro_only_time,
                g.consistent_time,
                g.since_consistent.unwrap_or(T::zero()),
                g.since_sample,
                g.far_side_time,
                g.lowpass_norm_deviation,
                g.sustained_time,
                g.opposite_time,
            ]) && g.rest_norm.is_none_or(|n| n > T::zero())
        });
        let magnetic = self.magnetic.is_none_or(|m| {
            non_negative(&[
                m.accepted,
                m.samples,
                m.candidate.steady_time,
                m.heading_rejected_time,
                m.since_sample,
                m.outside_glitch_limits,
            ])
        });
        let clock = [
            self.time,
            self.last_dt,
            self.rest.steady_time,
            self.turn.angle,
        ];
        gravity && magnetic && non_negative(&clock)
    }
}
