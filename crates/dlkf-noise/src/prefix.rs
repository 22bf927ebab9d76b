//! Compensated cumulative sums and the second difference of cluster sums shared by the Allan
//! variance and the Haar wavelet variance.

/// Cumulative sums `S_i = x_0 + .. + x_{i-1}` (`S_0 = 0`) kept as an unevaluated sum `hi + lo`
/// (Neumaier compensation), so that differences of nearby sums keep full precision even for
/// random-walk records of 10^7 samples.
pub(crate) struct PrefixSums {
    hi: Vec<f64>,
    lo: Vec<f64>,
}

impl PrefixSums {
    /// Builds the `N + 1` cumulative sums of `x`.
    pub(crate) fn new(x: &[f64]) -> Self {
        let mut hi = Vec::with_capacity(x.len() + 1);
        let mut lo = Vec::with_capacity(x.len() + 1);
        let (mut s, mut c) = (0.0_f64, 0.0_f64);
        hi.push(s);
        lo.push(c);
        for &v in x {
            let t = s + v;
            c += if s.abs() >= v.abs() {
                (s - t) + v
            } else {
                (v - t) + s
            };
            s = t;
            hi.push(s);
            lo.push(c);
        }
        Self { hi, lo }
    }

    /// Number of samples the sums were built from.
    pub(crate) fn samples(&self) -> usize {
        self.hi.len() - 1
    }

    /// `S_b - S_a`, the sum of `x_a .. x_{b-1}`.
    fn range(&self, a: usize, b: usize) -> f64 {
        (self.hi[b] - self.hi[a]) + (self.lo[b] - self.lo[a])
    }

    /// Mean over all start indices `k = 0 ..= N - 2m` of the squared difference of two adjacent
    /// cluster sums of length `m`: `mean_k (sum x[k+m..k+2m] - sum x[k..k+m])^2`.
    /// Requires `1 <= m` and `2m <= N`.
    pub(crate) fn mean_sq_cluster_difference(&self, m: usize) -> f64 {
        let count = self.samples() + 1 - 2 * m;
        let total: f64 = (0..count)
            .map(|k| {
                let d = self.range(k + m, k + 2 * m) - self.range(k, k + m);
                d * d
            })
            .sum();
        total / count as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cluster_difference_matches_direct_sum() {
        let x: Vec<f64> = (0..50)
            .map(|i| ((i * 37 % 11) as f64 - 5.0) * 1e3 + i as f64)
            .collect();
        let p = PrefixSums::new(&x);
        for m in [1, 3, 7, 25] {
            let count = x.len() + 1 - 2 * m;
            let direct: f64 = (0..count)
                .map(|k| {
                    let a: f64 = x[k..k + m].iter().sum();
                    let b: f64 = x[k + m..k + 2 * m].iter().sum();
                    (b - a) * (b - a)
                })
                .sum::<f64>()
                / count as f64;
            assert!((p.mean_sq_cluster_difference(m) - direct).abs() <= 1e-12 * direct);
        }
    }

    #[test]
    fn compensation_keeps_small_differences_on_a_large_offset() {
        // A random walk-like offset of 1e12 with unit steps: plain f64 sums would lose the steps.
        let x: Vec<f64> = (0..1000)
            .map(|i| if i == 0 { 1e12 } else { (i % 2) as f64 })
            .collect();
        let p = PrefixSums::new(&x);
        assert_eq!(p.range(1, 11), 5.0);
    }
}
