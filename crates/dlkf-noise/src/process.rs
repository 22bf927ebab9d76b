//! Latent noise processes and their theoretical Haar wavelet variance (method-notes §5.2).
//!
//! All parameters are *per sample* (discrete time, sample period `ts`), in the units of the
//! record (written "u" below, e.g. rad/s). Scales `τ = 2^j` are in samples.

/// One latent process of a composite model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Term {
    /// White noise `σ ε_t`; `sigma2` = per-sample variance σ² (u²). `ν² = σ²/τ`.
    White {
        /// Per-sample variance (u²).
        sigma2: f64,
    },
    /// Quantisation noise `√Q² (U_{t+1} − U_t)`, `U` of unit variance; `q2` = Q² (u²).
    /// `ν² = 6Q²/τ²`.
    Quantization {
        /// Q² (u²).
        q2: f64,
    },
    /// Random walk `x_t = x_{t−1} + γ ε_t`; `gamma2` = γ² (u²). `ν² = γ²(τ²+2)/(12τ)`.
    RandomWalk {
        /// Per-sample innovation variance γ² (u²).
        gamma2: f64,
    },
    /// Linear drift `x_t = ω t`; `omega` (u per sample). `ν² = ω²τ²/16` (the sign of ω is not
    /// identifiable from the wavelet variance; fits report ω ≥ 0).
    Drift {
        /// Slope ω (u per sample).
        omega: f64,
    },
    /// First-order autoregression / discrete Gauss–Markov `x_t = φ x_{t−1} + N(0, σ²)`.
    Ar1 {
        /// Autoregressive coefficient φ in [0, 1) (dimensionless; Table 1's "β").
        phi: f64,
        /// Innovation variance σ² (u²).
        sigma2: f64,
    },
}

/// The kind of a [`Term`], as named in model strings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TermKind {
    /// `wn`: white noise.
    White,
    /// `qn`: quantisation noise.
    Quantization,
    /// `rw`: random walk.
    RandomWalk,
    /// `dr`: drift.
    Drift,
    /// `ar1` or `gm`: first-order Gauss–Markov.
    Ar1,
}

impl TermKind {
    /// Short name used in model strings and tables (`wn`, `qn`, `rw`, `dr`, `ar1`).
    pub fn name(self) -> &'static str {
        match self {
            TermKind::White => "wn",
            TermKind::Quantization => "qn",
            TermKind::RandomWalk => "rw",
            TermKind::Drift => "dr",
            TermKind::Ar1 => "ar1",
        }
    }

    /// Parses one model-string token (case-insensitive): `wn`/`white`, `qn`, `rw`, `dr`/`drift`,
    /// `ar1`/`gm`.
    pub fn parse(token: &str) -> Option<Self> {
        match token.trim().to_ascii_lowercase().as_str() {
            "wn" | "white" => Some(TermKind::White),
            "qn" => Some(TermKind::Quantization),
            "rw" => Some(TermKind::RandomWalk),
            "dr" | "drift" => Some(TermKind::Drift),
            "ar1" | "gm" => Some(TermKind::Ar1),
            _ => None,
        }
    }

    /// Number of parameters of a term of this kind.
    pub fn parameter_count(self) -> usize {
        match self {
            TermKind::Ar1 => 2,
            _ => 1,
        }
    }
}

impl Term {
    /// The kind of this term.
    pub fn kind(&self) -> TermKind {
        match self {
            Term::White { .. } => TermKind::White,
            Term::Quantization { .. } => TermKind::Quantization,
            Term::RandomWalk { .. } => TermKind::RandomWalk,
            Term::Drift { .. } => TermKind::Drift,
            Term::Ar1 { .. } => TermKind::Ar1,
        }
    }

    /// Parameters in a fixed order: AR1 `[φ, σ²]`, every other kind its single parameter.
    pub fn parameters(&self) -> Vec<f64> {
        match *self {
            Term::White { sigma2 } => vec![sigma2],
            Term::Quantization { q2 } => vec![q2],
            Term::RandomWalk { gamma2 } => vec![gamma2],
            Term::Drift { omega } => vec![omega],
            Term::Ar1 { phi, sigma2 } => vec![phi, sigma2],
        }
    }

    /// Builds a term of `kind` from parameters in the order of [`Term::parameters`].
    /// `p` must hold [`TermKind::parameter_count`] values.
    pub fn from_parameters(kind: TermKind, p: &[f64]) -> Self {
        match kind {
            TermKind::White => Term::White { sigma2: p[0] },
            TermKind::Quantization => Term::Quantization { q2: p[0] },
            TermKind::RandomWalk => Term::RandomWalk { gamma2: p[0] },
            TermKind::Drift => Term::Drift { omega: p[0] },
            TermKind::Ar1 => Term::Ar1 {
                phi: p[0],
                sigma2: p[1],
            },
        }
    }

    /// Theoretical Haar wavelet variance (u²) at scale `tau` (samples, an even number ≥ 2).
    pub fn wavelet_variance(&self, tau: f64) -> f64 {
        match *self {
            Term::White { sigma2 } => sigma2 / tau,
            Term::Quantization { q2 } => 6.0 * q2 / (tau * tau),
            Term::RandomWalk { gamma2 } => gamma2 * (tau * tau + 2.0) / (12.0 * tau),
            Term::Drift { omega } => omega * omega * tau * tau / 16.0,
            Term::Ar1 { phi, sigma2 } => sigma2 * ar1_unit_wv(phi, tau),
        }
    }
}

/// AR1 wavelet variance per unit innovation variance. For φ ≤ ½ the closed form of
/// method-notes §5.2 is used directly; closer to 1 it cancels catastrophically, so it is rewritten
/// with `δ = −ln φ`, `m = τ/2`, `x = mδ` as
/// `φ [2m (sinh δ − δ) + (2x − 3 + 4e^{−x} − e^{−2x})] / [2 m² (1−φ)² (1−φ²)]`,
/// both brackets evaluated without cancellation.
fn ar1_unit_wv(phi: f64, tau: f64) -> f64 {
    let m = tau / 2.0;
    if phi <= 0.5 {
        let num = m - 3.0 * phi - m * phi * phi + 4.0 * phi.powf(m + 1.0) - phi.powf(tau + 1.0);
        return num / (2.0 * m * m * (1.0 - phi).powi(2) * (1.0 - phi * phi));
    }
    let delta = -phi.ln();
    let one_minus_phi = -(-delta).exp_m1();
    let one_minus_phi2 = -(-2.0 * delta).exp_m1();
    let num = 2.0 * m * sinh_minus_identity(delta) + haar_ar1_bracket(m * delta);
    phi * num / (2.0 * m * m * one_minus_phi * one_minus_phi * one_minus_phi2)
}

/// `sinh δ − δ`, by its series for small δ.
pub(crate) fn sinh_minus_identity(d: f64) -> f64 {
    if d < 0.1 {
        let d2 = d * d;
        d * d2 / 6.0 * (1.0 + d2 / 20.0 * (1.0 + d2 / 42.0 * (1.0 + d2 / 72.0)))
    } else {
        d.sinh() - d
    }
}

/// `2x − 3 + 4e^{−x} − e^{−2x}` (≈ 2x³/3 for small x), by its series below x = ½:
/// coefficients `(−1)^{n+1} (4 − 2^n)/n!` for n ≥ 3.
fn haar_ar1_bracket(x: f64) -> f64 {
    if x >= 0.5 {
        return 2.0 * x - 3.0 + 4.0 * (-x).exp() - (-2.0 * x).exp();
    }
    let mut sum = 0.0;
    let mut x_pow_over_fact = x * x / 2.0; // x^n / n! for n = 2
    let mut two_pow = 4.0; // 2^n
    for n in 3..30 {
        x_pow_over_fact *= x / f64::from(n);
        two_pow *= 2.0;
        let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
        sum += sign * (two_pow - 4.0) * x_pow_over_fact;
    }
    sum
}

/// Continuous first-order Gauss–Markov process: `ẋ = −β x + w`, stationary variance `σ²_GM`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussMarkov {
    /// Inverse correlation time β (1/s).
    pub beta_per_s: f64,
    /// Stationary variance σ²_GM (u²).
    pub variance: f64,
}

impl GaussMarkov {
    /// Correlation time `1/β` (s).
    pub fn correlation_time_s(&self) -> f64 {
        1.0 / self.beta_per_s
    }

    /// The AR1 it becomes when sampled every `ts` seconds: `φ = e^{−β ts}`,
    /// `σ² = σ²_GM (1 − e^{−2β ts})` (returned as [`Term::Ar1`]).
    pub fn to_ar1(&self, ts: f64) -> Term {
        Term::Ar1 {
            phi: (-self.beta_per_s * ts).exp(),
            sigma2: -self.variance * (-2.0 * self.beta_per_s * ts).exp_m1(),
        }
    }

    /// The Gauss–Markov process behind an AR1 sampled every `ts` seconds: `β = −ln φ / ts`,
    /// `σ²_GM = σ²/(1 − φ²)`. `None` unless `0 < φ < 1`.
    pub fn from_ar1(phi: f64, sigma2: f64, ts: f64) -> Option<Self> {
        (phi > 0.0 && phi < 1.0).then(|| GaussMarkov {
            beta_per_s: -phi.ln() / ts,
            variance: sigma2 / (1.0 - phi * phi),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AR1 wavelet variance from the autocovariance `s² φ^|k|` and the Haar filter's
    /// autocorrelation (2m at lag 0, 2m − 3k up to m, −(2m − k) beyond), divided by τ².
    fn ar1_direct(phi: f64, sigma2: f64, tau: usize) -> f64 {
        let m = tau as f64 / 2.0;
        let s2 = sigma2 / (1.0 - phi * phi);
        let mut acc = 2.0 * m;
        for k in 1..tau {
            let kf = k as f64;
            let r = if kf <= m {
                2.0 * m - 3.0 * kf
            } else {
                -(2.0 * m - kf)
            };
            acc += 2.0 * r * phi.powi(k as i32);
        }
        s2 * acc / (tau * tau) as f64
    }

    #[test]
    fn ar1_matches_direct_sum_across_phi() {
        for &phi in &[0.0, 0.03, 0.3, 0.5, 0.51, 0.9, 0.999, 0.9999861] {
            for &tau in &[2_usize, 4, 16, 256, 4096] {
                let got = Term::Ar1 { phi, sigma2: 1.0 }.wavelet_variance(tau as f64);
                let want = ar1_direct(phi, 1.0, tau);
                let tol = if phi > 0.99 { 1e-7 } else { 1e-10 };
                assert!(
                    (got - want).abs() <= tol * want,
                    "phi {phi} tau {tau}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn ar1_near_one_tends_to_random_walk_and_near_zero_to_white() {
        let rw = Term::RandomWalk { gamma2: 1.0 }.wavelet_variance(8.0);
        let ar = Term::Ar1 {
            phi: 1.0 - 1e-12,
            sigma2: 1.0,
        }
        .wavelet_variance(8.0);
        assert!((ar - rw).abs() < 1e-6 * rw, "{ar} vs {rw}");
        let wn = Term::White { sigma2: 1.0 }.wavelet_variance(8.0);
        let ar0 = Term::Ar1 {
            phi: 1e-300,
            sigma2: 1.0,
        }
        .wavelet_variance(8.0);
        assert!((ar0 - wn).abs() < 1e-12);
    }

    #[test]
    fn series_branches_agree_with_direct_formulas_at_the_switch() {
        let d = 0.1_f64 - 1e-12;
        assert!((sinh_minus_identity(d) - (d.sinh() - d)).abs() < 1e-12 * (d.sinh() - d));
        let x = 0.5_f64 - 1e-12;
        let direct = 2.0 * x - 3.0 + 4.0 * (-x).exp() - (-2.0 * x).exp();
        assert!((haar_ar1_bracket(x) - direct).abs() < 1e-12 * direct);
    }

    #[test]
    fn gauss_markov_round_trip() {
        let gm = GaussMarkov {
            beta_per_s: 0.05,
            variance: 3e-8,
        };
        let Term::Ar1 { phi, sigma2 } = gm.to_ar1(0.01) else {
            unreachable!()
        };
        let back = GaussMarkov::from_ar1(phi, sigma2, 0.01).unwrap();
        assert!((back.beta_per_s - 0.05).abs() < 1e-12);
        assert!((back.variance - 3e-8).abs() < 1e-20);
        assert!(GaussMarkov::from_ar1(1.0, 1.0, 0.01).is_none());
    }

    #[test]
    fn parse_names() {
        assert_eq!(TermKind::parse(" GM "), Some(TermKind::Ar1));
        assert_eq!(TermKind::parse("drift"), Some(TermKind::Drift));
        assert_eq!(TermKind::parse("flicker"), None);
    }
}
