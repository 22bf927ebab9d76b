//! One 3-state linear Kalman filter tracking a navigation-fixed vector in body axes
//! (paper Eqs 10–13 with `H = I`). The gravity stage and the magnetic stage are two of these.

use crate::real::all_finite;
use crate::vector::{from_na, mat_from_na, mat_to_na, skew, to_na, Mat3, Vec3};
use crate::Real;
use nalgebra::{Matrix3, Vector3};

/// The inspectable, restorable state of one stage: the vector estimate and its covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StageState<T> {
    /// The estimated vector in body axes (gravity: m/s², pointing down; field: magnetometer units).
    pub vector: Vec3<T>,
    /// Its error covariance `P` (row-major, symmetric positive definite), units².
    pub covariance: Mat3<T>,
}

/// The transition matrix `Φ = exp(−[ω×]·dt)` of Eq 11 in closed form (Rodrigues):
/// `Φ = I − (sin a/‖ω‖)[ω×] + (2 sin²(a/2)/‖ω‖²)[ω×]²` with `a = ‖ω‖·dt`, and the
/// second-order series `I − [ω×]dt + ½([ω×]dt)²` when `a < 1e-8` (method-notes §1.1).
pub(crate) fn transition<T: Real>(omega: &Vector3<T>, dt: T) -> Matrix3<T> {
    let w = skew(omega);
    let rate = omega.norm();
    let a = rate * dt;
    if a < T::lit(1e-8) {
        let wdt = w * dt;
        return Matrix3::identity() - wdt + wdt * wdt * T::lit(0.5);
    }
    // sin a = 2 sin(a/2) cos(a/2): one sin_cos call for both coefficients; [ω×]² = ωωᵀ − ‖ω‖²I
    let (s, c) = (a * T::lit(0.5)).sin_cos();
    let two_s = T::lit(2.0) * s;
    let w2 = omega * omega.transpose() - Matrix3::identity() * (rate * rate);
    Matrix3::identity() - w * (two_s * c / rate) + w2 * (two_s * s / (rate * rate))
}

/// `Q = scale · L S Lᵀ` with `L = −[x×]` (Eq 17–18) and `S = diag(psd)`, written out
/// (`(L S Lᵀ)₀₀ = z²s₁ + y²s₂`, `(L S Lᵀ)₀₁ = −xy·s₂`, …).
pub(crate) fn process_noise<T: Real>(x: &Vector3<T>, psd: &Vector3<T>, scale: T) -> Matrix3<T> {
    let s = psd * scale;
    let (xx, yy, zz) = (x.x * x.x, x.y * x.y, x.z * x.z);
    let (xy, xz, yz) = (-x.x * x.y * s.z, -x.x * x.z * s.y, -x.y * x.z * s.x);
    Matrix3::new(
        zz * s.y + yy * s.z,
        xy,
        xz,
        xy,
        zz * s.x + xx * s.z,
        yz,
        xz,
        yz,
        yy * s.x + xx * s.y,
    )
}

/// A 3-state linear Kalman filter with `H = I` and `R = r·I`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct VectorKf<T: Real> {
    pub(crate) x: Vector3<T>,
    pub(crate) p: Matrix3<T>,
}

impl<T: Real> VectorKf<T> {
    /// A stage initialised to the measurement `z` with covariance `variance·I`.
    pub(crate) fn new(z: Vector3<T>, variance: T) -> Self {
        Self {
            x: z,
            p: Matrix3::identity() * variance,
        }
    }

    pub(crate) fn from_state(s: &StageState<T>) -> Self {
        Self {
            x: to_na(s.vector),
            p: mat_to_na(&s.covariance),
        }
    }

    pub(crate) fn state(&self) -> StageState<T> {
        StageState {
            vector: from_na(&self.x),
            covariance: mat_from_na(&self.p),
        }
    }

    /// Time update: `x⁻ = Φx`, `P⁻ = ΦPΦᵀ + Q(x̂_{k−1})` (Eq 10, Q evaluated at the previous
    /// posterior, method-notes §1.4). The predicted stage, or `None` if it would not be finite.
    ///
    /// An uncertainty larger than the vector itself carries no information, so when
    /// `tr P⁻ > ‖x‖²` (after a gap of minutes without measurements) `P⁻` is reset to `‖x‖²/3·I`;
    /// this keeps `P⁻ + R` well conditioned for the next update.
    pub(crate) fn predicted(&self, phi: &Matrix3<T>, psd: &Vector3<T>, q_scale: T) -> Option<Self> {
        let q = process_noise(&self.x, psd, q_scale);
        let mut next = Self {
            x: phi * self.x,
            p: phi * self.p * phi.transpose() + q,
        };
        let cap = self.x.norm_squared();
        if next.p.trace() > cap {
            next.p = Matrix3::identity() * (cap / T::lit(3.0));
        }
        (all_finite(next.x.as_slice()) && all_finite(next.p.as_slice())).then_some(next)
    }

    /// Measurement update with `H = I`, `R = r·I` (Eq 13): `K = P⁻(P⁻ + rI)⁻¹`,
    /// `x = x⁻ + K(z − x⁻)`. Because `P⁻` and `P⁻ + rI` commute, `K` is symmetric and the Joseph
    /// form `(I−K)P⁻(I−K)ᵀ + rKKᵀ` equals `(I−K)P⁻ = r·K` exactly; the posterior is taken as
    /// `r·(K + Kᵀ)/2`, which is symmetric and positive definite by construction.
    /// Returns `false` (state unchanged) when `P⁻ + rI` cannot be inverted.
    pub(crate) fn correct(&mut self, z: &Vector3<T>, r: T) -> bool {
        let Some(s_inv) = symmetric_inverse(&(self.p + Matrix3::identity() * r)) else {
            return false;
        };
        let k = self.p * s_inv;
        let x = self.x + k * (z - self.x);
        let p = (k + k.transpose()) * (r * T::lit(0.5));
        if !(all_finite(x.as_slice()) && all_finite(p.as_slice())) {
            return false;
        }
        self.x = x;
        self.p = p;
        true
    }
}

/// The inverse of a symmetric 3×3 matrix by cofactors (6 unique entries), or `None` when its
/// determinant is not positive and finite (an innovation covariance is positive definite).
fn symmetric_inverse<T: Real>(s: &Matrix3<T>) -> Option<Matrix3<T>> {
    let (a, b, c) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (d, e, f) = (s[(1, 1)], s[(1, 2)], s[(2, 2)]);
    let c00 = d * f - e * e;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let det = a * c00 + b * c01 + c * c02;
    if !(det > T::zero() && det.is_finite()) {
        return None;
    }
    let i = T::one() / det;
    let c11 = a * f - c * c;
    let c12 = b * c - a * e;
    let c22 = a * d - b * b;
    Some(Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, c22) * i)
}

/// `true` when `s` is finite and its covariance symmetric (to 1e-6 relative) with a positive
/// diagonal and `|P_ij| ≤ √(P_ii·P_jj)` (necessary for positive semi-definiteness, and robust to
/// the large condition numbers of a long gyro-only propagation).
pub(crate) fn valid_stage_state<T: Real>(s: &StageState<T>) -> bool {
    let p = mat_to_na(&s.covariance);
    let finite = s.vector.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite());
    let symmetric = (p - p.transpose()).norm() <= T::lit(1e-6) * p.norm();
    let bounded = (0..3).all(|r| {
        p[(r, r)] > T::zero()
            && (0..3).all(|c| p[(r, c)] * p[(r, c)] <= p[(r, r)] * p[(c, c)] * T::lit(1.000_001))
    });
    finite && symmetric && bounded
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn process_noise_matches_l_s_lt() {
        let x = Vector3::new(1.5, -2.0, 9.0);
        let psd = Vector3::new(1e-3, 2e-3, 3e-3);
        let l = -skew(&x);
        let expected = l * Matrix3::from_diagonal(&psd) * l.transpose() * 0.01;
        assert!((process_noise(&x, &psd, 0.01) - expected).norm() < 1e-15);
    }

    #[test]
    fn transition_is_the_matrix_exponential() {
        // exp(−[ω×]dt) by its power series, 30 terms
        let w = Vector3::new(0.7, -1.1, 2.3);
        let a = -skew(&w) * 0.37;
        let (mut term, mut sum) = (Matrix3::identity(), Matrix3::identity());
        for k in 1..30 {
            term = term * a / k as f64;
            sum += term;
        }
        assert!((transition(&w, 0.37) - sum).norm() < 1e-14);
        let tiny = Vector3::new(1e-12, 0.0, 0.0);
        assert!(
            (transition(&tiny, 0.01) - (Matrix3::identity() - skew(&tiny) * 0.01)).norm() < 1e-20
        );
    }
}
