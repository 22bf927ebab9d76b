//! The sensor calibration model `u_corrected = M · (u_raw − b)`, applied before filtering.
//!
//! The same model, with the same numbers, is what `dlkf calib` estimates and writes, so an
//! embedded user can copy the file's matrix and offset into firmware.

use crate::vector::{mat_to_na, to_na, Mat3, Vec3};
use crate::Real;
use nalgebra::Matrix3;

/// An affine sensor correction `u_corrected = matrix · (u_raw − offset)`.
///
/// For a magnetometer `offset` is the hard-iron offset and `matrix` the soft-iron correction
/// (plus alignment to the accelerometer axes); for an accelerometer, the offsets and the
/// scale-factor/cross-axis matrix; for a gyroscope, the bias (and optionally scale/misalignment).
/// Units: `offset` in the sensor's raw unit, `matrix` maps raw units to corrected units.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Calibration<T> {
    /// Correction matrix `M` (row-major). Default: identity.
    pub matrix: Mat3<T>,
    /// Offset `b` subtracted before the matrix is applied, raw units. Default: zero.
    pub offset: Vec3<T>,
}

/// Why a calibration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationError {
    /// This entry is NaN or infinite.
    NonFinite(CalibrationEntry),
    /// The matrix is singular (or nearly so) and would destroy information.
    SingularMatrix,
    /// The field magnitude is zero or negative.
    FieldNorm,
    /// The dip angle lies outside ±90° (±π/2 rad).
    DipAngle,
}

/// One entry of a calibration, named in its errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationEntry {
    /// `matrix[row][column]` (0-based).
    Matrix {
        /// Row, 0…2.
        row: usize,
        /// Column, 0…2.
        column: usize,
    },
    /// `offset[axis]` (0-based: x, y, z).
    Offset {
        /// Axis, 0…2.
        axis: usize,
    },
    /// [`ImuCalibration::field_norm`].
    FieldNorm,
    /// [`ImuCalibration::dip`].
    Dip,
}

impl core::fmt::Display for CalibrationEntry {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Matrix { row, column } => write!(f, "matrix[{row}][{column}]"),
            Self::Offset { axis } => write!(f, "offset[{axis}]"),
            Self::FieldNorm => f.write_str("field_norm"),
            Self::Dip => f.write_str("dip"),
        }
    }
}

impl core::error::Error for CalibrationError {}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite(entry) => {
                write!(f, "calibration {entry} is not finite, expected a number")
            }
            Self::SingularMatrix => {
                write!(
                    f,
                    "calibration matrix is singular, expected an invertible one"
                )
            }
            Self::FieldNorm => write!(f, "calibration field_norm must be > 0"),
            Self::DipAngle => write!(f, "calibration dip must lie within ±π/2 rad (±90°)"),
        }
    }
}

/// A section of an [`ImuCalibration`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationSection {
    /// `gyro`.
    Gyro,
    /// `accel`.
    Accel,
    /// `mag`.
    Mag,
}

impl CalibrationSection {
    /// The section's name in the calibration file: `gyro`, `accel` or `mag`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Gyro => "gyro",
            Self::Accel => "accel",
            Self::Mag => "mag",
        }
    }
}

/// Why an [`ImuCalibration`] was refused: the section (`None` for the reference values
/// `field_norm` and `dip`) and the reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImuCalibrationError {
    /// The section with the refused entry; `None` for `field_norm` and `dip`.
    pub section: Option<CalibrationSection>,
    /// The reason.
    pub error: CalibrationError,
}

impl core::error::Error for ImuCalibrationError {}

impl core::fmt::Display for ImuCalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if let Some(section) = self.section {
            write!(f, "[{}] ", section.name())?;
        }
        write!(f, "{}", self.error)
    }
}

impl<T: Real> Default for Calibration<T> {
    fn default() -> Self {
        Self::identity()
    }
}

impl<T: Real> Calibration<T> {
    /// The identity correction (no change).
    pub fn identity() -> Self {
        let (o, z) = (T::one(), T::zero());
        Self {
            matrix: [[o, z, z], [z, o, z], [z, z, o]],
            offset: [z, z, z],
        }
    }

    /// An offset-only correction `u − offset` (e.g. a gyro bias or a hard-iron offset).
    pub fn offset_only(offset: Vec3<T>) -> Self {
        Self {
            offset,
            ..Self::identity()
        }
    }

    /// Checks that every entry is finite and that the matrix is invertible
    /// (`|det M|` above `1e-6 · ‖M‖³`, Frobenius norm; both of `M` scaled by its largest entry,
    /// so that the test holds for any finite size of the entries).
    pub fn validate(&self) -> Result<(), CalibrationError> {
        if let Some(entry) = self.non_finite_entry() {
            return Err(CalibrationError::NonFinite(entry));
        }
        let m = mat_to_na(&self.matrix);
        let largest = m.amax();
        if largest == T::zero() {
            return Err(CalibrationError::SingularMatrix);
        }
        let m = m / largest;
        let scale = m.norm();
        let invertible = m.determinant().abs() > T::lit(1e-6) * scale * scale * scale;
        if !invertible {
            return Err(CalibrationError::SingularMatrix);
        }
        Ok(())
    }

    /// The first entry (matrix row by row, then offset) that is not finite.
    fn non_finite_entry(&self) -> Option<CalibrationEntry> {
        let matrix = (0..3).flat_map(|row| (0..3).map(move |column| (row, column)));
        let in_matrix = matrix
            .filter(|&(row, column)| !self.matrix[row][column].is_finite())
            .map(|(row, column)| CalibrationEntry::Matrix { row, column });
        let in_offset = (0..3)
            .filter(|&axis| !self.offset[axis].is_finite())
            .map(|axis| CalibrationEntry::Offset { axis });
        in_matrix.chain(in_offset).next()
    }

    /// The determinant of the matrix (in the corrected unit over the raw unit, cubed). Negative:
    /// the matrix mirrors the axes (turns a right-handed triad into a left-handed one), which a
    /// sensor's scale factors and cross-axis terms never do; only a deliberate axis correction
    /// (a reversed column) or wrong columns do.
    pub fn determinant(&self) -> T {
        mat_to_na(&self.matrix).determinant()
    }

    /// Applies the correction to one raw sample: `matrix · (raw − offset)`.
    pub fn apply(&self, raw: Vec3<T>) -> Vec3<T> {
        let m: Matrix3<T> = mat_to_na(&self.matrix);
        let v = m * (to_na(raw) - to_na(self.offset));
        [v.x, v.y, v.z]
    }
}

/// The calibration of a whole IMU, as written by `dlkf calib` and read by `dlkf filter --calib`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct ImuCalibration<T> {
    /// Gyroscope correction (rad/s in, rad/s out). `None`: uncorrected.
    pub gyro: Option<Calibration<T>>,
    /// Accelerometer correction (m/s² in, m/s² out). `None`: uncorrected.
    pub accel: Option<Calibration<T>>,
    /// Magnetometer correction (raw field units in, calibrated field units out). `None`: uncorrected.
    pub mag: Option<Calibration<T>>,
    /// Local field magnitude after calibration, in calibrated field units (the ‖h‖ of Eq 14).
    pub field_norm: Option<T>,
    /// Magnetic dip (inclination) angle, rad, positive when the field points below the horizon.
    pub dip: Option<T>,
}

impl<T: Real> ImuCalibration<T> {
    /// The sections whose matrix mirrors the axes (a negative [`Calibration::determinant`]),
    /// with the determinant, in file order (gyro, accel, mag).
    pub fn mirrored(&self) -> impl Iterator<Item = (CalibrationSection, T)> + '_ {
        [
            (CalibrationSection::Gyro, &self.gyro),
            (CalibrationSection::Accel, &self.accel),
            (CalibrationSection::Mag, &self.mag),
        ]
        .into_iter()
        .filter_map(|(section, c)| {
            let det = c.as_ref()?.determinant();
            (det < T::zero()).then_some((section, det))
        })
    }

    /// Checks every sensor correction and the reference values.
    pub fn validate(&self) -> Result<(), ImuCalibrationError> {
        let sections = [
            (CalibrationSection::Gyro, &self.gyro),
            (CalibrationSection::Accel, &self.accel),
            (CalibrationSection::Mag, &self.mag),
        ];
        for (section, c) in sections {
            if let Some(c) = c {
                c.validate().map_err(|error| ImuCalibrationError {
                    section: Some(section),
                    error,
                })?;
            }
        }
        self.validate_reference()
            .map_err(|error| ImuCalibrationError {
                section: None,
                error,
            })
    }

    /// Checks `field_norm` and `dip`.
    fn validate_reference(&self) -> Result<(), CalibrationError> {
        let finite = |v: Option<T>, entry| match v {
            Some(x) if !x.is_finite() => Err(CalibrationError::NonFinite(entry)),
            _ => Ok(()),
        };
        finite(self.field_norm, CalibrationEntry::FieldNorm)?;
        finite(self.dip, CalibrationEntry::Dip)?;
        if self.field_norm.is_some_and(|n| n <= T::zero()) {
            Err(CalibrationError::FieldNorm)
        } else if self.dip.is_some_and(|d| d.abs() > T::frac_pi_2()) {
            Err(CalibrationError::DipAngle)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_matrix(matrix: Mat3<f64>) -> Calibration<f64> {
        Calibration {
            matrix,
            offset: [0.0; 3],
        }
    }

    /// A reversed axis mirrors: the determinant is negative and the section is listed; the
    /// scale factors and cross-axis terms of a sensor keep it positive.
    #[test]
    fn a_mirroring_matrix_is_found() {
        let reversed = with_matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.02]]);
        assert_eq!(reversed.determinant(), -1.02);
        let sensor = with_matrix([[1.02, 0.01, 0.0], [0.01, 0.98, 0.02], [0.0, 0.02, 1.01]]);
        assert!(sensor.determinant() > 0.0);
        let cal = ImuCalibration {
            gyro: Some(sensor),
            accel: None,
            mag: Some(reversed),
            field_norm: None,
            dip: None,
        };
        let mut found = cal.mirrored();
        assert_eq!(found.next(), Some((CalibrationSection::Mag, -1.02)));
        assert_eq!(found.next(), None);
        assert_eq!(CalibrationSection::Mag.name(), "mag");
    }

    #[test]
    fn invertibility_does_not_depend_on_the_size_of_the_entries() {
        for s in [1e-300, 1e-3, 1.0, 1e298] {
            let diagonal = with_matrix([[s, 0.0, 0.0], [0.0, 2.0 * s, 0.0], [0.0, 0.0, s]]);
            assert_eq!(diagonal.validate(), Ok(()), "scale {s}");
            let rank_two = with_matrix([[s, s, 0.0], [s, s, 0.0], [0.0, 0.0, s]]);
            assert_eq!(rank_two.validate(), Err(CalibrationError::SingularMatrix));
        }
        assert_eq!(
            with_matrix([[0.0; 3]; 3]).validate(),
            Err(CalibrationError::SingularMatrix)
        );
        let nan = Calibration {
            offset: [f64::NAN, 0.0, 0.0],
            ..Calibration::identity()
        };
        assert_eq!(
            nan.validate(),
            Err(CalibrationError::NonFinite(CalibrationEntry::Offset {
                axis: 0
            }))
        );
        let mut inf = Calibration::<f64>::identity();
        inf.matrix[1][2] = f64::INFINITY;
        inf.offset[2] = f64::NAN;
        let error = inf.validate().unwrap_err();
        assert_eq!(
            error,
            CalibrationError::NonFinite(CalibrationEntry::Matrix { row: 1, column: 2 })
        );
        let imu = ImuCalibration {
            mag: Some(inf),
            ..ImuCalibration::default()
        };
        assert_eq!(
            imu.validate(),
            Err(ImuCalibrationError {
                section: Some(CalibrationSection::Mag),
                error
            })
        );
    }

    #[test]
    fn dip_and_field_norm_are_checked_on_their_own() {
        let dip = |d: f64| ImuCalibration {
            dip: Some(d),
            ..ImuCalibration::default()
        };
        assert_eq!(dip(1.2).validate(), Ok(()));
        assert_eq!(dip(-1.57).validate(), Ok(()));
        let reference = |error| {
            Err(ImuCalibrationError {
                section: None,
                error,
            })
        };
        assert_eq!(dip(7.0).validate(), reference(CalibrationError::DipAngle));
        assert_eq!(
            dip(f64::NAN).validate(),
            reference(CalibrationError::NonFinite(CalibrationEntry::Dip))
        );
        let norm = |n: f64| ImuCalibration::<f64> {
            field_norm: Some(n),
            ..ImuCalibration::default()
        };
        assert_eq!(norm(0.0).validate(), reference(CalibrationError::FieldNorm));
        assert_eq!(
            norm(f64::INFINITY).validate(),
            reference(CalibrationError::NonFinite(CalibrationEntry::FieldNorm))
        );
    }
}
