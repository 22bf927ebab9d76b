//! Deterministic starting values for the GMWM optimiser.
//!
//! A heuristic start is built from the empirical wavelet variance (method-notes §5.3): white noise
//! `σ² ≈ 2ν̂²(τ=2)`, random walk from the longest scale (`ν² ≈ γ²τ/12`), drift `ω ≈ 4ν̂/τ` at
//! the longest scale, quantisation from the shortest (`ν² = 6Q²/τ²`), and AR1 correlation times
//! spread log-uniformly over the scale range with the stationary variance matched to `ν̂²` near
//! the correlation time. Random starts perturb each of these in transformed space with a seeded
//! ChaCha generator, so a fit is reproducible.

use super::transform::transformed;
use crate::model::ModelSpec;
use crate::process::TermKind;
use crate::wavelet::WaveletVariance;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Empirical WV at the scale closest (in log) to `tau` samples.
fn nu_near(wv: &WaveletVariance, tau: f64) -> f64 {
    let j = wv
        .tau
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let da = ((*a.1 as f64) / tau).ln().abs();
            let db = ((*b.1 as f64) / tau).ln().abs();
            da.total_cmp(&db)
        })
        .map_or(0, |(j, _)| j);
    wv.variance[j]
}

/// Natural parameters of one start. `jitter(lo, hi)` returns a log-factor: 0 for the heuristic
/// start, a uniform draw in [lo, hi) for random starts. `ar_position(k)` in [0, 1] places the
/// k-th AR1's log correlation time within the scale range.
fn start_theta(
    spec: &ModelSpec,
    wv: &WaveletVariance,
    jitter: &mut dyn FnMut(f64, f64) -> f64,
    ar_position: &mut dyn FnMut(usize) -> f64,
) -> Vec<f64> {
    let floor = f64::MIN_POSITIVE.sqrt();
    let first = wv.variance[0].max(floor);
    let tau_max = *wv.tau.last().unwrap_or(&2) as f64;
    let last = wv.variance.last().copied().unwrap_or(first).max(floor);
    let mut ar_index = 0;
    let mut theta = Vec::new();
    for &kind in &spec.kinds {
        match kind {
            TermKind::White => theta.push(2.0 * first * jitter(-3.0, 0.5).exp()),
            TermKind::Quantization => theta.push(first * 4.0 / 6.0 * jitter(-5.0, 0.0).exp()),
            TermKind::RandomWalk => theta.push(12.0 * last / tau_max * jitter(-4.0, 1.0).exp()),
            TermKind::Drift => theta.push(4.0 * last.sqrt() / tau_max * jitter(-4.0, 0.0).exp()),
            TermKind::Ar1 => {
                let pos = ar_position(ar_index);
                let tc = (tau_max / 2.0).max(1.0).powf(pos).max(0.5);
                let phi = (-1.0 / tc).exp();
                let s2 = nu_near(wv, 2.0 * tc).max(floor) * 3.0 * jitter(-3.0, 3.0).exp();
                theta.push(phi);
                theta.push(s2 * (1.0 - phi * phi));
                ar_index += 1;
            }
        }
    }
    theta
}

/// The heuristic start followed by `draws` random starts, in transformed space.
pub(crate) fn starts(
    spec: &ModelSpec,
    wv: &WaveletVariance,
    mask: &[bool],
    draws: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let n_ar = spec
        .kinds
        .iter()
        .filter(|&&k| k == TermKind::Ar1)
        .count()
        .max(1);
    let mut out = Vec::with_capacity(draws + 1);
    let heuristic = start_theta(spec, wv, &mut |_, _| 0.0, &mut |k| {
        (k as f64 + 0.5) / n_ar as f64
    });
    out.push(transformed(&heuristic, mask));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..draws {
        let mut positions: Vec<f64> = (0..n_ar).map(|_| rng.random::<f64>()).collect();
        positions.sort_by(f64::total_cmp);
        let theta = start_theta(spec, wv, &mut |lo, hi| rng.random_range(lo..hi), &mut |k| {
            positions[k]
        });
        out.push(transformed(&theta, mask));
    }
    out
}
