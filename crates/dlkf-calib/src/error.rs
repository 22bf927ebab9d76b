//! The typed errors of every fit. Each one that a better recording would cure says what to record.

use crate::quality::OUTLIER_RATIO;

/// The axis names used in messages, by index.
pub(crate) const AXES: [&str; 3] = ["x", "y", "z"];

/// Which sensor a fit or an error refers to (used to word the advice in error messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// Gyroscope.
    Gyro,
    /// Accelerometer.
    Accel,
    /// Magnetometer.
    Mag,
    /// The alignment of the magnetometer axes to the accelerometer axes (static poses).
    MagAlignment,
}

impl Sensor {
    /// What motion to record so that this sensor's fit is well determined.
    pub fn advice(self) -> &'static str {
        match self {
            Self::Gyro => "keep the sensor completely still for at least a few seconds",
            Self::Accel => {
                "hold the sensor still in at least six poses, each axis pointing up and then down \
                 (nine or more poses, including tilted ones, also give the cross-axis terms)"
            }
            Self::Mag => {
                "rotate the sensor slowly through all orientations, about at least two axes \
                 (e.g. a figure-eight, every face pointing up and down in turn), away from iron"
            }
            Self::MagAlignment => {
                "hold the sensor still for a few seconds in each of at least ten orientations with \
                 different tilts and headings, away from iron"
            }
        }
    }
}

impl core::fmt::Display for Sensor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Gyro => "gyroscope",
            Self::Accel => "accelerometer",
            Self::Mag => "magnetometer",
            Self::MagAlignment => "magnetometer-to-accelerometer alignment",
        })
    }
}

/// Why a calibration could not be estimated. No variant is ever replaced by a silently bad fit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CalibError {
    /// Fewer samples (or static poses) than the fit needs.
    #[error("{sensor}: {got} {what}, at least {needed} needed; {}", sensor.advice())]
    TooFew {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// What was counted ("samples", "static poses", ...).
        what: &'static str,
        /// How many there were.
        got: usize,
        /// The minimum.
        needed: usize,
    },
    /// A sample has a NaN or infinite component.
    #[error("{sensor}: sample {index} (0-based) has a NaN or infinite component")]
    NonFinite {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// 0-based index of the first offending sample.
        index: usize,
    },
    /// All samples are (numerically) identical: there is nothing to fit.
    #[error("{sensor}: all samples are identical (spread {spread:.3e}); {}", sensor.advice())]
    Identical {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// RMS distance of the samples from their mean, raw units.
        spread: f64,
    },
    /// The samples cover too small a part of the sphere of directions.
    #[error(
        "{sensor}: the samples cover {:.0}% of {of}, {:.0}% needed; {}",
        100.0 * coverage, 100.0 * required, sensor.advice()
    )]
    InsufficientCoverage {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// What is covered, in words (the partition of the sphere of directions).
        of: &'static str,
        /// Fraction of occupied equal-area cells (0–1).
        coverage: f64,
        /// The required fraction.
        required: f64,
    },
    /// The data do not determine the parameters (e.g. rotation about one axis only).
    #[error(
        "{sensor}: the fit is ill-conditioned (condition number {condition:.3e}, at most {max:.1e} \
         accepted): the motion does not determine the parameters (e.g. rotation about one axis only); {}",
        sensor.advice()
    )]
    IllConditioned {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// Condition number of the column-scaled Jacobian at the solution.
        condition: f64,
        /// The accepted maximum.
        max: f64,
    },
    /// The quadric fitted to the data is not an ellipsoid (or the iteration diverged).
    #[error("{sensor}: the fitted surface is not an ellipsoid ({reason}); {}", sensor.advice())]
    NotAnEllipsoid {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// What failed.
        reason: &'static str,
    },
    /// No static segment was found by the detector.
    #[error(
        "{sensor}: no static segment of at least {min_duration_s:?} s found (detector: {detector}); {}",
        sensor.advice()
    )]
    NoStaticSegment {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// The minimum segment duration, s.
        min_duration_s: f64,
        /// The detector's statistic and thresholds, in words.
        detector: String,
    },
    /// The detector's window holds too few samples at the recording's rate to tell stillness
    /// from slow motion (over a few samples any smooth motion looks still).
    #[error(
        "the static detector's window of {window_s:?} s holds {samples} samples at this recording's \
         rate of {:.1} Hz, expected at least {needed} (a longer window)", 1.0 / interval_s
    )]
    WindowTooShort {
        /// The window length, s.
        window_s: f64,
        /// Samples in the window at the median sampling interval.
        samples: usize,
        /// The median sampling interval, s.
        interval_s: f64,
        /// The minimum number of samples.
        needed: usize,
    },
    /// A static pose's mean reading is zero, so it has no direction (e.g. an accelerometer
    /// that reads all zeros).
    #[error("{sensor}: static pose {pose} (0-based) has a zero mean {reading}, expected a reading with a direction")]
    ZeroReading {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// 0-based index of the first such pose.
        pose: usize,
        /// Which reading: "specific force" or "magnetic field".
        reading: &'static str,
    },
    /// The static segments' mean gyro rates disagree (see [`crate::fit_gyro`]): the sensor was
    /// turning in some of them at a rate the detector cannot see (e.g. a constant turn about a
    /// near-vertical axis, which leaves the accelerometer still).
    #[error(
        "{sensor}: the static segments disagree on axis {}: mean rates {lowest:+.6} rad/s (at t = \
         {lowest_t:?} s) and {highest:+.6} rad/s (at t = {highest_t:?} s), pooled std {pooled_std:.6} \
         rad/s, expected segments within {limit:?} rad/s of each other and a pooled std of at most \
         {:?} rad/s (the detector's limit and twice it): the sensor was turning in some of them (set \
         --static-mag-std to reject a constant turn); {}",
        AXES[*axis], 2.0 * limit, sensor.advice()
    )]
    SegmentsDisagree {
        /// The sensor being calibrated (the gyroscope).
        sensor: Sensor,
        /// The axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The lowest segment mean rate, rad/s, and the start time of its segment, s.
        lowest: f64,
        /// Start time of the segment with the lowest mean, s.
        lowest_t: f64,
        /// The highest segment mean rate, rad/s.
        highest: f64,
        /// Start time of the segment with the highest mean, s.
        highest_t: f64,
        /// Standard deviation of all static samples of the axis, rad/s.
        pooled_std: f64,
        /// The detector's per-window limit, rad/s.
        limit: f64,
    },
    /// An axis reads its extreme value on many samples, more often than the value next to it:
    /// a pile-up at the end of the sensor's range (see [`crate::check_saturation`]).
    #[error(
        "{sensor}: axis {}: {rows} samples read exactly {value:?}, its {} value and more often than \
         the next one, expected readings that vary: saturated? (a range too small for the field or \
         the pose; clipped readings bias the fit)",
        AXES[*axis], if *largest { "largest" } else { "smallest" }
    )]
    Saturated {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// The axis (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The value read at the plateau, raw units.
        value: f64,
        /// `true` for the largest value, `false` for the smallest.
        largest: bool,
        /// How many samples read it.
        rows: usize,
    },
    /// A reading far from all the others (a glitch), see [`crate::find_outlier`].
    #[error(
        "{sensor}: sample {index} (0-based), axis {}: the reading {value:?} has a magnitude more than \
         {OUTLIER_RATIO} times the median magnitude {median:.6e} of the readings, expected a reading \
         of the sensor (a glitch? remove the row)",
        AXES[*axis]
    )]
    Outlier {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// 0-based index of the sample in the fitted slice of samples.
        index: usize,
        /// The axis with the largest absolute value (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// Its value, raw units.
        value: f64,
        /// The median magnitude of the readings, raw units.
        median: f64,
    },
    /// The corrected magnitudes scatter by more than [`crate::MAX_FIT_RESIDUAL`] of the fitted
    /// field: the samples do not trace an ellipsoid (a static record's noise, a field disturbed
    /// during the recording).
    #[error(
        "{sensor}: the corrected magnitudes scatter by {:.1} % of the fitted field (std), expected at most {:.0} %: the samples do not trace an ellipsoid (a record without rotation, or a field disturbed during it); {}",
        100.0 * residual, 100.0 * crate::MAX_FIT_RESIDUAL, sensor.advice()
    )]
    NoEllipsoid {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// The corrected norm's standard deviation over the fitted field magnitude.
        residual: f64,
    },
    /// The fitted dip has the sign of the other hemisphere than the one given, at least
    /// [`crate::EQUATOR_DIP`] from zero: a magnetometer axis is reversed (see [`crate::dip_sign`]).
    #[error(
        "magnetometer-to-accelerometer alignment: dip {:.1}° in the {hemisphere} hemisphere, expected {}: a magnetometer axis is reversed relative to the accelerometer's (check the signs of the magnetometer columns, and that no accelerometer calibration mirrors the axes)",
        dip.to_degrees(),
        match hemisphere { crate::Hemisphere::North => "a positive dip", crate::Hemisphere::South => "a negative dip" }
    )]
    ReversedAxis {
        /// The fitted dip, rad, positive down.
        dip: f64,
        /// The hemisphere given.
        hemisphere: crate::Hemisphere,
    },
    /// A fitted matrix mirrors the axes (negative determinant), see [`dlkf::Calibration::determinant`].
    #[error(
        "{sensor}: the fitted matrix has the determinant {determinant:.4}: it mirrors the axes, which the magnitudes fitted cannot choose, expected a positive determinant (a fit gone astray; record the motion again)"
    )]
    Mirrored {
        /// The sensor being calibrated.
        sensor: Sensor,
        /// The determinant of the fitted matrix (negative).
        determinant: f64,
    },
    /// A setting is out of range.
    #[error("invalid setting: {0}")]
    InvalidSettings(&'static str),
    /// The timestamps are not strictly increasing and finite.
    #[error("sample {index} (0-based): timestamps must be finite and strictly increasing")]
    BadTimestamps {
        /// 0-based index of the first offending sample.
        index: usize,
    },
}

impl CalibError {
    /// `true` when the error means "record more or different motion" (coverage, conditioning,
    /// too few poses, no static segment, not an ellipsoid), as opposed to malformed input.
    pub fn is_insufficient_motion(&self) -> bool {
        matches!(
            self,
            Self::InsufficientCoverage { .. }
                | Self::IllConditioned { .. }
                | Self::NotAnEllipsoid { .. }
                | Self::NoStaticSegment { .. }
                | Self::TooFew { .. }
                | Self::Identical { .. }
        )
    }
}
