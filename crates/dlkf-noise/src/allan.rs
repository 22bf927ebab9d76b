//! Overlapping Allan deviation with chi-square confidence intervals.
//!
//! For cluster length `m` samples (averaging time `T = m ts`), with `ȳ_k` the mean of
//! `x[k..k+m]`, the overlapping Allan variance is
//! `σ²_A(m) = ½ mean_k (ȳ_{k+m} − ȳ_k)²` over all `N − 2m + 1` start indices `k`.
//! It is computed from compensated cumulative sums in O(N) per cluster length.
//!
//! **Confidence intervals.** `σ²_A` is treated as `σ²_A · χ²(edf)/edf` with the equivalent degrees
//! of freedom of the overlapping estimator for *white frequency (white rate) noise* (Howe, Allan
//! & Barnes 1981, as tabulated in the NIST Handbook of Frequency Stability Analysis):
//! `edf = (3(P−1)/(2m) − 2(P−2)/P) · 4m²/(4m²+5)`, with `P = N + 1` phase points, clamped to ≥ 1.
//! White rate noise dominates gyro records at short averaging times; for flicker or random-walk
//! dominated clusters the true edf is smaller, so the intervals there are optimistic.

use crate::error::{check_alpha, check_finite, NoiseError, Result};
use crate::interval::chi_square_interval;
use crate::prefix::PrefixSums;

/// Settings of [`allan_deviation`].
#[derive(Debug, Clone, PartialEq)]
pub struct AllanSettings {
    /// Cluster lengths `m` in samples. `None` (default): octaves `1, 2, 4, ..` while `2m <= N`.
    pub cluster_lengths: Option<Vec<usize>>,
    /// Two-sided significance level of the intervals (default 0.05, i.e. 95% intervals).
    pub alpha: f64,
}

impl Default for AllanSettings {
    fn default() -> Self {
        Self {
            cluster_lengths: None,
            alpha: 0.05,
        }
    }
}

impl AllanSettings {
    /// Checks alpha and the cluster lengths (all ≥ 1).
    pub fn validate(&self) -> Result<()> {
        check_alpha(self.alpha)?;
        if let Some(m) = &self.cluster_lengths {
            if m.is_empty() || m.contains(&0) {
                return Err(NoiseError::InvalidSetting {
                    name: "cluster_lengths",
                    reason: "must be a non-empty list of lengths >= 1".into(),
                });
            }
        }
        Ok(())
    }
}

/// Overlapping Allan deviation of a record; one entry per cluster length.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanDeviation {
    /// Sample period `ts` in seconds.
    pub sample_period_s: f64,
    /// Cluster lengths `m` in samples.
    pub cluster_lengths: Vec<usize>,
    /// Averaging times `T = m ts` in seconds.
    pub tau_s: Vec<f64>,
    /// Allan deviation `σ_A(T)` in the units of the input.
    pub adev: Vec<f64>,
    /// Lower bound of the `1 − alpha` interval of `σ_A`, input units.
    pub ci_low: Vec<f64>,
    /// Upper bound of the `1 − alpha` interval of `σ_A`, input units.
    pub ci_high: Vec<f64>,
    /// Equivalent degrees of freedom used for each interval (white rate noise).
    pub edf: Vec<f64>,
}

/// Octave cluster lengths `1, 2, 4, ..` with `2m <= n`.
fn octave_lengths(n: usize) -> Vec<usize> {
    std::iter::successors(Some(1_usize), |m| m.checked_mul(2))
        .take_while(|m| 2 * m <= n)
        .collect()
}

/// Equivalent degrees of freedom of the overlapping Allan variance for white rate noise.
pub(crate) fn white_rate_edf(n: usize, m: usize) -> f64 {
    let p = (n + 1) as f64;
    let m = m as f64;
    let edf =
        (3.0 * (p - 1.0) / (2.0 * m) - 2.0 * (p - 2.0) / p) * 4.0 * m * m / (4.0 * m * m + 5.0);
    edf.max(1.0)
}

/// Overlapping Allan deviation of `x` (input units, e.g. rad/s) sampled every `sample_period_s`
/// seconds. `progress` receives the completed fraction in [0, 1].
///
/// Errors: non-finite samples, a non-positive sample period, or a cluster length with `2m > N`.
pub fn allan_deviation(
    x: &[f64],
    sample_period_s: f64,
    settings: &AllanSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<AllanDeviation> {
    settings.validate()?;
    check_finite(x)?;
    if !(sample_period_s > 0.0 && sample_period_s.is_finite()) {
        return Err(NoiseError::InvalidSetting {
            name: "sample_period_s",
            reason: format!("must be positive and finite, got {sample_period_s}"),
        });
    }
    let lengths = match &settings.cluster_lengths {
        Some(m) => m.clone(),
        None => octave_lengths(x.len()),
    };
    let longest = lengths.iter().copied().max().unwrap_or(1);
    let needed = longest.max(1).saturating_mul(2);
    if lengths.is_empty() || needed > x.len() {
        return Err(NoiseError::TooFewSamples {
            needed,
            got: x.len(),
        });
    }
    let sums = PrefixSums::new(x);
    let mut out = AllanDeviation {
        sample_period_s,
        cluster_lengths: lengths.clone(),
        tau_s: Vec::new(),
        adev: Vec::new(),
        ci_low: Vec::new(),
        ci_high: Vec::new(),
        edf: Vec::new(),
    };
    for (i, &m) in lengths.iter().enumerate() {
        let avar = sums.mean_sq_cluster_difference(m) / (2.0 * (m * m) as f64);
        let edf = white_rate_edf(x.len(), m);
        let (lo, hi) = chi_square_interval(avar, edf, settings.alpha);
        out.tau_s.push(m as f64 * sample_period_s);
        out.adev.push(avar.sqrt());
        out.ci_low.push(lo.sqrt());
        out.ci_high.push(hi.sqrt());
        out.edf.push(edf);
        progress((i + 1) as f64 / lengths.len() as f64);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octaves_stop_at_half_the_record() {
        assert_eq!(octave_lengths(9), vec![1, 2, 4]);
        assert_eq!(octave_lengths(8), vec![1, 2, 4]);
        assert!(octave_lengths(1).is_empty());
    }

    #[test]
    fn allan_of_alternating_series_is_known() {
        // x = +1, -1, +1, ...: m = 1 gives differences of ±2, AVAR = ½·4 = 2.
        let x: Vec<f64> = (0..101)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let a = allan_deviation(&x, 0.5, &AllanSettings::default(), &mut |_| {}).unwrap();
        assert!((a.adev[0] - 2.0_f64.sqrt()).abs() < 1e-12);
        assert_eq!(a.tau_s[0], 0.5);
        assert!(a.ci_low[0] < a.adev[0] && a.adev[0] < a.ci_high[0]);
    }

    #[test]
    fn rejects_too_long_clusters_and_nan() {
        let s = AllanSettings {
            cluster_lengths: Some(vec![6]),
            ..Default::default()
        };
        let x = [0.0; 10];
        assert!(matches!(
            allan_deviation(&x, 1.0, &s, &mut |_| {}),
            Err(NoiseError::TooFewSamples {
                needed: 12,
                got: 10
            })
        ));
        let huge = AllanSettings {
            cluster_lengths: Some(vec![usize::MAX / 2 + 1]),
            ..Default::default()
        };
        assert!(matches!(
            allan_deviation(&x, 1.0, &huge, &mut |_| {}),
            Err(NoiseError::TooFewSamples {
                needed: usize::MAX,
                got: 10
            })
        ));
        let y = [0.0, f64::NAN, 1.0];
        assert!(matches!(
            allan_deviation(&y, 1.0, &AllanSettings::default(), &mut |_| {}),
            Err(NoiseError::NonFinite { index: 1, .. })
        ));
    }
}
