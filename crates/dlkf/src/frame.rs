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
/// parallel to the vertical, or a squared norm is below the smallest normal float (vectors of
/// 10⁻¹⁵⁴ units and less). (`down` and `east` are normalised independently, from the raw
/// vectors, so their two square roots do not wait for each other.)
#[inline(always)]
pub(crate) fn horizontal_axes<T: Real>(
    gravity: &Vector3<T>,
    field: &Vector3<T>,
    declination: T,
) -> Option<Axes<T>> {
    let east_m = gravity.cross(field);
    // ‖ĝ × field‖ > ε‖field‖, compared squared; both squares normal for `inverse_sqrt`
    let (n2, g2) = (east_m.norm_squared(), gravity.norm_squared());
    let eps = T::default_epsilon();
    let well_defined = n2 > eps * eps * g2 * field.norm_squared()
        && n2 >= T::MIN_POSITIVE
        && g2 >= T::MIN_POSITIVE;
    if !well_defined {
        return None;
    }
    // north = (east × down)/(‖east‖‖down‖), from the raw vectors in parallel with the roots
    let (inv_down, inv_east) = (inverse_sqrt(g2), inverse_sqrt(n2));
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
    fn horizontal_axes_are_orthonormal_and_tiny_vectors_give_none() {
        // level, field north and down (dip 60°): the NED axes themselves
        let (g, m) = (Vector3::new(0.0, 0.0, 9.81), Vector3::new(20.0, 0.0, 34.6));
        let a = horizontal_axes(&g, &m, 0.0).expect("well defined");
        assert!(orthonormal(&a));
        assert!((a.north - Vector3::x()).norm() < 1e-12 && (a.east - Vector3::y()).norm() < 1e-12);
        // tilted and scaled down to 10⁻⁷⁰ (‖g × m‖² ≈ 10⁻²⁷⁶ still normal): orthonormal
        let (g, m) = (Vector3::new(3.0, -2.0, 9.0), Vector3::new(20.0, 5.0, 30.0));
        let small = horizontal_axes(&(g * 1e-70), &(m * 1e-70), 0.0).expect("well defined");
        assert!(orthonormal(&small));
        // squared norms below the smallest normal float: None, never infinite or NaN axes
        assert!(horizontal_axes(&(g * 1e-160), &m, 0.0).is_none());
        assert!(horizontal_axes(&(g * 1e-80), &(m * 1e-80), 0.0).is_none());
        // a vertical field: None
        assert!(horizontal_axes(&g, &(g * 4.0), 0.0).is_none());
    }
}
