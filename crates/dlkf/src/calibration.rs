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
    /// A matrix or offset entry is NaN or infinite.
    NonFinite,
    /// The matrix is singular (or nearly so) and would destroy information.
    SingularMatrix,
    /// The field magnitude is zero or negative.
    FieldNorm,
    /// The dip angle lies outside ±90° (±π/2 rad).
    DipAngle,
}

impl core::error::Error for CalibrationError {}

impl core::fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite => write!(f, "calibration has a non-finite entry"),
            Self::SingularMatrix => write!(f, "calibration matrix is singular"),
            Self::FieldNorm => write!(f, "calibration field_norm must be > 0"),
            Self::DipAngle => write!(f, "calibration dip must lie within ±π/2 rad (±90°)"),
        }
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
        let m = mat_to_na(&self.matrix);
        if !(m.iter().all(|x| x.is_finite()) && self.offset.iter().all(|x| x.is_finite())) {
            return Err(CalibrationError::NonFinite);
        }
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
    /// Checks every sensor correction and the reference values.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        for c in [&self.gyro, &self.accel, &self.mag].into_iter().flatten() {
            c.validate()?;
        }
        let ok = |v: Option<T>| v.is_none_or(|x| x.is_finite());
        if !(ok(self.field_norm) && ok(self.dip)) {
            Err(CalibrationError::NonFinite)
        } else if self.field_norm.is_some_and(|n| n <= T::zero()) {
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
        assert_eq!(nan.validate(), Err(CalibrationError::NonFinite));
    }

    #[test]
    fn dip_and_field_norm_are_checked_on_their_own() {
        let dip = |d: f64| ImuCalibration {
            dip: Some(d),
            ..ImuCalibration::default()
        };
        assert_eq!(dip(1.2).validate(), Ok(()));
        assert_eq!(dip(-1.57).validate(), Ok(()));
        assert_eq!(dip(7.0).validate(), Err(CalibrationError::DipAngle));
        let norm = ImuCalibration::<f64> {
            field_norm: Some(0.0),
            ..ImuCalibration::default()
        };
        assert_eq!(norm.validate(), Err(CalibrationError::FieldNorm));
    }
}
