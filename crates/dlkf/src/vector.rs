//! Conversions between the public `[T; 3]` arrays and nalgebra's fixed-size types.

use crate::Real;
use nalgebra::{Matrix3, Vector3};

/// A 3-vector as it appears in the public API.
pub type Vec3<T> = [T; 3];

/// A 3×3 matrix as it appears in the public API: row-major, `m[row][column]`.
pub type Mat3<T> = [[T; 3]; 3];

pub(crate) fn to_na<T: Real>(v: Vec3<T>) -> Vector3<T> {
    Vector3::new(v[0], v[1], v[2])
}

pub(crate) fn from_na<T: Real>(v: &Vector3<T>) -> Vec3<T> {
    [v.x, v.y, v.z]
}

pub(crate) fn mat_to_na<T: Real>(m: &Mat3<T>) -> Matrix3<T> {
    Matrix3::from_fn(|r, c| m[r][c])
}

pub(crate) fn mat_from_na<T: Real>(m: &Matrix3<T>) -> Mat3<T> {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// A covariance (symmetric, so row-major and column-major agree) as an nalgebra matrix: the
/// array is taken as nalgebra's column-major storage without reordering. The filter keeps every
/// covariance exactly symmetric; for a restored one that is not, this reads its transpose.
pub(crate) fn cov_to_na<T: Real>(m: &Mat3<T>) -> Matrix3<T> {
    Matrix3::from(*m)
}

/// The inverse of [`cov_to_na`].
pub(crate) fn cov_from_na<T: Real>(m: &Matrix3<T>) -> Mat3<T> {
    (*m).into()
}

/// `m·v`, written out: at opt-level "s" nalgebra's generic product stays a loop (about 100
/// instructions per product on a Cortex-M4, docs/speed.md).
#[inline(always)]
pub(crate) fn product<T: Real>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    let row = |i: usize| m[(i, 0)] * v.x + m[(i, 1)] * v.y + m[(i, 2)] * v.z;
    Vector3::new(row(0), row(1), row(2))
}

/// `v / ‖v‖` with one division (nalgebra's `normalize` divides each component).
pub(crate) fn unit<T: Real>(v: &Vector3<T>) -> Vector3<T> {
    v * (T::one() / v.norm())
}

/// [`unit`] with the square root and the division side by side ([`inverse_sqrt`]), for the
/// estimate's dependent path; a vector whose squared norm is subnormal takes [`unit`] on a
/// branch kept out of line (a select would wait for both).
#[inline(always)]
pub(crate) fn unit_fast<T: Real>(v: &Vector3<T>) -> Vector3<T> {
    let n2 = v.norm_squared();
    if n2 >= T::MIN_POSITIVE {
        v * inverse_sqrt(n2)
    } else {
        unit_of_tiny(v)
    }
}

#[cold]
#[inline(never)]
fn unit_of_tiny<T: Real>(v: &Vector3<T>) -> Vector3<T> {
    unit(v)
}

/// `1/√x` as `√x · (1/x)`: the square root and the division do not wait for each other, which
/// shortens the chain of dependent operations that produces an estimate (each is ≈ 15 cycles).
/// Only for a normal `x` (`≥ T::MIN_POSITIVE`): the reciprocal of a subnormal one overflows.
#[inline(always)]
pub(crate) fn inverse_sqrt<T: Real>(x: T) -> T {
    x.sqrt() * (T::one() / x)
}

/// The skew-symmetric cross-product matrix `[v×]`, so that `[v×] u = v × u`.
pub(crate) fn skew<T: Real>(v: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -v.z, v.y, v.z, z, -v.x, -v.y, v.x, z)
}
