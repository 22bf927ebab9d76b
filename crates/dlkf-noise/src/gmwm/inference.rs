//! Asymptotic parameter intervals and goodness of fit (method-notes §5.3).
//!
//! With `A = ∂ν/∂θ` (numerical central differences in transformed space, then the chain rule),
//! the weight `Ω`, and `V = cov(ν̂)`: `B = (AᵀΩA)⁻¹ AᵀΩ`, `Ψ = B V Bᵀ`, `SE = √diag Ψ`, and the
//! two-sided 95% interval is `θ̂ ± 1.96 SE` (a genuine two-sided z, unlike gmwm's 1.645).
//!
//! `V` comes from [`super::covariance`].
//!
//! # Goodness of fit
//! The residual `r = ν̂ − ν(θ̂)` of the fit is, to first order, `(I − AB)(ν̂ − ν(θ₀))`, so its
//! covariance is `Σ = (I − AB) V (I − AB)ᵀ`, of rank `J − p` (`AB` is the Ω-orthogonal projector
//! onto the columns of `A`). The statistic is `rᵀ Σ⁺ r` on `rank Σ` degrees of freedom
//! ([`residual_chi_square`]). Unlike `rᵀ V⁻¹ r` it does not assume that `Ω` is the efficient
//! weight `V⁻¹`: with Ω = V⁻¹ the two are equal (Hansen's J), with the "eta3" Ω of a model with a
//! drift `rᵀ V⁻¹ r` rejected a true `wn + dr` model in 62 % of the records (docs/noise.md).

use super::transform::jacobian_diagonal;
use nalgebra::{DMatrix, DVector};

/// z of a two-sided 95% normal interval.
pub const Z_95: f64 = 1.959_963_984_540_054;

/// Step in transformed space for numerical derivatives.
const STEP: f64 = 1e-4;

/// `A = ∂ν/∂u` at `u` (J × p, transformed parameters) by central differences.
pub(crate) fn jacobian(nu: &dyn Fn(&[f64]) -> Vec<f64>, u: &[f64], scales: usize) -> DMatrix<f64> {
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

/// The parameters the data inform: those whose diagonal entry of `AᵀΩA` exceeds 1e-14 of the
/// largest one (not, e.g., a φ pinned at its bound).
pub(crate) fn informed(a: &DMatrix<f64>, omega: &[f64]) -> Vec<usize> {
    let info: Vec<f64> = (0..a.ncols())
        .map(|k| a.column(k).iter().zip(omega).map(|(x, w)| w * x * x).sum())
        .collect();
    let largest = info.iter().fold(0.0_f64, |m, &x| m.max(x));
    (0..a.ncols())
        .filter(|&k| info[k] > UNINFORMED * largest)
        .collect()
}

/// Covariance `Ψ` of the natural parameters from `A = ∂ν/∂u` ([`jacobian`]). Only the
/// parameters `keep` (those [`informed`]) enter the inversion, the others get NaN rows/columns;
/// `None` if the kept ones are still singular.
pub(crate) fn parameter_covariance(
    a_full: &DMatrix<f64>,
    keep: &[usize],
    u: &[f64],
    mask: &[bool],
    omega: &[f64],
    v: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let w = DMatrix::from_diagonal(&DVector::from_column_slice(omega));
    let a = a_full.select_columns(keep);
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

/// Relative size (to the largest) below which a singular value of the column-normalised
/// `Ω^½ A` counts as zero: the central differences give `A` to about 1e-9 of its columns'
/// norms (truncation `STEP²/6`, roundoff `ε/STEP`), so a direction below 1e-8 is not resolved.
const COLLINEAR: f64 = 1e-8;

/// A singular value of the whitened residual projector `Q` counts toward the rank when above
/// this; a nonzero singular value of a projector is ≥ 1, so ½ separates them from the zeros.
const RANK_CUT: f64 = 0.5;

/// The zero singular values of `Q` must come out below this (they are rounding errors, about
/// `ε ‖Q‖ κ(L)`); a singular value between it and [`RANK_CUT`] means the decomposition cannot
/// be trusted (a very oblique projector or an ill-conditioned V) and no statistic is given.
const ZERO_CUT: f64 = 1e-6;

/// The thin SVD `x = U S Vᵀ` (nalgebra's): the left singular vectors (columns of `U`) with their
/// singular values, `None` unless finite.
fn left_singular(x: DMatrix<f64>) -> Option<Vec<(DVector<f64>, f64)>> {
    let svd = x.svd(true, false);
    let u = svd.u?;
    let pairs: Vec<(DVector<f64>, f64)> = u
        .column_iter()
        .zip(svd.singular_values.iter())
        .map(|(c, s)| (c.into_owned(), *s))
        .collect();
    pairs
        .iter()
        .all(|(c, s)| s.is_finite() && c.iter().all(|x| x.is_finite()))
        .then_some(pairs)
}

/// `(rᵀ Σ⁺ r, rank Σ)` for the fit's residual `r = ν̂ − ν(θ̂)`, with `Σ = (I − AB) V (I − AB)ᵀ`,
/// `B = (AᵀΩA)⁻¹AᵀΩ`, `a` the J × p Jacobian of the informed parameters (any column scaling:
/// `AB` depends only on their span) and `omega` the diagonal of Ω.
///
/// Computation, in units that make it scale-free:
/// 1. rescale by `D = diag(V)^−½`: `V → DVD` (the correlation matrix), `r → Dr`, `A → DA`,
///    `Ω → D⁻¹ΩD⁻¹` (`AB → D AB D⁻¹`, the statistic does not change);
/// 2. `AB = Ω^−½ P Ω^½` with `P = U Uᵀ` the orthogonal projector onto the columns of `Ω^½A`
///    (SVD of it with columns normalised; directions below [`COLLINEAR`] are dropped, so
///    `p_eff = rank(Ω^½A)`);
/// 3. whiten with the Cholesky factor `V = LLᵀ`: `y = L⁻¹r`, `Q = L⁻¹(I − AB)L`, so that
///    `L⁻¹ΣL⁻ᵀ = QQᵀ`. `Q` is a projector (oblique unless Ω ∝ V⁻¹), hence its singular values
///    are exactly 0 (p_eff of them) or ≥ 1: `rank Σ` is the number above [`RANK_CUT`] = ½, and
///    every other one must lie below [`ZERO_CUT`] = 1e-6 and the rank must be `J − p_eff`;
/// 4. with `Q = Σ_k s_k u_k w_kᵀ` (SVD): `rᵀΣ⁺r = Σ_{s_k > ½} (u_kᵀ y)² / s_k²` (for `r` in the range
///    of Σ, which the fit's stationarity `AᵀΩr = 0` ensures, this equals `rᵀΣ⁻r` for any
///    generalised inverse and so does not depend on the scaling; the part of `r` outside the
///    range, an optimiser's unfinished step, is left out).
///
/// `None` when `rank Σ = 0` (p ≥ J), for non-finite input, a V that is not positive definite, a
/// non-positive weight, or when the singular values do not separate as above.
pub(crate) fn residual_chi_square(
    r: &[f64],
    a: &DMatrix<f64>,
    omega: &[f64],
    v: &DMatrix<f64>,
) -> Option<(f64, usize)> {
    let j = r.len();
    if j == 0 || a.nrows() != j || omega.len() != j || v.shape() != (j, j) {
        return None;
    }
    let finite = |m: &DMatrix<f64>| m.iter().all(|x| x.is_finite());
    if !finite(a) || !finite(v) || r.iter().chain(omega).any(|x| !x.is_finite()) {
        return None;
    }
    if omega.iter().any(|&w| w <= 0.0) || (0..j).any(|i| v[(i, i)] <= 0.0) {
        return None;
    }
    let d: Vec<f64> = (0..j).map(|i| 1.0 / v[(i, i)].sqrt()).collect();
    let vs = DMatrix::from_fn(j, j, |i, k| d[i] * v[(i, k)] * d[k]);
    let rs = DVector::from_fn(j, |i, _| d[i] * r[i]);
    // √ of the rescaled weight ω_i V_ii
    let sw: Vec<f64> = (0..j).map(|i| (omega[i] * v[(i, i)]).sqrt()).collect();
    if sw.iter().any(|x| !x.is_finite() || *x <= 0.0) {
        return None;
    }
    // Ω^½ A in rescaled units, columns normalised
    let mut g = DMatrix::from_fn(j, a.ncols(), |i, k| sw[i] * d[i] * a[(i, k)]);
    let mut kept = Vec::new();
    for k in 0..g.ncols() {
        let norm = g.column(k).norm();
        if norm > 0.0 && norm.is_finite() {
            g.column_mut(k).unscale_mut(norm);
            kept.push(k);
        }
    }
    let g = g.select_columns(&kept);
    let mut projector = DMatrix::zeros(j, j);
    let mut p_eff = 0;
    if g.ncols() > 0 {
        // the left singular vectors of G above COLLINEAR × the largest span col(G)
        let pairs = left_singular(g)?;
        let s_max = pairs.iter().fold(0.0_f64, |m, (_, s)| m.max(*s));
        for (u, s) in &pairs {
            if *s > COLLINEAR * s_max {
                projector += u * u.transpose();
                p_eff += 1;
            }
        }
    }
    if p_eff >= j {
        return None;
    }
    // I − AB = I − Ω^−½ P Ω^½
    let m = DMatrix::from_fn(j, j, |i, k| {
        let ab = projector[(i, k)] * sw[k] / sw[i];
        if i == k {
            1.0 - ab
        } else {
            -ab
        }
    });
    let chol = vs.cholesky()?;
    let l = chol.l();
    let y = l.solve_lower_triangular(&rs)?;
    let q = l.solve_lower_triangular(&(m * &l))?;
    if !finite(&q) || y.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut statistic = 0.0;
    let mut rank = 0;
    for (u, s) in left_singular(q)? {
        if s > RANK_CUT {
            statistic += u.dot(&y).powi(2) / (s * s);
            rank += 1;
        } else if s >= ZERO_CUT {
            return None;
        }
    }
    (rank == j - p_eff && rank > 0 && statistic.is_finite()).then_some((statistic, rank))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(I − AB) z`, a residual the fit could leave (`AᵀΩr = 0`).
    fn project(a: &DMatrix<f64>, omega: &[f64], z: &DVector<f64>) -> DVector<f64> {
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(omega));
        let b = (a.transpose() * &w * a).try_inverse().unwrap() * a.transpose() * &w;
        z - a * (b * z)
    }

    fn close(x: f64, y: f64, tol: f64) -> bool {
        (x - y).abs() <= tol * y.abs().max(1e-300)
    }

    /// A correlated, positive definite V with diagonal `scale²`.
    fn correlated(scale: &[f64]) -> DMatrix<f64> {
        let j = scale.len();
        DMatrix::from_fn(j, j, |i, k| {
            let rho = 0.6_f64.powi((i as i32 - k as i32).abs());
            rho * scale[i] * scale[k]
        })
    }

    /// Two scales, one parameter, `A = (1, 1)ᵀ`, `V = I`, `Ω = diag(1, w)`: the fit's residual is
    /// `t (w, −1)` and `Σ = 2/(1 + w)² (w, −1)(w, −1)ᵀ`, so `rᵀΣ⁺r = t² (1 + w)² / 2` on 1 dof —
    /// by hand, for weights down to the 1e-8 of a drift-dominated scale.
    #[test]
    fn oblique_two_scale_case_by_hand() {
        let a = DMatrix::from_column_slice(2, 1, &[1.0, 1.0]);
        let v = DMatrix::identity(2, 2);
        for w in [1.0, 1e-4, 1e-8, 1e4] {
            let t = 0.3;
            let r = [t * w, -t];
            let (x, rank) = residual_chi_square(&r, &a, &[1.0, w], &v).unwrap();
            assert_eq!(rank, 1);
            let expected = t * t * (1.0 + w).powi(2) / 2.0;
            assert!(close(x, expected, 1e-9), "w = {w}: {x} vs {expected}");
        }
    }

    /// With the efficient weight Ω = V⁻¹ (a diagonal V here) Σ is V's orthogonal complement of
    /// the model's directions and `rᵀΣ⁺r = rᵀV⁻¹r` (Hansen's J), on J − p dof, whatever the
    /// units of the scales (variances from 1e-40 to 1e40).
    #[test]
    fn efficient_weight_gives_r_v_inverse_r() {
        let scale = [1e-20, 1e-8, 1.0, 1e5, 1e20];
        let v = DMatrix::from_diagonal(&DVector::from_iterator(5, scale.iter().map(|s| s * s)));
        let omega: Vec<f64> = scale.iter().map(|s| 1.0 / (s * s)).collect();
        // columns ν-like: a 1/τ and a τ² shape, in the scales' units
        let a = DMatrix::from_fn(5, 2, |i, k| {
            let tau = (2 << i) as f64;
            scale[i] * if k == 0 { 1.0 / tau } else { tau * tau * 0.1 }
        });
        let z = DVector::from_fn(5, |i, _| scale[i] * [0.7, -1.2, 0.4, 2.0, -0.9][i]);
        let r = project(&a, &omega, &z);
        let direct: f64 = (0..5).map(|i| r[i] * r[i] * omega[i]).sum();
        let (x, rank) = residual_chi_square(r.as_slice(), &a, &omega, &v).unwrap();
        assert_eq!(rank, 3);
        assert!(close(x, direct, 1e-8), "{x} vs {direct}");
    }

    /// An oblique case (Ω far from V⁻¹, correlated V): the statistic agrees with the direct
    /// `rᵀΣ⁺r` (Σ's eigen-decomposition, well-scaled units), does not change when the scales'
    /// units change by 1e±15, and ignores a part of `r` along `VΩA` (outside Σ's range, what an
    /// unfinished optimiser step leaves).
    #[test]
    fn oblique_case_matches_the_direct_pseudo_inverse_in_any_units() {
        let j = 6;
        let v = correlated(&[1.0; 6]);
        let omega = [1.0, 0.5, 2.0, 1e-3, 1e-6, 1e-8];
        let a = DMatrix::from_fn(j, 2, |i, k| {
            let tau = (2 << i) as f64;
            if k == 0 {
                1.0 / tau
            } else {
                tau * tau / 4096.0
            }
        });
        let z = DVector::from_column_slice(&[0.7, -1.2, 0.4, 2.0, -0.9, 1.1]);
        let r = project(&a, &omega, &z);
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(&omega));
        let b = (a.transpose() * &w * &a).try_inverse().unwrap() * a.transpose() * &w;
        let m = DMatrix::identity(j, j) - &a * b;
        let sigma = &m * &v * m.transpose();
        let eig = sigma.symmetric_eigen();
        let top = eig.eigenvalues.max();
        let direct: f64 = (0..j)
            .filter(|&k| eig.eigenvalues[k] > 1e-10 * top)
            .map(|k| eig.eigenvectors.column(k).dot(&r).powi(2) / eig.eigenvalues[k])
            .sum();
        let (x, rank) = residual_chi_square(r.as_slice(), &a, &omega, &v).unwrap();
        assert_eq!(rank, 4);
        assert!(close(x, direct, 1e-7), "{x} vs {direct}");
        // units: scale i multiplied by d_i
        let d = [1e-15, 1e-3, 1.0, 1e4, 1e9, 1e15];
        let dm = DMatrix::from_diagonal(&DVector::from_column_slice(&d));
        let omega_d: Vec<f64> = (0..j).map(|i| omega[i] / (d[i] * d[i])).collect();
        let (xd, rank_d) = residual_chi_square(
            (&dm * &r).as_slice(),
            &(&dm * &a),
            &omega_d,
            &(&dm * &v * &dm),
        )
        .unwrap();
        assert_eq!(rank_d, 4);
        assert!(close(xd, x, 1e-7), "{xd} vs {x}");
        // a step the optimiser did not finish: r + VΩA c
        let off = &r + &v * &w * &a * DVector::from_column_slice(&[0.3, -0.2]);
        let (xo, _) = residual_chi_square(off.as_slice(), &a, &omega, &v).unwrap();
        assert!(close(xo, x, 1e-7), "{xo} vs {x}");
    }

    /// The rank follows the informed directions: a repeated column counts once, a zero column
    /// not at all.
    #[test]
    fn rank_counts_independent_columns_only() {
        let j = 5;
        let v = correlated(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        let omega = [1.0, 0.25, 0.1, 0.06, 0.04];
        let col = |i: usize| 1.0 / (1 + i) as f64;
        let a1 = DMatrix::from_fn(j, 1, |i, _| col(i));
        let a3 = DMatrix::from_fn(j, 3, |i, k| if k == 2 { 0.0 } else { col(i) });
        let z = DVector::from_column_slice(&[0.5, -1.0, 2.0, 0.3, -0.7]);
        let r = project(&a1, &omega, &z);
        let (x1, rank1) = residual_chi_square(r.as_slice(), &a1, &omega, &v).unwrap();
        let (x3, rank3) = residual_chi_square(r.as_slice(), &a3, &omega, &v).unwrap();
        assert_eq!((rank1, rank3), (4, 4));
        assert!(close(x3, x1, 1e-9), "{x3} vs {x1}");
    }

    /// No statistic (and no panic) for p ≥ J, a V that is not positive definite, a non-positive
    /// weight, non-finite input or mismatched sizes.
    #[test]
    fn degenerate_inputs_give_none() {
        let v = correlated(&[1.0; 3]);
        let omega = [1.0; 3];
        let r = [0.1, -0.2, 0.1];
        let full = DMatrix::from_fn(3, 3, |i, k| ((i + 1) as f64).powi(k as i32));
        assert!(residual_chi_square(&r, &full, &omega, &v).is_none());
        let wide = DMatrix::from_fn(3, 4, |i, k| ((i + 1) as f64).powi(k as i32));
        assert!(residual_chi_square(&r, &wide, &omega, &v).is_none());
        let a = DMatrix::from_column_slice(3, 1, &[1.0, 0.5, 0.25]);
        assert!(residual_chi_square(&r, &a, &omega, &v).is_some());
        let mut indefinite = v.clone();
        indefinite[(0, 1)] = 2.0;
        indefinite[(1, 0)] = 2.0;
        assert!(residual_chi_square(&r, &a, &omega, &indefinite).is_none());
        assert!(residual_chi_square(&r, &a, &omega, &DMatrix::zeros(3, 3)).is_none());
        assert!(residual_chi_square(&r, &a, &[1.0, 0.0, 1.0], &v).is_none());
        assert!(residual_chi_square(&r, &a, &[1.0, -1.0, 1.0], &v).is_none());
        assert!(residual_chi_square(&[0.1, f64::NAN, 0.1], &a, &omega, &v).is_none());
        let mut inf = v.clone();
        inf[(2, 2)] = f64::INFINITY;
        assert!(residual_chi_square(&r, &a, &omega, &inf).is_none());
        assert!(residual_chi_square(&r[..2], &a, &omega, &v).is_none());
        assert!(
            residual_chi_square(&[], &DMatrix::zeros(0, 0), &[], &DMatrix::zeros(0, 0)).is_none()
        );
        // no parameters at all: rᵀV⁻¹r on J dof
        let none = DMatrix::zeros(3, 0);
        let (x, rank) = residual_chi_square(&r, &none, &omega, &v).unwrap();
        let direct = (DVector::from_column_slice(&r).transpose()
            * v.clone().try_inverse().unwrap()
            * DVector::from_column_slice(&r))[(0, 0)];
        assert_eq!(rank, 3);
        assert!(close(x, direct, 1e-12));
    }
}
