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
//! record from the fitted model (full matrix, including the correlation between scales; see
//! the `covariance` module). The goodness-of-fit statistic `(ν̂ − ν(θ̂))ᵀ V⁻¹ (ν̂ − ν(θ̂))` is
//! compared with χ²(J − p); it is meaningful for comparing models (Table 1's Models 1–3) and as
//! an approximate test, since V is evaluated at the estimate. V includes the drift × noise term
//! of a model with a drift, but the statistic is still not computed for such a model
//! ([`chi_square_defined`]).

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
    /// Goodness-of-fit statistic `(ν̂ − ν)ᵀ V⁻¹ (ν̂ − ν)`; `None` for a model with a drift term
    /// (see [`chi_square_defined`]) or when the wavelet variance's covariance `V` at the fit
    /// cannot be inverted.
    pub chi_square: Option<f64>,
    /// Its degrees of freedom, scales − parameters (may be ≤ 0: then no p-value).
    pub dof: i64,
    /// `P(χ²_dof > chi_square)`; `None` when `dof <= 0` or there is no `chi_square`.
    pub p_value: Option<f64>,
    /// Fitted wavelet variance `ν_j(θ̂)` at the scales of the input.
    pub fitted: Vec<f64>,
}

/// Whether [`GmwmFit::chi_square`] (and its p-value) is computed for `spec`: not for a model with
/// a drift (`dr`) term. `V` holds that model's drift × noise term (at the true parameters
/// `(ν̂ − ν)ᵀ V⁻¹ (ν̂ − ν)` follows χ²(J)), but the fit's residual does not give χ²(J − p): the
/// weight `Ω` from the "eta3" intervals (η = 1 at the top scale) gives the drift-dominated scales,
/// whose `ν̂` is known to about 2 %, some 1e-8 of the weight relative to the shortest scale that
/// `V⁻¹` gives them, so their residuals carry the error of the `ω̂` fitted on the other scales.
/// True `wn + dr` records gave p ≤ 0.05 in 62 % of 300 seeds (docs/noise.md).
pub fn chi_square_defined(spec: &ModelSpec) -> bool {
    !spec.kinds.contains(&TermKind::Drift)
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
    let model = spec.model(&natural(&u, mask));
    let v = covariance::gaussian_covariance(&model, &wv.tau, wv.samples);
    let psi = inference::parameter_covariance(&nu, &u, mask, omega, &v);
    let theta = natural(&u, mask);
    let chi_square = chi_square_defined(spec)
        .then(|| inference::chi_square_statistic(&wv.variance, &fitted, &v))
        .flatten();
    let dof = wv.len() as i64 - theta.len() as i64;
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

    /// `rᵀ Σ⁺ r` with `Σ = (I − AB) V (I − AB)ᵀ` (rank J − p) the covariance of the fit's residual
    /// `r = (I − AB)(ν̂ − ν)` to first order, `A = ∂ν/∂ln θ`, `B = (AᵀΩA)⁻¹AᵀΩ`.
    fn residual_statistic(
        r: &DVector<f64>,
        v: &DMatrix<f64>,
        model: &Model,
        wv: &WaveletVariance,
        omega: &[f64],
    ) -> Option<f64> {
        let theta = model.parameters();
        let spec = model.spec();
        let (j, p) = (wv.len(), theta.len());
        let mut a = DMatrix::zeros(j, p);
        for k in 0..p {
            let h = 1e-6 * theta[k].abs();
            let (mut up, mut down) = (theta.clone(), theta.clone());
            up[k] += h;
            down[k] -= h;
            let (mu, md) = (spec.model(&up), spec.model(&down));
            for (i, &t) in wv.tau.iter().enumerate() {
                let d = mu.wavelet_variance(t as f64) - md.wavelet_variance(t as f64);
                a[(i, k)] = d / (2.0 * h) * theta[k];
            }
        }
        let largest = omega.iter().fold(0.0_f64, |m, &x| m.max(x));
        let w = DMatrix::from_diagonal(&DVector::from_iterator(
            j,
            omega.iter().map(|x| x / largest),
        ));
        let b = (a.transpose() * &w * &a).try_inverse()? * a.transpose() * &w;
        let m = DMatrix::identity(j, j) - &a * b;
        let sigma = &m * v * m.transpose();
        let d = DMatrix::from_diagonal(&DVector::from_iterator(
            j,
            (0..j).map(|i| 1.0 / sigma[(i, i)].sqrt()),
        ));
        let eig = (&d * sigma * &d).symmetric_eigen();
        let rn = &d * r;
        let mut order: Vec<usize> = (0..j).collect();
        order.sort_by(|&x, &y| eig.eigenvalues[y].total_cmp(&eig.eigenvalues[x]));
        Some(
            order
                .iter()
                .take(j - p)
                .map(|&k| eig.eigenvectors.column(k).dot(&rn).powi(2) / eig.eigenvalues[k])
                .sum(),
        )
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

    /// The true models of the Monte Carlo checks: white noise σ = 2e-3 (the `wn+rw` validation
    /// record's) with a drift ω = 1e-9 per sample that dominates the top four scales of 10⁶
    /// samples; the same with a random walk γ = 1e-5 and ω = 5e-8 (WN below τ ≈ 700, RW up to
    /// τ ≈ 5e4, drift above); `wn+rw` without drift as the control.
    fn true_models() -> [(&'static str, Vec<ErrorTerm>, Vec<f64>); 3] {
        let (sigma, omega) = (2e-3_f64, 1e-9_f64);
        let (gamma, omega2) = (1e-5_f64, 5e-8_f64);
        [
            (
                "wn+dr",
                vec![
                    ErrorTerm::White { sigma },
                    ErrorTerm::Drift { slope: omega },
                ],
                vec![sigma * sigma, omega],
            ),
            (
                "wn+rw+dr",
                vec![
                    ErrorTerm::White { sigma },
                    ErrorTerm::RandomWalk { gamma },
                    ErrorTerm::Drift { slope: omega2 },
                ],
                vec![sigma * sigma, gamma * gamma, omega2],
            ),
            (
                "wn+rw",
                vec![
                    ErrorTerm::White { sigma },
                    ErrorTerm::RandomWalk { gamma: 1e-6 },
                ],
                vec![sigma * sigma, 1e-12],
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

    /// The figures of docs/noise.md: for each true model, fits of `DLKF_MC_SEEDS` (300) records
    /// of `DLKF_MC_N` (10⁶) samples; p-values of the χ² at the truth (χ²(J), V with and without
    /// the drift term), of the reported χ² and of the residual statistic `rᵀΣ⁺r`; interval
    /// coverage and mean SE / SD of each parameter.
    /// `cargo test -p dlkf-noise --release --lib chi_square_survey -- --ignored --nocapture`
    #[test]
    #[ignore = "Monte Carlo survey, about a minute per 100 seeds"]
    fn chi_square_survey() {
        let n = env("DLKF_MC_N", 1_000_000) as usize;
        let seeds = env("DLKF_MC_SEEDS", 300);
        for (spec, terms, truth) in true_models() {
            let spec = ModelSpec::parse(spec).unwrap();
            let generator = ErrorModel::new(terms);
            let true_model = spec.model(&truth);
            let mut noise = true_model.clone();
            noise.terms.retain(|t| t.kind() != TermKind::Drift);
            let mut p: [Vec<f64>; 4] = Default::default();
            let mut covered = vec![0; truth.len()];
            let mut estimates = vec![Vec::new(); truth.len()];
            let mut ses = vec![Vec::new(); truth.len()];
            for s in 0..seeds {
                let x = generator.series(n, 1000 + s);
                let wv = wavelet_variance(&x, &WaveletSettings::default(), &mut |_| {}).unwrap();
                let j = wv.len();
                let e = DVector::from_iterator(
                    j,
                    (0..j).map(|i| wv.variance[i] - true_model.wavelet_variance(wv.tau[i] as f64)),
                );
                for (k, m) in [&true_model, &noise].into_iter().enumerate() {
                    let v = covariance::gaussian_covariance(m, &wv.tau, wv.samples);
                    p[k].push(chi_square_sf(quadratic(&e, &v).unwrap(), j as f64).unwrap());
                }
                let f = fit(&wv, &spec, &GmwmSettings::default(), &mut |_| {}).unwrap();
                let dof = f.dof as f64;
                // The reported statistic, whether or not `chi_square_defined` lets it through.
                let v_hat = covariance::gaussian_covariance(&f.model, &wv.tau, wv.samples);
                let r = DVector::from_iterator(j, (0..j).map(|i| wv.variance[i] - f.fitted[i]));
                if let Some(x) = quadratic(&r, &v_hat) {
                    p[2].push(chi_square_sf(x, dof).unwrap());
                }
                let omega: Vec<f64> = wv
                    .ci_high
                    .iter()
                    .zip(&wv.ci_low)
                    .map(|(h, l)| 1.0 / (h - l).powi(2))
                    .collect();
                if let Some(x) = residual_statistic(&r, &v_hat, &f.model, &wv, &omega) {
                    p[3].push(chi_square_sf(x, dof).unwrap());
                }
                for (k, &t) in truth.iter().enumerate() {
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
            eprintln!("{} N={n} seeds={seeds}", spec.to_model_string());
            for (name, ps) in [
                "truth, V with the drift term",
                "truth, V without it",
                "fit, reported rᵀV⁻¹r",
                "fit, rᵀΣ⁺r",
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
            for k in 0..truth.len() {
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
