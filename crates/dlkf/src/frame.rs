//! Navigation frames and the construction of the attitude from the two estimated vectors.

use crate::vector::Mat3;
use crate::Real;
use nalgebra::Vector3;

/// The navigation (earth) frame in which orientations are expressed.
///
/// The body frame is whatever right-handed frame the sensor axes form (FRD in the paper);
/// only the navigation frame is chosen here.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum NavigationFrame {
    /// North, East, Down (the paper's frame; gravity is `[0, 0, +g]`). The default.
    #[default]
    Ned,
    /// East, North, Up (gravity is `[0, 0, −g]`), as used by ROS and the BROAD benchmark.
    Enu,
}

impl NavigationFrame {
    /// The rotation matrix `C_b^n` in this frame from the unit axes of the local NED frame
    /// expressed in body coordinates (`north`, `east`, `down`).
    #[inline(always)]
    pub(crate) fn matrix<T: Real>(
        self,
        north: &Vector3<T>,
        east: &Vector3<T>,
        down: &Vector3<T>,
    ) -> Mat3<T> {
        let row = |v: &Vector3<T>| [v.x, v.y, v.z];
        match self {
            Self::Ned => [row(north), row(east), row(down)],
            Self::Enu => [row(east), row(north), row(&-down)],
        }
    }
}

/// The horizontal axes (north, east) in body coordinates given the unit down vector `down`.
///
/// With a magnetic field vector `field`, north is its horizontal direction (TRIAD:
/// `east = down × field`, `north = east × down`), rotated by `declination` (rad, positive east)
/// to true north. Returns `None` when the field is parallel to the vertical.
#[inline(always)]
pub(crate) fn horizontal_axes<T: Real>(
    down: &Vector3<T>,
    field: &Vector3<T>,
    declination: T,
) -> Option<(Vector3<T>, Vector3<T>)> {
    let east_m = down.cross(field);
    // ‖east‖ > ε‖field‖, compared squared (one square root fewer)
    let n2 = east_m.norm_squared();
    let eps = T::default_epsilon();
    let well_defined = n2 > eps * eps * field.norm_squared();
    if !well_defined {
        return None;
    }
    let east_m = east_m * (T::one() / n2.sqrt());
    let north_m = east_m.cross(down);
    if declination == T::zero() {
        return Some((north_m, east_m));
    }
    let (s, c) = declination.sin_cos();
    Some((north_m * c - east_m * s, north_m * s + east_m * c))
}

/// The horizontal axes of the zero-yaw attitude (`yaw = 0`, i.e. `Rz(0)·Ry(θ)·Rx(φ)`) with the
/// given unit down vector: east is `[0, cos φ, −sin φ]` and north completes the frame.
pub(crate) fn zero_yaw_axes<T: Real>(down: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
    let r = (down.y * down.y + down.z * down.z).sqrt();
    let east = if r > T::zero() {
        let inv = T::one() / r;
        Vector3::new(T::zero(), down.z * inv, -down.y * inv)
    } else {
        Vector3::new(T::zero(), T::one(), T::zero())
    };
    (east.cross(down), east)
}
