//! Chi-square confidence intervals for variance estimates.

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// Two-sided `1 - alpha` interval for a variance estimate `v` whose sampling distribution is
/// approximated by `v * chi2(dof) / dof`: `(dof v / chi2_{1-alpha/2}, dof v / chi2_{alpha/2})`.
/// `dof` must be positive and `alpha` in (0, 1) (checked by the callers).
pub(crate) fn chi_square_interval(v: f64, dof: f64, alpha: f64) -> (f64, f64) {
    // ChiSquared::new only fails for non-positive or NaN dof, which callers exclude.
    let chi = ChiSquared::new(dof).expect("positive degrees of freedom");
    let upper_q = chi.inverse_cdf(1.0 - alpha / 2.0);
    let lower_q = chi.inverse_cdf(alpha / 2.0);
    (dof * v / upper_q, dof * v / lower_q)
}

/// Upper tail probability `P(chi2(dof) > x)`, `None` for `dof <= 0`.
pub(crate) fn chi_square_sf(x: f64, dof: f64) -> Option<f64> {
    if dof <= 0.0 {
        return None;
    }
    ChiSquared::new(dof).ok().map(|c| c.sf(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_matches_tabulated_quantiles() {
        // chi2_{0.975}(10) = 20.4832, chi2_{0.025}(10) = 3.24697 (standard tables).
        let (lo, hi) = chi_square_interval(1.0, 10.0, 0.05);
        assert!((lo - 10.0 / 20.4832).abs() < 1e-4);
        assert!((hi - 10.0 / 3.24697).abs() < 1e-4);
    }

    #[test]
    fn large_dof_interval_is_close_to_normal_approximation() {
        let dof = 5e5;
        let (lo, hi) = chi_square_interval(1.0, dof, 0.05);
        let half = 1.959964 * (2.0 / dof).sqrt();
        assert!((lo - (1.0 - half)).abs() < 1e-4, "{lo}");
        assert!((hi - (1.0 + half)).abs() < 1e-4, "{hi}");
    }
}
