//! Haar MODWT wavelet variance at dyadic scales with the "eta3" chi-square intervals.
//!
//! Scale labels follow the gmwm convention: level `j = 1..J` has the full Haar filter width
//! `τ_j = 2^j` samples (averaging half-width `2^{j−1}`). The non-boundary coefficients are
//! `W_{j,t} = (1/τ_j) (Σ_{l<τ_j/2} X_{t−l} − Σ_{τ_j/2≤l<τ_j} X_{t−l})`, `t = τ_j−1 .. N−1`,
//! `M_j = N − τ_j + 1` of them, and `ν̂²_j = mean_t W²_{j,t}`. Each level costs O(N) through
//! compensated cumulative sums. Relation to the Allan variance: `σ²_A(m) = 2 ν²(τ = 2m)`.
//!
//! **Intervals ("eta3", Percival 1995):** `η_j = max(M_j / 2^j, 1)` and
//! `(η ν̂² / χ²_η(1−α/2), η ν̂² / χ²_η(α/2))`. For white noise the actual equivalent degrees of
//! freedom are about `3 M_j / τ_j`, so these intervals are conservative (about √3 too wide).

use crate::error::{check_alpha, check_finite, NoiseError, Result};
use crate::interval::chi_square_interval;
use crate::prefix::PrefixSums;

/// Settings of [`wavelet_variance`].
#[derive(Debug, Clone, PartialEq)]
pub struct WaveletSettings {
    /// Highest level `J` (scales `τ = 2^1 .. 2^J` samples). `None` (default): `⌊log2 N⌋`.
    pub max_level: Option<u32>,
    /// Two-sided significance level of the intervals (default 0.05, i.e. 95% intervals).
    pub alpha: f64,
}

impl Default for WaveletSettings {
    fn default() -> Self {
        Self {
            max_level: None,
            alpha: 0.05,
        }
    }
}

impl WaveletSettings {
    /// Checks alpha and that `max_level`, when given, is in 1..=62.
    pub fn validate(&self) -> Result<()> {
        check_alpha(self.alpha)?;
        match self.max_level {
            Some(j) if !(1..=62).contains(&j) => Err(NoiseError::InvalidSetting {
                name: "max_level",
                reason: format!("must lie in 1..=62, got {j}"),
            }),
            _ => Ok(()),
        }
    }
}

/// Empirical Haar wavelet variance, one entry per level `j = 1..J`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveletVariance {
    /// Number of samples of the analysed record.
    pub samples: usize,
    /// Scales `τ_j = 2^j` in samples.
    pub tau: Vec<u64>,
    /// Wavelet variance `ν̂²_j` in squared input units (e.g. (rad/s)²).
    pub variance: Vec<f64>,
    /// Lower bound of the `1 − alpha` interval, squared input units.
    pub ci_low: Vec<f64>,
    /// Upper bound of the `1 − alpha` interval, squared input units.
    pub ci_high: Vec<f64>,
    /// Number of non-boundary coefficients `M_j = N − τ_j + 1`.
    pub coefficients: Vec<usize>,
    /// Equivalent degrees of freedom `η_j = max(M_j/τ_j, 1)` behind the intervals.
    pub eta: Vec<f64>,
}

impl WaveletVariance {
    /// Number of scales.
    pub fn len(&self) -> usize {
        self.tau.len()
    }

    /// `true` when there are no scales.
    pub fn is_empty(&self) -> bool {
        self.tau.is_empty()
    }
}

/// Highest level `⌊log2 n⌋` (0 for `n < 2`).
fn default_level(n: usize) -> u32 {
    n.checked_ilog2().unwrap_or(0)
}

/// Haar wavelet variance of `x` (input units) at levels `1..=J`. `progress` receives the
/// completed fraction in [0, 1].
///
/// Errors: non-finite samples, or `N < 2^J` (at least two samples for level 1).
pub fn wavelet_variance(
    x: &[f64],
    settings: &WaveletSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<WaveletVariance> {
    settings.validate()?;
    check_finite(x)?;
    let levels = settings.max_level.unwrap_or(default_level(x.len())).max(1);
    let widest = 1_u64 << levels;
    if (x.len() as u64) < widest {
        return Err(NoiseError::TooFewSamples {
            needed: widest as usize,
            got: x.len(),
        });
    }
    let sums = PrefixSums::new(x);
    let mut out = WaveletVariance {
        samples: x.len(),
        tau: Vec::new(),
        variance: Vec::new(),
        ci_low: Vec::new(),
        ci_high: Vec::new(),
        coefficients: Vec::new(),
        eta: Vec::new(),
    };
    for j in 1..=levels {
        let tau = 1_usize << j;
        let nu2 = sums.mean_sq_cluster_difference(tau / 2) / (tau as f64 * tau as f64);
        let m = x.len() - tau + 1;
        let eta = (m as f64 / tau as f64).max(1.0);
        let (lo, hi) = chi_square_interval(nu2, eta, settings.alpha);
        out.tau.push(tau as u64);
        out.variance.push(nu2);
        out.ci_low.push(lo);
        out.ci_high.push(hi);
        out.coefficients.push(m);
        out.eta.push(eta);
        progress(f64::from(j) / f64::from(levels));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct evaluation of the definition (O(N τ)).
    fn direct(x: &[f64], tau: usize) -> f64 {
        let half = tau / 2;
        let coeffs: Vec<f64> = (tau - 1..x.len())
            .map(|t| {
                let recent: f64 = (0..half).map(|l| x[t - l]).sum();
                let older: f64 = (half..tau).map(|l| x[t - l]).sum();
                (recent - older) / tau as f64
            })
            .collect();
        coeffs.iter().map(|w| w * w).sum::<f64>() / coeffs.len() as f64
    }

    #[test]
    fn matches_definition() {
        let x: Vec<f64> = (0..300)
            .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
        assert_eq!(wv.tau, vec![2, 4, 8, 16, 32, 64, 128, 256]);
        for (j, &tau) in wv.tau.iter().enumerate() {
            let d = direct(&x, tau as usize);
            assert!((wv.variance[j] - d).abs() <= 1e-12 * d, "tau {tau}");
            assert!(wv.ci_low[j] < wv.variance[j] && wv.variance[j] < wv.ci_high[j]);
        }
        assert_eq!(wv.coefficients[0], 299);
    }

    #[test]
    fn rejects_short_records() {
        let s = WaveletSettings {
            max_level: Some(4),
            ..Default::default()
        };
        assert!(matches!(
            wavelet_variance(&[0.0; 15], &s, &mut |_| {}),
            Err(NoiseError::TooFewSamples {
                needed: 16,
                got: 15
            })
        ));
        assert!(wavelet_variance(&[1.0], &WaveletSettings::default(), &mut |_| {}).is_err());
    }
}
