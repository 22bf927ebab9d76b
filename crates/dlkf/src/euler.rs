//! ZYX Euler angles (yaw, pitch, roll), paper Eq 2–3.

use crate::vector::Mat3;
use crate::Real;

/// ZYX intrinsic Euler angles in radians: `C_b^n = Rz(yaw) · Ry(pitch) · Rx(roll)` (paper Eq 3).
///
/// In NED/FRD, yaw is the heading, positive clockwise seen from above, from the navigation
/// frame's first axis (north). Pitch lies in `[−π/2, π/2]`; at pitch = ±90° roll and yaw are not
/// separately defined (gimbal lock), and the quaternion should be used instead.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EulerAngles<T> {
    /// Rotation about the body x axis, rad, in `(−π, π]`.
    pub roll: T,
    /// Rotation about the intermediate y axis, rad, in `[−π/2, π/2]`.
    pub pitch: T,
    /// Rotation about the navigation z axis, rad, in `(−π, π]`.
    pub yaw: T,
}

impl<T: Real> EulerAngles<T> {
    /// Euler angles from their values in radians.
    pub fn new(roll: T, pitch: T, yaw: T) -> Self {
        Self { roll, pitch, yaw }
    }

    /// Euler angles from their values in degrees.
    pub fn from_degrees(roll: T, pitch: T, yaw: T) -> Self {
        let k = T::pi() / T::lit(180.0);
        Self::new(roll * k, pitch * k, yaw * k)
    }

    /// The same angles in degrees, as `[roll, pitch, yaw]`.
    pub fn to_degrees(&self) -> [T; 3] {
        let k = T::lit(180.0) / T::pi();
        [self.roll * k, self.pitch * k, self.yaw * k]
    }

    /// The ZYX angles of a rotation matrix `C_b^n` (row-major):
    /// roll = atan2(C₃₂, C₃₃), pitch = atan2(−C₃₁, √(C₃₂² + C₃₃²)), yaw = atan2(C₂₁, C₁₁).
    ///
    /// In NED with the third row equal to the normalised gravity vector in body axes, these are
    /// exactly the paper's Eq 12 with atan2 (method-notes §1.7).
    pub fn from_rotation_matrix(c: &Mat3<T>) -> Self {
        Self::new(
            c[2][1].atan2(c[2][2]),
            (-c[2][0]).atan2((c[2][1] * c[2][1] + c[2][2] * c[2][2]).sqrt()),
            c[1][0].atan2(c[0][0]),
        )
    }
}
