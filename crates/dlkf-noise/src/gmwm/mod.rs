//! Generalized method of wavelet moments (Guerrier et al. 2013; method-notes §5.3).
//!
//! `θ̂ = argmin (ν̂ − ν(θ))ᵀ Ω (ν̂ − ν(θ))` over composite models of [`crate::Term`]s, with
//! `Ω = diag(1/(CI_hi − CI_lo)²)` from the per-scale intervals. The optimiser works on
//! transformed parameters (logistic for φ, exp for variances and the drift magnitude):
//!
//! 1. a heuristic start and `draws` seeded random starts are ranked by the scale-free cost
//!    `Σ_j (1 − ν_j(θ)/ν̂_j)²`;
//! 2. the best `refine` of them are minimised with Nelder–Mead (argmin) on the scale-free cost,
//!    then on the weighted cost (each with restarts);
//! 3. the lowest weighted cost wins; AR1 terms are then sorted by increasing φ.
//!
//! # Intervals and goodness of fit
//! `Ψ = B V Bᵀ`, `B = (AᵀΩA)⁻¹ AᵀΩ`, `A = ∂ν/∂θ` (numerical), `θ̂ ± 1.96 √diag Ψ` (two-sided
//! 95%, z = 1.96 rather than gmwm's 1.645). `V = cov(ν̂)` is computed exactly for a Gaussian
//! record from the fitted model (full matrix, including the correlation between scales and the
//! drift × noise term of a model with a drift; see the `covariance` module).
//!
//! The goodness-of-fit statistic is `rᵀ Σ⁺ r`, `r = ν̂ − ν(θ̂)`, with
//! `Σ = (I − AB) V (I − AB)ᵀ` the first-order covariance of the residual (rank `J − p`), compared
//! with χ²(rank Σ); the p-value is `P(χ²_{rank Σ} > rᵀΣ⁺r)` (`inference::residual_chi_square`
//! for the rank rule). It does not assume the efficient weight `Ω = V⁻¹` (with it, it is
//! `rᵀV⁻¹r`): the fit's "eta3" Ω hardly weighs the drift-dominated scales of a model with `dr`,
//! whose residuals then carry the error of ω̂, and `rᵀV⁻¹r` on J − p dof rejected a true
//! `wn + dr` model in 62 % of 300 records; `rᵀΣ⁺r` in 4.3 % (docs/noise.md has the survey of
//! seven models). V is evaluated at the estimate, so the test is approximate.

mod covariance;
mod inference;
mod optimise;
mod start;
mod transform;

pub use inference::Z_95;

use crate::error::{NoiseError, Result};
use crate::interval::chi_square_sf;
use crate::model::{Model, ModelSpec};
use crate::process::TermKind;
use crate::wavelet::WaveletVariance;
use transform::{in_bounds, natural, phi_mask};

/// Settings of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct GmwmSettings {
    /// Random starts drawn in addition to the heuristic one (default 200).
    pub draws: usize,
    /// Number of best starts that are optimised (default 6).
    pub refine: usize,
    /// Seed of the start generator (default 0); fits are deterministic given the seed.
    pub seed: u64,
    /// Nelder–Mead iteration cap per run (default 4000).
    pub max_iters: u64,
}

impl Default for GmwmSettings {
    fn default() -> Self {
        Self {
            draws: 200,
            refine: 6,
            seed: 0,
            max_iters: 4000,
        }
    }
}

impl GmwmSettings {
    /// Checks `refine >= 1` and `max_iters >= 10`.
    pub fn validate(&self) -> Result<()> {
        if self.refine == 0 || self.max_iters < 10 {
            return Err(NoiseError::InvalidSetting {
                name: "gmwm",
                reason: "refine must be >= 1 and max_iters >= 10".into(),
            });
        }
        Ok(())
    }
}

/// One fitted parameter with its interval.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterEstimate {
    /// Index of the term in the model.
    pub term: usize,
    /// Kind of the term.
    pub kind: TermKind,
    /// Parameter name: `sigma2`, `phi`, `q2`, `gamma2` or `omega` (units: see [`crate::Term`]).
    pub name: &'static str,
    /// Estimate (per-sample units).
    pub estimate: f64,
    /// Asymptotic standard error. `None` when the parameter is not identifiable from the scales
    /// used (e.g. an AR1 φ at its upper bound, where the term is indistinguishable from a random
    /// walk over the record) or the information matrix is singular.
    pub std_error: Option<f64>,
    /// Lower end of the two-sided 95% interval `estimate − 1.96 SE`.
    pub ci_low: Option<f64>,
    /// Upper end of the two-sided 95% interval `estimate + 1.96 SE`.
    pub ci_high: Option<f64>,
}

impl ParameterEstimate {
    /// The values the parameter can take: `[0, 1]` for an AR1 φ, `[0, ∞)` for a variance or
    /// the drift magnitude.
    pub fn range(&self) -> [f64; 2] {
        if self.name == "phi" {
            [0.0, 1.0]
        } else {
            [0.0, f64::INFINITY]
        }
    }

    /// The 95% interval clipped to [`Self::range`]; `None` when the parameter is not
    /// identifiable. An end that was clipped means `estimate ± 1.96 SE` reached beyond the range:
    /// the estimate is near an edge, where the normal approximation is poor.
    pub fn clipped_interval(&self) -> Option<[f64; 2]> {
        let [low, high] = self.range();
        Some([self.ci_low?.max(low), self.ci_high?.min(high)])
    }
}

/// Result of a GMWM fit.
#[derive(Debug, Clone, PartialEq)]
pub struct GmwmFit {
    /// The fitted model (per-sample parameters).
    pub model: Model,
    /// Estimates with intervals, in the order of [`Model::parameters`].
    pub parameters: Vec<ParameterEstimate>,
    /// Minimised weighted objective `(ν̂ − ν)ᵀ Ω (ν̂ − ν)`.
    pub objective: f64,
    /// Goodness-of-fit statistic `rᵀ Σ⁺ r` of the residual `r = ν̂ − ν(θ̂)`, with
    /// `Σ = (I − AB) V (I − AB)ᵀ` its first-order covariance (module docs). `None` when
    /// `rank Σ = 0` (no fewer parameters than scales) or `Σ` cannot be decomposed reliably at
    /// the fit (V not positive definite, singular values of the whitened residual projector
    /// that do not separate into zeros and values ≥ 1).
    pub chi_square: Option<f64>,
    /// Its degrees of freedom `rank Σ` = scales − informed parameters (a parameter the data do
    /// not inform, such as a φ pinned at its bound, is not counted; see
    /// [`ParameterEstimate::std_error`]); scales − parameters (may be ≤ 0) when there is no
    /// `chi_square`.
    pub dof: i64,
    /// `P(χ²_dof > chi_square)`; `None` when there is no `chi_square`.
    pub p_value: Option<f64>,
    /// Fitted wavelet variance `ν_j(θ̂)` at the scales of the input.
    pub fitted: Vec<f64>,
}

/// Theoretical WV of `spec` at the scales of `wv` for transformed parameters `u`.
fn model_wv(spec: &ModelSpec, mask: &[bool], taus: &[u64], u: &[f64]) -> Vec<f64> {
    let model = spec.model(&natural(u, mask));
    taus.iter()
        .map(|&t| model.wavelet_variance(t as f64))
        .collect()
}

/// Fits `spec` to the empirical wavelet variance `wv`. `progress` receives the completed
/// fraction. Errors: no scales, more parameters than scales, a scale of zero variance
/// ([`NoiseError::ZeroVariance`]), or no converged start.
pub fn fit(
    wv: &WaveletVariance,
    spec: &ModelSpec,
    settings: &GmwmSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<GmwmFit> {
    settings.validate()?;
    let p = spec.parameter_count();
    if wv.len() < p {
        return Err(NoiseError::TooFewSamples {
            needed: spec.samples_needed(),
            got: wv.samples,
        });
    }
    if let Some(j) = wv.variance.iter().position(|&v| v <= 0.0) {
        return Err(NoiseError::ZeroVariance { tau: wv.tau[j] });
    }
    let mask = phi_mask(spec);
    let omega: Vec<f64> = wv
        .ci_high
        .iter()
        .zip(&wv.ci_low)
        .map(|(h, l)| 1.0 / (h - l).powi(2))
        .collect();
    let nu = |u: &[f64]| model_wv(spec, &mask, &wv.tau, u);
    let scale_free = |u: &[f64]| -> f64 {
        if !in_bounds(u, &mask) {
            return f64::INFINITY;
        }
        nu(u)
            .iter()
            .zip(&wv.variance)
            .map(|(m, e)| (1.0 - m / e).powi(2))
            .sum()
    };
    let weighted = |u: &[f64]| -> f64 {
        if !in_bounds(u, &mask) {
            return f64::INFINITY;
        }
        nu(u)
            .iter()
            .zip(&wv.variance)
            .zip(&omega)
            .map(|((m, e), w)| w * (e - m).powi(2))
            .sum()
    };
    let mut candidates: Vec<(f64, Vec<f64>)> =
        start::starts(spec, wv, &mask, settings.draws, settings.seed)
            .into_iter()
            .map(|u| (scale_free(&u), u))
            .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
    candidates.truncate(settings.refine);
    let mut best: Option<(Vec<f64>, f64)> = None;
    let mut last_error = String::from("no start");
    let total = candidates.len();
    for (i, (_, u0)) in candidates.into_iter().enumerate() {
        let run = optimise::minimise(&scale_free, u0, 1.0, settings.max_iters, 1)
            .and_then(|(u1, _)| optimise::minimise(&weighted, u1, 0.5, settings.max_iters, 2));
        match run {
            Ok((u, c)) if best.as_ref().is_none_or(|b| c < b.1) => best = Some((u, c)),
            Ok(_) => {}
            Err(e) => last_error = e,
        }
        progress((i + 1) as f64 / total as f64);
    }
    let (u, objective) = best.ok_or(NoiseError::Optimisation(last_error))?;
    let u = sort_ar1(spec, u);
    Ok(summarise(spec, wv, &mask, &omega, u, objective))
}

/// Reorders the (φ, σ²) pairs of the AR1 terms by increasing φ.
fn sort_ar1(spec: &ModelSpec, mut u: Vec<f64>) -> Vec<f64> {
    let mut offsets = Vec::new();
    let mut offset = 0;
    for &k in &spec.kinds {
        if k == TermKind::Ar1 {
            offsets.push(offset);
        }
        offset += k.parameter_count();
    }
    let mut pairs: Vec<(f64, f64)> = offsets.iter().map(|&o| (u[o], u[o + 1])).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (&o, (a, b)) in offsets.iter().zip(pairs) {
        u[o] = a;
        u[o + 1] = b;
    }
    u
}

/// Builds the fit report: estimates, intervals and goodness of fit.
fn summarise(
    spec: &ModelSpec,
    wv: &WaveletVariance,
    mask: &[bool],
    omega: &[f64],
    u: Vec<f64>,
    objective: f64,
) -> GmwmFit {
    let nu = |u: &[f64]| model_wv(spec, mask, &wv.tau, u);
    let fitted = nu(&u);
    let theta = natural(&u, mask);
    let model = spec.model(&theta);
    let v = covariance::gaussian_covariance(&model, &wv.tau, wv.samples);
    let a = inference::jacobian(&nu, &u, wv.len());
    let keep = inference::informed(&a, omega);
    let psi = inference::parameter_covariance(&a, &keep, &u, mask, omega, &v);
    let residual: Vec<f64> = wv
        .variance
        .iter()
        .zip(&fitted)
        .map(|(e, f)| e - f)
        .collect();
    let a_informed = a.select_columns(&keep);
    let gof = inference::residual_chi_square(&residual, &a_informed, omega, &v);
    let chi_square = gof.map(|g| g.0);
    let dof = gof.map_or(wv.len() as i64 - theta.len() as i64, |g| g.1 as i64);
    let mut parameters = Vec::with_capacity(theta.len());
    let mut k = 0;
    for (term, &kind) in spec.kinds.iter().enumerate() {
        for name in parameter_names(kind) {
            let se = psi
                .as_ref()
                .and_then(|p| p[(k, k)].is_finite().then(|| p[(k, k)].max(0.0).sqrt()));
            parameters.push(ParameterEstimate {
                term,
                kind,
                name,
                estimate: theta[k],
                std_error: se,
                ci_low: se.map(|s| theta[k] - Z_95 * s),
                ci_high: se.map(|s| theta[k] + Z_95 * s),
            });
            k += 1;
        }
    }
    GmwmFit {
        model,
        parameters,
        objective,
        chi_square,
        dof,
        p_value: chi_square.and_then(|x| chi_square_sf(x, dof as f64)),
        fitted,
    }
}

/// Names of a term's parameters, in [`crate::Term::parameters`] order.
fn parameter_names(kind: TermKind) -> &'static [&'static str] {
    match kind {
        TermKind::White => &["sigma2"],
        TermKind::Quantization => &["q2"],
        TermKind::RandomWalk => &["gamma2"],
        TermKind::Drift => &["omega"],
        TermKind::Ar1 => &["phi", "sigma2"],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wavelet::{wavelet_variance, WaveletSettings};
    use dlkf_sim::error_models::{ErrorModel, ErrorTerm};
    use nalgebra::{DMatrix, DVector};

    /// `rᵀ V⁻¹ r`.
    fn quadratic(r: &DVector<f64>, v: &DMatrix<f64>) -> Option<f64> {
        Some((r.transpose() * v.clone().try_inverse()? * r)[(0, 0)])
    }

    /// Fractions of the p-values at or below 0.05, 0.1 and 0.5.
    fn fractions(ps: &[f64]) -> [f64; 3] {
        [0.05, 0.1, 0.5].map(|x| ps.iter().filter(|&&p| p <= x).count() as f64 / ps.len() as f64)
    }

    fn env(name: &str, default: u64) -> u64 {
        std::env::var(name)
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    }

    /// A true model of the Monte Carlo checks: its model string, true parameters (per sample)
    /// and a generator of records `(n, seed)`.
    struct Truth {
        spec: &'static str,
        theta: Vec<f64>,
        terms: Vec<ErrorTerm>,
        /// `Q²` of a quantisation term, generated as `√Q² (U_{t+1} − U_t)`, U Gaussian.
        q2: f64,
    }

    impl Truth {
        fn new(spec: &'static str, theta: Vec<f64>, terms: Vec<ErrorTerm>) -> Self {
            Self {
                spec,
                theta,
                terms,
                q2: 0.0,
            }
        }

        fn series(&self, n: usize, seed: u64) -> Vec<f64> {
            let mut x = ErrorModel::new(self.terms.clone()).series(n, seed);
            if self.q2 > 0.0 {
                let q = self.q2.sqrt();
                let u = ErrorModel::new(vec![ErrorTerm::White { sigma: 1.0 }])
                    .series(n + 1, seed ^ 0x5eed_0000_0000);
                for (t, x) in x.iter_mut().enumerate() {
                    *x += q * (u[t + 1] - u[t]);
                }
            }
            x
        }
    }

    /// The true models of the survey (10⁶ samples): white noise σ = 2e-3 (the `wn+rw`
    /// validation record's) throughout; `wn+gm` with an AR1 of φ = 0.999, σ² = 1e-9 (stationary
    /// variance 5e-7, above the white noise from τ ≈ 30); `wn+gm+gm` with φ = 0.99, σ² = 1e-8 and
    /// φ = 0.9999, σ² = 1e-10 (correlation times 100 and 10⁴ samples); `wn+rw` with γ = 1e-6;
    /// `wn+qn` with Q² = 1e-5 (above the white noise up to τ ≈ 15); `wn+dr` with a drift
    /// ω = 1e-9 per sample that dominates the top four scales; `wn+rw+dr` with γ = 1e-5,
    /// ω = 5e-8 (WN below τ ≈ 700, RW up to τ ≈ 5e4, drift above).
    fn true_models() -> Vec<Truth> {
        let sigma = 2e-3_f64;
        let s2 = sigma * sigma;
        let white = ErrorTerm::White { sigma };
        let ar1 = |phi: f64, innovation_variance: f64| ErrorTerm::Ar1 {
            phi,
            innovation_variance,
        };
        let mut qn = Truth::new("wn+qn", vec![s2, 1e-5], vec![white]);
        qn.q2 = 1e-5;
        vec![
            Truth::new("wn", vec![s2], vec![white]),
            Truth::new(
                "wn+gm",
                vec![s2, 0.999, 1e-9],
                vec![white, ar1(0.999, 1e-9)],
            ),
            Truth::new(
                "wn+gm+gm",
                vec![s2, 0.99, 1e-8, 0.9999, 1e-10],
                vec![white, ar1(0.99, 1e-8), ar1(0.9999, 1e-10)],
            ),
            Truth::new(
                "wn+rw",
                vec![s2, 1e-12],
                vec![white, ErrorTerm::RandomWalk { gamma: 1e-6 }],
            ),
            qn,
            Truth::new(
                "wn+dr",
                vec![s2, 1e-9],
                vec![white, ErrorTerm::Drift { slope: 1e-9 }],
            ),
            Truth::new(
                "wn+rw+dr",
                vec![s2, 1e-10, 5e-8],
                vec![
                    white,
                    ErrorTerm::RandomWalk { gamma: 1e-5 },
                    ErrorTerm::Drift { slope: 5e-8 },
                ],
            ),
        ]
    }

    /// At the true parameters, `(ν̂ − ν)ᵀ V⁻¹ (ν̂ − ν)` is χ²(J) when V is right: with a drift,
    /// only if V holds the drift × noise term (without it, p ≤ 0.05 in 93 of 100 seeds).
    #[test]
    fn with_drift_the_wavelet_variance_scatters_as_v_says() {
        let (sigma, omega) = (2e-3_f64, 1e-8_f64);
        let model = ErrorModel::new(vec![
            ErrorTerm::White { sigma },
            ErrorTerm::Drift { slope: omega },
        ]);
        let truth = ModelSpec::parse("wn+dr")
            .unwrap()
            .model(&[sigma * sigma, omega]);
        let noise = ModelSpec::parse("wn").unwrap().model(&[sigma * sigma]);
        let (mut p_new, mut p_old) = (Vec::new(), Vec::new());
        for seed in 0..100 {
            let x = model.series(100_000, 500 + seed);
            let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
            let e = DVector::from_iterator(
                wv.len(),
                (0..wv.len()).map(|i| wv.variance[i] - truth.wavelet_variance(wv.tau[i] as f64)),
            );
            let chi = |m: &Model| {
                let v = covariance::gaussian_covariance(m, &wv.tau, wv.samples);
                chi_square_sf(quadratic(&e, &v).unwrap(), wv.len() as f64).unwrap()
            };
            p_new.push(chi(&truth));
            p_old.push(chi(&noise));
        }
        let (new, old) = (fractions(&p_new), fractions(&p_old));
        eprintln!("p <= 0.05, 0.1, 0.5: with the term {new:?}, without {old:?}");
        assert!(new[0] <= 0.12 && (0.3..=0.7).contains(&new[2]), "{new:?}");
        assert!(old[0] > 0.5, "{old:?}");
    }

    /// The reported χ² is calibrated on true models, with and without a drift: over 60 records
    /// of 10⁵ samples each, p ≤ 0.05 in at most 10 and p ≤ 0.5 in 18 … 42 (30 ± 3 SD). On records
    /// this short the χ² law itself has a heavier tail (the top scales have few degrees of
    /// freedom): at the true parameters `(ν̂ − ν)ᵀV⁻¹(ν̂ − ν)` gave p ≤ 0.05 in 7.7 % (`wn+dr`)
    /// and 7.0 % (`wn+rw`) of 300 seeds (this test's models, run once), the reported statistic
    /// 8.0 % and 7.3 %; with 60 seeds
    /// at 8 %, P(≥ 11) ≈ 0.005. Here: 8 and 2 of 60. For `wn + dr` (ω = 1e-8, the top three
    /// scales drift-dominated) the former `rᵀV⁻¹r` on J − p dof gave 34 of 60.
    #[test]
    fn reported_chi_square_is_calibrated_with_and_without_drift() {
        let sigma = 2e-3_f64;
        let settings = GmwmSettings {
            draws: 40,
            refine: 2,
            ..GmwmSettings::default()
        };
        let cases = [
            Truth::new(
                "wn+dr",
                vec![sigma * sigma, 1e-8],
                vec![ErrorTerm::White { sigma }, ErrorTerm::Drift { slope: 1e-8 }],
            ),
            Truth::new(
                "wn+rw",
                vec![sigma * sigma, 1e-10],
                vec![
                    ErrorTerm::White { sigma },
                    ErrorTerm::RandomWalk { gamma: 1e-5 },
                ],
            ),
        ];
        for truth in cases {
            let spec = ModelSpec::parse(truth.spec).unwrap();
            let (mut reported, mut former) = (Vec::new(), Vec::new());
            for seed in 0..60 {
                let x = truth.series(100_000, 7000 + seed);
                let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
                let f = fit(&wv, &spec, &settings, &mut |_| {}).unwrap();
                assert_eq!(f.dof, wv.len() as i64 - truth.theta.len() as i64);
                reported.push(f.p_value.unwrap());
                let v = covariance::gaussian_covariance(&f.model, &wv.tau, wv.samples);
                let r = DVector::from_iterator(
                    wv.len(),
                    (0..wv.len()).map(|i| wv.variance[i] - f.fitted[i]),
                );
                former.push(chi_square_sf(quadratic(&r, &v).unwrap(), f.dof as f64).unwrap());
            }
            let count = |ps: &[f64], x: f64| ps.iter().filter(|&&p| p <= x).count();
            eprintln!(
                "{}: p <= 0.05 in {} of 60 (former statistic {}), p <= 0.5 in {}",
                truth.spec,
                count(&reported, 0.05),
                count(&former, 0.05),
                count(&reported, 0.5)
            );
            assert!(count(&reported, 0.05) <= 10, "{}", truth.spec);
            assert!((18..=42).contains(&count(&reported, 0.5)), "{}", truth.spec);
        }
    }

    /// A parameter the data do not inform (here the φ and σ² of Gauss–Markov terms that white
    /// noise leaves pinned) is no degree of freedom spent: `dof` = scales − informed
    /// parameters, where the informed ones are exactly those with a standard error.
    #[test]
    fn uninformed_parameters_spend_no_degree_of_freedom() {
        let truth = Truth::new("wn", vec![1.0], vec![ErrorTerm::White { sigma: 1.0 }]);
        let spec = ModelSpec::parse("gm+gm+gm+gm").unwrap();
        let x = truth.series(5000, 3);
        let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
        let f = fit(&wv, &spec, &GmwmSettings::default(), &mut |_| {}).unwrap();
        let informed = f
            .parameters
            .iter()
            .filter(|p| p.std_error.is_some())
            .count();
        eprintln!(
            "J {} p {} informed {informed} dof {} chi2 {:?}",
            wv.len(),
            f.parameters.len(),
            f.dof,
            f.chi_square
        );
        assert!(informed < f.parameters.len() && informed > 0);
        assert_eq!(f.dof, (wv.len() - informed) as i64);
    }

    /// The figures of docs/noise.md: for each true model, fits of `DLKF_MC_SEEDS` (300) records
    /// of `DLKF_MC_N` (10⁶) samples; fractions of p-values ≤ 0.05, 0.1, 0.5 of the χ² at the
    /// truth (`(ν̂ − ν)ᵀV⁻¹(ν̂ − ν)`, χ²(J)), of the former statistic `rᵀV⁻¹r` (χ²(J − p)) and of
    /// the reported one `rᵀΣ⁺r` (χ²(rank Σ)); interval coverage and mean SE / SD of each
    /// parameter. `DLKF_MC_MODELS=wn,wn+dr` selects models.
    /// `cargo test -p dlkf-noise --release --lib chi_square_survey -- --ignored --nocapture`
    #[test]
    #[ignore = "Monte Carlo survey, about 4 minutes (wn+dr alone 13 s)"]
    fn chi_square_survey() {
        let n = env("DLKF_MC_N", 1_000_000) as usize;
        let seeds = env("DLKF_MC_SEEDS", 300);
        let only = std::env::var("DLKF_MC_MODELS").ok();
        for truth in true_models() {
            if only
                .as_ref()
                .is_some_and(|o| !o.split(',').any(|m| m == truth.spec))
            {
                continue;
            }
            let started = std::time::Instant::now();
            let spec = ModelSpec::parse(truth.spec).unwrap();
            let true_model = spec.model(&truth.theta);
            let mut p: [Vec<f64>; 3] = Default::default();
            let mut dofs = Vec::new();
            let mut covered = vec![0; truth.theta.len()];
            let mut estimates = vec![Vec::new(); truth.theta.len()];
            let mut ses = vec![Vec::new(); truth.theta.len()];
            for s in 0..seeds {
                let x = truth.series(n, 1000 + s);
                let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
                let j = wv.len();
                let e = DVector::from_iterator(
                    j,
                    (0..j).map(|i| wv.variance[i] - true_model.wavelet_variance(wv.tau[i] as f64)),
                );
                let v = covariance::gaussian_covariance(&true_model, &wv.tau, wv.samples);
                p[0].push(chi_square_sf(quadratic(&e, &v).unwrap(), j as f64).unwrap());
                let f = fit(&wv, &spec, &GmwmSettings::default(), &mut |_| {}).unwrap();
                let v_hat = covariance::gaussian_covariance(&f.model, &wv.tau, wv.samples);
                let r = DVector::from_iterator(j, (0..j).map(|i| wv.variance[i] - f.fitted[i]));
                if let Some(x) = quadratic(&r, &v_hat) {
                    p[1].push(chi_square_sf(x, (j - truth.theta.len()) as f64).unwrap());
                }
                if let Some(pv) = f.p_value {
                    p[2].push(pv);
                    dofs.push(f.dof as usize + truth.theta.len() == j);
                }
                for (k, &t) in truth.theta.iter().enumerate() {
                    let q = &f.parameters[k];
                    estimates[k].push(q.estimate);
                    if let Some(se) = q.std_error {
                        ses[k].push(se);
                    }
                    if matches!((q.ci_low, q.ci_high), (Some(lo), Some(hi)) if lo <= t && t <= hi) {
                        covered[k] += 1;
                    }
                }
            }
            let full = dofs.iter().filter(|&&d| d).count();
            eprintln!(
                "{} N={n} seeds={seeds} ({:.0} s); dof = J − p in {full} of {} fits",
                spec.to_model_string(),
                started.elapsed().as_secs_f64(),
                dofs.len()
            );
            for (name, ps) in [
                "truth, χ²(J)",
                "fit, former rᵀV⁻¹r, χ²(J−p)",
                "fit, reported rᵀΣ⁺r",
            ]
            .iter()
            .zip(&p)
            {
                eprintln!(
                    "  {name:<30} p <= 0.05, 0.1, 0.5: {:.3?} ({} seeds)",
                    fractions(ps),
                    ps.len()
                );
            }
            for k in 0..truth.theta.len() {
                let m = estimates[k].iter().sum::<f64>() / seeds as f64;
                let sd = (estimates[k].iter().map(|e| (e - m).powi(2)).sum::<f64>()
                    / (seeds - 1) as f64)
                    .sqrt();
                let se = ses[k].iter().sum::<f64>() / ses[k].len().max(1) as f64;
                eprintln!(
                    "  parameter {k}: covered {}/{seeds}, mean SE / SD {:.2}",
                    covered[k],
                    se / sd
                );
            }
        }
    }
}
