//! Navigation frames and the construction of the attitude from the two estimated vectors.

use crate::vector::{inverse_sqrt, unit, Mat3};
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
    pub(crate) fn matrix<T: Real>(self, a: &Axes<T>) -> Mat3<T> {
        let row = |v: &Vector3<T>| [v.x, v.y, v.z];
        match self {
            Self::Ned => [row(&a.north), row(&a.east), row(&a.down)],
            Self::Enu => [row(&a.east), row(&a.north), row(&-a.down)],
        }
    }
}

/// The unit axes of the local NED frame (north, east, down) in body coordinates.
pub(crate) struct Axes<T: Real> {
    pub north: Vector3<T>,
    pub east: Vector3<T>,
    pub down: Vector3<T>,
}

/// The NED axes in body coordinates from the gravity vector `gravity` (pointing down) and a
/// magnetic field vector `field`: TRIAD, `east = down × field`, `north = east × down`, north
/// rotated by `declination` (rad, positive east) to true north. `None` when the field is
/// parallel to the vertical. (`down` and `east` are normalised independently, from the raw
/// vectors, so their two square roots do not wait for each other.)
#[inline(always)]
pub(crate) fn horizontal_axes<T: Real>(
    gravity: &Vector3<T>,
    field: &Vector3<T>,
    declination: T,
) -> Option<Axes<T>> {
    let east_m = gravity.cross(field);
    // ‖ĝ × field‖ > ε‖field‖, compared squared
    let n2 = east_m.norm_squared();
    let eps = T::default_epsilon();
    let well_defined = n2 > eps * eps * gravity.norm_squared() * field.norm_squared();
    if !well_defined {
        return None;
    }
    // north = (east × down)/(‖east‖‖down‖), from the raw vectors in parallel with the roots
    let (inv_down, inv_east) = (inverse_sqrt(gravity.norm_squared()), inverse_sqrt(n2));
    let north_m = east_m.cross(gravity) * (inv_down * inv_east);
    let down = gravity * inv_down;
    let east_m = east_m * inv_east;
    if declination == T::zero() {
        return Some(Axes {
            north: north_m,
            east: east_m,
            down,
        });
    }
    let (s, c) = declination.sin_cos();
    Some(Axes {
        north: north_m * c - east_m * s,
        east: north_m * s + east_m * c,
        down,
    })
}

/// The NED axes of the zero-yaw attitude (`yaw = 0`, i.e. `Rz(0)·Ry(θ)·Rx(φ)`) for the gravity
/// vector `gravity`: east is `[0, cos φ, −sin φ]` and north completes the frame.
pub(crate) fn zero_yaw_axes<T: Real>(gravity: &Vector3<T>) -> Axes<T> {
    let r = (gravity.y * gravity.y + gravity.z * gravity.z).sqrt();
    let east = if r > T::zero() {
        let inv = T::one() / r;
        Vector3::new(T::zero(), gravity.z * inv, -gravity.y * inv)
    } else {
        Vector3::new(T::zero(), T::one(), T::zero())
    };
    let down = unit(gravity);
    Axes {
        north: east.cross(&down),
        east,
        down,
    }
}
