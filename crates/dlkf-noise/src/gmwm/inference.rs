//! Asymptotic parameter intervals and goodness of fit (method-notes §5.3).
//!
//! With `A = ∂ν/∂θ` (numerical central differences in transformed space, then the chain rule),
//! the weight `Ω`, and `V = cov(ν̂)`: `B = (AᵀΩA)⁻¹ AᵀΩ`, `Ψ = B V Bᵀ`, `SE = √diag Ψ`, and the
//! two-sided 95% interval is `θ̂ ± 1.96 SE` (a genuine two-sided z, unlike gmwm's 1.645).
//!
//! `V` comes from [`super::covariance`].
//!
//! The goodness-of-fit statistic is `(ν̂ − ν(θ̂))ᵀ V⁻¹ (ν̂ − ν(θ̂))`, compared with a
//! chi-square law of `J − p` degrees of freedom.

use super::transform::jacobian_diagonal;
use nalgebra::{DMatrix, DVector};

/// z of a two-sided 95% normal interval.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Step in transformed space for numerical derivatives.
const STEP: f64 = 1e-4;

/// `∂ν_j/∂u_k` by central differences.
fn jacobian_u(nu: &dyn Fn(&[f64]) -> Vec<f64>, u: &[f64], scales: usize) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(scales, u.len());
    for k in 0..u.len() {
        let mut up = u.to_vec();
        let mut down = u.to_vec();
        up[k] += STEP;
        down[k] -= STEP;
        let (hi, lo) = (nu(&up), nu(&down));
        for j in 0..scales {
            a[(j, k)] = (hi[j] - lo[j]) / (2.0 * STEP);
        }
    }
    a
}

/// Relative size below which a diagonal entry of `AᵀΩA` marks a parameter the data do not inform.
const UNINFORMED: f64 = 1e-14;

/// Covariance `Ψ` of the natural parameters. Parameters whose column of `A` is negligible
/// (relative information below 1e-14, e.g. φ pinned at its bound) are left out of the inversion
/// and get NaN rows/columns; `None` if the rest is still singular.
pub(crate) fn parameter_covariance(
    nu: &dyn Fn(&[f64]) -> Vec<f64>,
    u: &[f64],
    mask: &[bool],
    omega: &[f64],
    v: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let a_full = jacobian_u(nu, u, omega.len());
    let w = DMatrix::from_diagonal(&DVector::from_column_slice(omega));
    let info = a_full.transpose() * &w * &a_full;
    let largest = info.diagonal().max();
    let keep: Vec<usize> = (0..u.len())
        .filter(|&k| info[(k, k)] > UNINFORMED * largest)
        .collect();
    let a = a_full.select_columns(&keep);
    let at_w = a.transpose() * &w;
    let b = (&at_w * &a).try_inverse()? * at_w;
    let psi_kept = &b * v * b.transpose();
    let d = jacobian_diagonal(u, mask);
    let mut psi = DMatrix::from_element(u.len(), u.len(), f64::NAN);
    for (r, &i) in keep.iter().enumerate() {
        for (c, &j) in keep.iter().enumerate() {
            psi[(i, j)] = d[i] * psi_kept[(r, c)] * d[j];
        }
    }
    psi_kept.iter().all(|x| x.is_finite()).then_some(psi)
}

/// `(ν̂ − ν)ᵀ V⁻¹ (ν̂ − ν)`, or `None` if V is singular or the statistic is not finite.
pub(crate) fn chi_square_statistic(
    empirical: &[f64],
    fitted: &[f64],
    v: &DMatrix<f64>,
) -> Option<f64> {
    let r = DVector::from_iterator(
        empirical.len(),
        empirical.iter().zip(fitted).map(|(e, f)| e - f),
    );
    let vi = v.clone().try_inverse()?;
    Some((r.transpose() * vi * &r)[(0, 0)]).filter(|x| x.is_finite())
}
