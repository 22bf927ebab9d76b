//! Conversions between the public `[T; 3]` arrays and nalgebra's fixed-size types, and the
//! small products of the hot path written out.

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

/// Entry `(i, j)` of `A·Bᵀ`: row `i` of `a` times row `j` of `b`.
#[inline(always)]
fn row_product<T: Real>(a: &Matrix3<T>, i: usize, b: &Matrix3<T>, j: usize) -> T {
    a[(i, 0)] * b[(j, 0)] + a[(i, 1)] * b[(j, 1)] + a[(i, 2)] * b[(j, 2)]
}

/// `A·Bᵀ`, written out entry by entry: at opt-level "s" nalgebra's generic product stays a loop
/// (on a Cortex-M4 about 210 instructions per stage and sample, docs/speed.md).
#[inline(always)]
pub(crate) fn product_transposed<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let e = |i, j| row_product(a, i, b, j);
    Matrix3::new(
        e(0, 0),
        e(0, 1),
        e(0, 2),
        e(1, 0),
        e(1, 1),
        e(1, 2),
        e(2, 0),
        e(2, 1),
        e(2, 2),
    )
}

/// `A·Bᵀ` when the product is known to be symmetric: its upper triangle, mirrored (half the
/// work of a full product, and exactly symmetric).
#[inline(always)]
pub(crate) fn symmetric_product<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let e = |i, j| row_product(a, i, b, j);
    let (p01, p02, p12) = (e(0, 1), e(0, 2), e(1, 2));
    Matrix3::new(e(0, 0), p01, p02, p01, e(1, 1), p12, p02, p12, e(2, 2))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_out_products_match_nalgebra() {
        let a = Matrix3::new(0.3, -1.2, 2.5, 4.0, 0.7, -0.1, -3.3, 1.9, 0.05);
        let b = Matrix3::new(1.1, 0.2, -0.4, 0.2, 2.2, 0.6, -0.4, 0.6, 3.3);
        let v = Vector3::new(-0.8, 1.5, 9.81);
        // b is symmetric: a·bᵀ = a·b, and a·b·aᵀ is symmetric, which the symmetric product gives
        assert_eq!(product_transposed(&a, &b), a * b.transpose());
        assert_eq!(product_transposed(&a, &b), a * b);
        let abat = a * b * a.transpose();
        assert!((symmetric_product(&(a * b), &a) - abat).norm() < 1e-12 * abat.norm());
        assert_eq!(product(&a, &v), a * v);
    }
}
