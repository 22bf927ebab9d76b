//! Diagnostics returned by every update: whether a measurement was used and, if not, why.

use crate::Vec3;

/// Why an input was not used. An input rejected for what it is (`NonFinite`, `ZeroNorm`,
/// `InvalidDt`, `GyroRange`, `NotInitialised`, `StageDisabled`, `AccelerationRange`,
/// `MagneticRange`) leaves the whole state unchanged, except that a magnetometer glitch
/// (`MagneticRange`) is remembered as the previous sample and counted in a run of glitches,
/// and a gyro sample before initialisation (`NotInitialised`) is still remembered: as the
/// previous rate of [`crate::GyroSample::MeanOfLastTwo`] and by the rest detector and the
/// bias's time update, which run before the first accelerometer sample. A gyro sample after a
/// gap (`TimeGap`, rejected for its time step) drops the estimate. A measurement rejected by a
/// gate or by a numerical failure of its Kalman update leaves the estimate (vector and
/// covariance) unchanged, but the sample still feeds what observes the sensor: the
/// accelerometer low-pass, the rest detector and the bias update at rest, the magnetometer
/// gate's low-pass, timers and learned reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Rejection {
    /// A component is NaN or infinite, or the vector is so long that its squared length
    /// overflows (beyond about 1e154 in `f64`, 1e19 in `f32`: no sensor reading).
    NonFinite,
    /// The vector has zero length (or a squared length below the smallest normal float), so it
    /// carries no direction.
    ZeroNorm,
    /// The time step is zero, negative or not finite.
    InvalidDt,
    /// The gyro's rate is above [`crate::Settings::gyro_max_rate`]: a glitch. Its time step is
    /// not taken, and the whole state is unchanged.
    GyroRange,
    /// The time step is longer than [`crate::Settings::max_time_step`]: a gap in the data,
    /// across which the gyro reading cannot tell how the sensor turned. Unlike the other
    /// rejections of an input for what it is, it changes the state: the estimate is dropped
    /// (both stages: the next accelerometer sample initialises the filter,
    /// [`crate::Outcome::Initialised`], the next magnetometer sample the heading) and the rest
    /// detector's time at rest starts again, while its gyro low-pass and the bias's time update
    /// take the step as usual (the bias estimate is kept, its variance grown over the gap) and
    /// the reading is remembered as the last gyro sample; a reading above
    /// [`crate::Settings::gyro_max_rate`] after a gap drops the estimate too and is used for
    /// nothing else. Also before initialisation, where there is no estimate to drop.
    TimeGap,
    /// The stage this input feeds has not been initialised yet (the magnetic stage waits for the
    /// gravity stage's first accelerometer sample).
    NotInitialised,
    /// The accelerometer's norm deviation `| ‖a‖ − g |` is at or beyond `reject_above`
    /// (linear acceleration), or, for a sample that would initialise the filter, beyond `g/2`
    /// (nothing is changed then).
    AccelerationNorm,
    /// The accelerometer's magnitude is above [`crate::Settings::accel_max_g`]: a glitch.
    /// Unlike the other gates' rejections, it feeds nothing and leaves the whole state unchanged.
    AccelerationRange,
    /// The angular rate exceeds the accelerometer adaptation's `max_rate`.
    AccelerationRate,
    /// Eq 14: `| ‖m‖ − ‖h‖ | ≥ ξ_m` (magnetic disturbance).
    MagneticNorm,
    /// The magnetometer's magnitude is more than [`crate::MagGate::glitch_ratio`] times the
    /// reference's and the gate low-pass's, or less than the low-pass's divided by it (with
    /// `filter_time`), in a run of such samples shorter than 1 s: a glitch, which changes
    /// nothing but the remembered previous sample and the run's count (a run that lasts is the
    /// field).
    MagneticRange,
    /// The measured dip angle differs from the reference by the gate width or more.
    MagneticDip,
    /// The heading of the (low-passed) field disagrees with the gyro-propagated heading by more
    /// than the heading gate.
    HeadingInnovation,
    /// The angle between the measured and the predicted gravity exceeds the innovation gate.
    AccelerationInnovation,
    /// The low-passed accelerometer vector's norm has stayed [`crate::LowpassNormGate`]'s
    /// `max_deviation` or more from `g`, or the vector points more than 90° from the predicted
    /// gravity (for at most [`crate::MAX_OPPOSITE_TIME`] in a row): a sustained acceleration (a
    /// turn, a loop) that the low-pass could not average out. Not for a raw sample on the far
    /// side with a quiet gyro (a turn the gyro missed). The sample still fed the low-pass and the
    /// timers.
    SustainedAcceleration,
    /// The magnetometer sample is bit-identical to the previous one (a held value, not a new
    /// measurement).
    RepeatedSample,
    /// The magnetic stage is switched off.
    StageDisabled,
    /// The update would overflow or the innovation covariance could not be inverted (e.g. an
    /// absurd but finite rate or time step such as 1e150 rad/s); never expected with real data.
    Numerical,
}

impl core::error::Error for Rejection {}

impl core::fmt::Display for Rejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "non-finite input, or one whose square overflows",
            Self::ZeroNorm => "zero-norm vector",
            Self::InvalidDt => "time step not finite and positive",
            Self::GyroRange => "angular rate above the plausible range",
            Self::TimeGap => {
                "time step longer than max_time_step (a gap): the estimate starts again"
            }
            Self::NotInitialised => "stage not initialised",
            Self::AccelerationNorm => "accelerometer norm far from gravity",
            Self::AccelerationRange => "accelerometer magnitude above the plausible range",
            Self::AccelerationRate => "angular rate above the accelerometer limit",
            Self::MagneticNorm => "magnetometer norm far from the reference field",
            Self::MagneticRange => "magnetometer magnitude above the plausible range",
            Self::MagneticDip => "magnetometer dip angle far from the reference",
            Self::HeadingInnovation => "magnetometer heading far from the gyro-propagated heading",
            Self::AccelerationInnovation => {
                "accelerometer direction far from the predicted gravity"
            }
            Self::SustainedAcceleration => {
                "low-passed accelerometer away from gravity (sustained acceleration)"
            }
            Self::RepeatedSample => "magnetometer sample repeats the previous one",
            Self::StageDisabled => "magnetic stage switched off",
            Self::Numerical => "update would overflow or innovation covariance not invertible",
        })
    }
}

/// What happened to one input (more outcomes may come: match with a wildcard arm).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Outcome {
    /// The input was used (propagation, or a measurement update).
    Accepted,
    /// The input initialised its stage (its state is set to the measurement).
    Initialised,
    /// The stage was set to the measurement again, as at initialisation, because the gyro
    /// cannot have reported a turn (it was off, lost or saturated): the update would have left
    /// less than half of the stage's vector (a measurement more than about 120° away), or the
    /// gravity measurements have pointed more than 90° from the prediction for
    /// [`crate::FAR_SIDE_RESTART_TIME`] while the gyro reported less than
    /// [`crate::FAR_SIDE_MAX_RATE`]. A gravity restart also drops the magnetic stage (the
    /// field estimate, propagated by the same gyro, is as wrong): no heading is reported until
    /// the next magnetometer sample initialises it again ([`Outcome::Initialised`]), as at the
    /// start, learning the gate's reference again unless it is known. The orientation jumps
    /// here.
    Restarted,
    /// The input was not used by the estimate (see [`Rejection`] for what it may still feed).
    Rejected(Rejection),
}

/// The report of one `update_gyro`, `update_accel` or `update_mag` call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report<T> {
    /// Used, initialised, or rejected and why.
    pub outcome: Outcome,
    /// For a measurement update that was attempted: the innovation `z − x⁻` (measurement minus
    /// predicted vector, in body axes, in the measurement's units). `None` otherwise.
    pub innovation: Option<Vec3<T>>,
}

impl<T> Report<T> {
    /// `true` when the input was used by the estimate (accepted or initialised).
    pub fn used(&self) -> bool {
        !matches!(self.outcome, Outcome::Rejected(_))
    }

    pub(crate) fn rejected(reason: Rejection) -> Self {
        Self {
            outcome: Outcome::Rejected(reason),
            innovation: None,
        }
    }

    pub(crate) fn outcome(outcome: Outcome) -> Self {
        Self {
            outcome,
            innovation: None,
        }
    }
}

/// The reports of one combined [`crate::OrientationFilter::update`] call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UpdateReport<T> {
    /// The gyro propagation.
    pub gyro: Report<T>,
    /// The accelerometer update.
    pub accel: Report<T>,
    /// The magnetometer update, when a magnetometer sample was given.
    pub mag: Option<Report<T>>,
}
