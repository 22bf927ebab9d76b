//! Navigation frames and the construction of the attitude from the two estimated vectors.

use crate::vector::{inverse_sqrt, unit, unit_fast, Mat3};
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
/// parallel to the vertical, or its horizontal part is below the smallest valid measurement
/// (`‖field_h‖² < T::MIN_POSITIVE`, about 10⁻¹⁵⁴ units). (`down` comes from `gravity`, which is
/// known before the field's correction; `east` and `north` are scaled by one `1/‖east‖` whose
/// root and division run side by side.)
#[inline(always)]
pub(crate) fn horizontal_axes<T: Real>(
    gravity: &Vector3<T>,
    field: &Vector3<T>,
    declination: T,
) -> Option<Axes<T>> {
    let down = unit_fast(gravity);
    let east_m = down.cross(field);
    // ‖down × field‖ > ε‖field‖, compared squared, and a normal square for `inverse_sqrt`
    let n2 = east_m.norm_squared();
    let eps = T::default_epsilon();
    let well_defined = n2 > eps * eps * field.norm_squared() && n2 >= T::MIN_POSITIVE;
    if !well_defined {
        return None;
    }
    let inv_east = inverse_sqrt(n2);
    let north_m = east_m.cross(&down) * inv_east;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn orthonormal(a: &Axes<f64>) -> bool {
        let rows = [a.north, a.east, a.down];
        (0..3).all(|i| {
            (0..3).all(|j| {
                let expected = if i == j { 1.0 } else { 0.0 };
                (rows[i].dot(&rows[j]) - expected).abs() < 1e-12
            })
        })
    }

    #[test]
    fn horizontal_axes_are_orthonormal_down_to_the_smallest_valid_field() {
        // level, field north and down (dip 60°): the NED axes themselves
        let (g, m) = (Vector3::new(0.0, 0.0, 9.81), Vector3::new(20.0, 0.0, 34.6));
        let a = horizontal_axes(&g, &m, 0.0).expect("well defined");
        assert!(orthonormal(&a));
        assert!((a.north - Vector3::x()).norm() < 1e-12 && (a.east - Vector3::y()).norm() < 1e-12);
        // tilted, then both scaled to 10⁻⁷⁹ (valid inputs; ‖g × m‖² would be subnormal): the
        // same axes
        let (g, m) = (Vector3::new(3.0, -2.0, 9.0), Vector3::new(20.0, 5.0, 30.0));
        let tiny = horizontal_axes(&(g * 1e-79), &(m * 1e-79), 0.0).expect("well defined");
        let normal = horizontal_axes(&g, &m, 0.0).expect("well defined");
        assert!(orthonormal(&tiny) && (tiny.north - normal.north).norm() < 1e-12);
        // a gravity estimate far below any valid measurement (subnormal squares): finite axes
        let finite = |a: Axes<f64>| {
            [a.north, a.east, a.down]
                .iter()
                .all(|v| v.iter().all(|c| c.is_finite()))
        };
        assert!(horizontal_axes(&(g * 1e-160), &m, 0.0).is_some_and(finite));
        // a horizontal field below the smallest valid measurement: None, never infinite axes
        assert!(horizontal_axes(&g, &(m * 1e-160), 0.0).is_none());
        // a vertical field: None
        assert!(horizontal_axes(&g, &(g * 4.0), 0.0).is_none());
    }
}
