//! Navigation frames and the construction of the attitude from the two estimated vectors.

use crate::vector::{inverse_sqrt, unit, unit_fast, Mat3};
use crate::{Quaternion, Real};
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

    /// The attitude `q`, given in NED, expressed in this frame (with `w ≥ 0`): ENU is NED
    /// turned by 180° about `(1, 1, 0)/√2` (north ↔ east, down → up), `q_ENU = (0, s, s, 0) ⊗ q`
    /// with `s = 1/√2`.
    #[inline(always)]
    pub(crate) fn express<T: Real>(self, q: Quaternion<T>) -> Quaternion<T> {
        let q = match self {
            Self::Ned => q,
            Self::Enu => {
                let s = T::lit(core::f64::consts::FRAC_1_SQRT_2);
                Quaternion::new(
                    -s * (q.x + q.y),
                    s * (q.w + q.z),
                    s * (q.w - q.z),
                    s * (q.y - q.x),
                )
            }
        };
        q.canonical()
    }
}

/// The sine and cosine that turn magnetic into true north by `declination` (rad, positive
/// east): derived once from the setting, so that no estimate computes them (`[0, 1]` for zero).
pub(crate) fn declination_sin_cos<T: Real>(declination: T) -> [T; 2] {
    let (sin, cos) = declination.sin_cos();
    [sin, cos]
}

/// The unit axes of the local NED frame (north, east, down) in body coordinates.
pub(crate) struct Axes<T: Real> {
    pub north: Vector3<T>,
    pub east: Vector3<T>,
    pub down: Vector3<T>,
}

/// The NED axes in body coordinates from the gravity vector `gravity` (pointing down) and a
/// magnetic field vector `field`: TRIAD, `east = down × field`, `north = east × down`, north
/// rotated by the declination (its sine and cosine) to true north. `None` when the field is
/// parallel to the vertical, or its horizontal part is below the smallest valid measurement
/// (`‖field_h‖² < T::MIN_POSITIVE`, about 10⁻¹⁵⁴ units). (`down` comes from `gravity`, which is
/// known before the field's correction; `east` and `north` are scaled by one `1/‖east‖` whose
/// root and division run side by side.)
#[inline(always)]
pub(crate) fn horizontal_axes<T: Real>(
    gravity: &Vector3<T>,
    field: &Vector3<T>,
    declination: [T; 2],
) -> Option<Axes<T>> {
    let down = unit_fast(gravity);
    let mut east_m = down.cross(field);
    let mut n2 = east_m.norm_squared();
    let f2 = field.norm_squared();
    if n2 < f2 * T::lit(0.01) {
        // Within about 6° of the vertical, `down × field`, rounded to ε‖field‖, is off
        // perpendicular to `down` by up to ε‖field‖/‖east‖ (10ε at 6°; north's length was off by
        // 1.5e-6 for `field = 4·gravity + 1e-14`): its part along `down` is taken out.
        east_m -= down * east_m.dot(&down);
        n2 = east_m.norm_squared();
    }
    // ‖down × field‖ > ε‖field‖, compared squared, and a normal square for `inverse_sqrt`
    let eps = T::default_epsilon();
    let well_defined = n2 > eps * eps * f2 && n2 >= T::MIN_POSITIVE;
    if !well_defined {
        return None;
    }
    let inv_east = inverse_sqrt(n2);
    let north_m = east_m.cross(&down) * inv_east;
    let east_m = east_m * inv_east;
    let [s, c] = declination;
    if s == T::zero() {
        return Some(Axes {
            north: north_m,
            east: east_m,
            down,
        });
    }
    Some(Axes {
        north: north_m * c - east_m * s,
        east: north_m * s + east_m * c,
        down,
    })
}

/// The zero-yaw attitude of [`zero_yaw_axes`] as a NED quaternion (not canonical), by half
/// angles. With `n = ‖g‖` and `r = √(g_y² + g_z²)`, `Ry(θ)·Rx(φ)` has `cos θ = r/n`,
/// `sin θ = −g_x/n`, `cos φ = g_z/r` and `sin φ = g_y/r`, so `(cos ½θ, sin ½θ)` is proportional
/// to `(n + r, −g_x)`, of squared length `2n(n + r)`, and `(cos ½φ, sin ½φ)` to `(r + g_z, g_y)`
/// or, without cancellation when `g_z < 0`, to `±(g_y, r − g_z)`, of squared length
/// `2r(r + |g_z|)`; `q = q_y ⊗ q_x` then needs one normalisation, whose square root and division
/// run side by side (Shepperd's method on the axes needs two levels of them).
///
/// Range: the product of the squared lengths lies in `[4n²r², 16n²r²]`, and it is formed as
/// `((4·b)·n)·a` (`b = r(r + |g_z|)`, `a = n + r`), whose partial products stay within those
/// bounds (up to a factor 2 below), so nothing overflows or loses precision while `16n²r²` is
/// finite, `4n²r²` normal and `r²` itself normal. Otherwise (a gravity vector beyond
/// ≈ `10^±77` units, or a roll axis whose `r²` is subnormal) `g` is scaled to unit length
/// first; where roll is then still not defined (`r² = 0`, or below the smallest normal float:
/// pitch within ≈ 1e-154 rad of ±90° in f64) roll is taken as zero. ([`zero_yaw_axes`], and so
/// `roll()`, take it as zero only where `r = 0`: in the sliver between, the two differ in roll,
/// which is meaningless there.)
#[inline(always)]
pub(crate) fn zero_yaw_quaternion<T: Real>(g: &Vector3<T>) -> Quaternion<T> {
    let in_range = |n2: T, r2: T| {
        let bound = n2 * r2;
        r2 >= T::MIN_POSITIVE
            && T::lit(4.0) * bound >= T::MIN_POSITIVE
            && (T::lit(16.0) * bound).is_finite()
    };
    let squares = |g: &Vector3<T>| (g.norm_squared(), g.y * g.y + g.z * g.z);
    let (mut n2, mut r2) = squares(g);
    let mut g = *g;
    if !in_range(n2, r2) {
        g = unit(&g);
        (n2, r2) = squares(&g);
    }
    let roll_defined = in_range(n2, r2);
    let (n, r) = (n2.sqrt(), r2.sqrt());
    let (a0, a1) = (n + r, -g.x);
    let (b0, b1, b2) = if !roll_defined {
        (T::one(), T::zero(), T::lit(0.5))
    } else if g.z >= T::zero() {
        (r + g.z, g.y, r * (r + g.z))
    } else {
        (g.y, r - g.z, r * (r - g.z))
    };
    let s = inverse_sqrt(T::lit(4.0) * b2 * n * a0);
    let (a0, a1) = (a0 * s, a1 * s);
    Quaternion::new(a0 * b0, a0 * b1, a1 * b0, -(a1 * b1))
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
        let a = horizontal_axes(&g, &m, [0.0, 1.0]).expect("well defined");
        assert!(orthonormal(&a));
        assert!((a.north - Vector3::x()).norm() < 1e-12 && (a.east - Vector3::y()).norm() < 1e-12);
        // tilted, then both scaled to 10⁻⁷⁹ (valid inputs; ‖g × m‖² would be subnormal): the
        // same axes
        let (g, m) = (Vector3::new(3.0, -2.0, 9.0), Vector3::new(20.0, 5.0, 30.0));
        let tiny = horizontal_axes(&(g * 1e-79), &(m * 1e-79), [0.0, 1.0]).expect("well defined");
        let normal = horizontal_axes(&g, &m, [0.0, 1.0]).expect("well defined");
        assert!(orthonormal(&tiny) && (tiny.north - normal.north).norm() < 1e-12);
        // a gravity estimate far below any valid measurement (subnormal squares): finite axes
        let finite = |a: Axes<f64>| {
            [a.north, a.east, a.down]
                .iter()
                .all(|v| v.iter().all(|c| c.is_finite()))
        };
        assert!(horizontal_axes(&(g * 1e-160), &m, [0.0, 1.0]).is_some_and(finite));
        // a horizontal field below the smallest valid measurement: None, never infinite axes
        assert!(horizontal_axes(&g, &(m * 1e-160), [0.0, 1.0]).is_none());
        // a vertical field: None
        assert!(horizontal_axes(&g, &(g * 4.0), [0.0, 1.0]).is_none());
        // a field within a few ε of the vertical: orthonormal axes or None
        for offset in [1e-15, 1e-14, 3e-14, 1e-13, 1e-12, 1e-9, 1e-6] {
            for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                let near = g * 4.0 + axis * offset;
                let axes = horizontal_axes(&g, &near, [0.3f64.sin(), 0.3f64.cos()]);
                assert!(axes.is_none_or(|a| orthonormal(&a)), "offset {offset:e}");
            }
        }
    }

    /// `Quaternion::from_rotation_matrix` of the zero-yaw axes (the definition) in `frame`.
    fn from_axes(g: &Vector3<f64>, frame: NavigationFrame) -> Quaternion<f64> {
        Quaternion::from_rotation_matrix(&frame.matrix(&zero_yaw_axes(g)))
    }

    #[test]
    fn zero_yaw_quaternion_is_the_rotation_of_the_zero_yaw_axes() {
        let degrees = [
            -180.0, -179.99, -135.0, -90.0, -30.0, -1e-9, 0.0, 1e-9, 45.0, 90.0, 150.0, 179.99,
        ];
        let pitches = [-90.0, -89.999, -60.0, -10.0, 0.0, 20.0, 89.999, 90.0];
        for scale in [1e-150, 1e-80, 1e-3, 9.81, 1e80, 1e150, 1.3e154] {
            for roll in degrees {
                for pitch in pitches {
                    let (r, p) = (f64::to_radians(roll), f64::to_radians(pitch));
                    // body-axes down of Ry(pitch)·Rx(roll)
                    let d = Vector3::new(-p.sin(), r.sin() * p.cos(), r.cos() * p.cos());
                    let g = d * scale;
                    for (frame, down) in [(NavigationFrame::Ned, 1.0), (NavigationFrame::Enu, -1.0)]
                    {
                        let q = frame.express(zero_yaw_quaternion(&g));
                        let expected = from_axes(&g, frame);
                        // the axes lose roll where g_y² + g_z² underflows (pitch within
                        // ≈ 1e-17 rad of ±90° at scale 1e-150): there only the tilt is compared
                        let axes_exact = g.y * g.y + g.z * g.z >= f64::MIN_POSITIVE
                            || (g.y == 0.0 && g.z == 0.0);
                        let v = q.rotate([d.x, d.y, d.z]);
                        let ok = (!axes_exact || q.angle_to(&expected) < 1e-12)
                            && (v[0].abs() + v[1].abs() + (v[2] - down).abs()) < 1e-14
                            && (q.norm() - 1.0).abs() < 1e-14
                            && q.w >= 0.0;
                        assert!(
                            ok,
                            "{scale:e} {roll} {pitch} {frame:?}: {q:?} vs {expected:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn zero_yaw_quaternion_by_hand() {
        let q = |g: [f64; 3], frame: NavigationFrame| {
            let q = frame.express(zero_yaw_quaternion(&Vector3::from(g)));
            [q.w, q.x, q.y, q.z]
        };
        let s = core::f64::consts::FRAC_1_SQRT_2;
        let close = |a: [f64; 4], b: [f64; 4]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        // level: the identity in NED; in ENU the 180° turn about (1, 1, 0)/√2
        assert!(close(
            q([0.0, 0.0, 9.81], NavigationFrame::Ned),
            [1.0, 0.0, 0.0, 0.0]
        ));
        assert!(close(
            q([0.0, 0.0, 9.81], NavigationFrame::Enu),
            [0.0, s, s, 0.0]
        ));
        // upside down (roll 180°): (0, 1, 0, 0)
        assert!(close(
            q([0.0, 0.0, -9.81], NavigationFrame::Ned),
            [0.0, 1.0, 0.0, 0.0]
        ));
        // right wing down (roll 90°): gravity along body +y
        assert!(close(
            q([0.0, 9.81, 0.0], NavigationFrame::Ned),
            [s, s, 0.0, 0.0]
        ));
        // nose down (pitch −90°, roll undefined and taken as 0): gravity along body +x
        assert!(close(
            q([9.81, 0.0, 0.0], NavigationFrame::Ned),
            [s, 0.0, -s, 0.0]
        ));
        // nose up 90° minus 1e-200 rad: roll undefined in floats, also 0
        assert!(close(
            q([-9.81, 0.0, 9.81e-200], NavigationFrame::Ned),
            [s, 0.0, s, 0.0]
        ));
        // nose down, at the largest valid magnitudes and with a subnormal r²: still unit
        // quaternions of the same attitude
        for g in [
            [1e154, 0.0, 0.1],
            [1.3e154, 0.0, 1e-3],
            [1e10, 0.0, 3e-162],
            [300.0, 1e-157, 1e-157],
        ] {
            assert!(
                close(q(g, NavigationFrame::Ned), [s, 0.0, -s, 0.0]),
                "{g:?}"
            );
        }
        let q32 = zero_yaw_quaternion(&Vector3::new(1e19f32, 0.0, 0.1));
        let q32 = [q32.w, q32.x, q32.y, q32.z];
        let expected = [s as f32, 0.0, -s as f32, 0.0];
        assert!(
            q32.iter().zip(expected).all(|(a, b)| (a - b).abs() < 1e-6),
            "{q32:?}"
        );
    }
}
