//! Covariance `V = cov(ν̂)` of the empirical Haar wavelet variances under a fitted Gaussian model.
//!
//! With `S` the cumulative sum of the record, every Haar coefficient is a second difference
//! `W_i(e) = (S_e − 2 S_{e−m_i} + S_{e−2m_i}) / τ_i` (`m_i = τ_i/2`, `e = τ_i ..= N`). Such
//! combinations annihilate linear polynomials, so their covariances follow from a *generalised
//! covariance* `G(h)` of `S` (defined up to even polynomials of degree ≤ 2):
//! `C_ij(k) = cov(W_i(e), W_j(e+k)) = Σ_pq a_p a_q G(|k + p m_i − q m_j|) / (τ_i τ_j)`,
//! `a = (1, −2, 1)`. Per term (per-sample parameters):
//! white `−σ² h/2`; quantisation `Q² [h = 0]`; random walk `γ² (h³ − h)/12`; AR1
//! `−½ D(h)`, `D(h) = s² [h(1−φ²) − 2φ(1−φ^h)]/(1−φ)²`, rewritten near φ = 1 with
//! `δ = −ln φ` as `σ² [A₁ h + A₃ h³ − A_c R₃(δh)]`, `R₃(y) = e^{−y} − 1 + y − y²/2 + y³/6`, which
//! avoids the cancellation. Drift is deterministic and left out.
//!
//! For a Gaussian record, `cov(W², W'²) = 2 cov(W, W')²`, hence exactly
//! `V_ij = 2/(M_i M_j) Σ_k n_ij(k) C_ij(k)²` with `n_ij(k)` the number of coefficient pairs at lag
//! `k`. The lag sum is evaluated exactly within 32 lags of every kink of the summand and by a
//! midpoint rule on panels growing geometrically (1/16 of the distance to the kink) elsewhere.

use crate::model::Model;
use crate::process::{sinh_minus_identity, Term};
use nalgebra::DMatrix;

/// Haar second-difference coefficients.
const A: [f64; 3] = [1.0, -2.0, 1.0];

/// Σ_pq c_pq G(|h_pq|) for one term, all nine lags evaluated in one consistent form.
fn combination(term: &Term, lags: &[f64; 9], coeffs: &[f64; 9]) -> f64 {
    let dot = |g: &dyn Fn(f64) -> f64| -> f64 {
        lags.iter().zip(coeffs).map(|(h, c)| c * g(h.abs())).sum()
    };
    match *term {
        Term::White { sigma2 } => dot(&|h| -0.5 * sigma2 * h),
        Term::Quantization { q2 } => dot(&|h| if h < 0.5 { q2 } else { 0.0 }),
        Term::RandomWalk { gamma2 } => dot(&|h| gamma2 * (h * h * h - h) / 12.0),
        Term::Drift { .. } => 0.0,
        Term::Ar1 { phi, sigma2 } => ar1_combination(phi, sigma2, lags, coeffs),
    }
}

fn ar1_combination(phi: f64, sigma2: f64, lags: &[f64; 9], coeffs: &[f64; 9]) -> f64 {
    let delta = -phi.ln();
    let eps = -(-delta).exp_m1();
    let one_minus_phi2 = -(-2.0 * delta).exp_m1();
    let ac = phi / (eps * eps * one_minus_phi2);
    let h_max = lags.iter().fold(0.0_f64, |m, h| m.max(h.abs()));
    let g: Box<dyn Fn(f64) -> f64> = if phi <= 0.5 || delta * h_max >= 1.0 {
        let lin = -0.5 / (eps * eps);
        Box::new(move |h: f64| lin * h - ac * (-delta * h).exp())
    } else {
        let a1 = -sinh_minus_identity(delta) / (2.0 * eps * eps * delta.sinh());
        let a3 = ac * delta.powi(3) / 6.0;
        Box::new(move |h: f64| a1 * h + a3 * h * h * h - ac * exp_remainder3(delta * h))
    };
    sigma2
        * lags
            .iter()
            .zip(coeffs)
            .map(|(h, c)| c * g(h.abs()))
            .sum::<f64>()
}

/// `e^{−y} − (1 − y + y²/2 − y³/6)` for 0 ≤ y < 1 by its series.
fn exp_remainder3(y: f64) -> f64 {
    let mut term = y.powi(4) / 24.0;
    let mut sum = 0.0;
    for n in 4..24 {
        sum += term;
        term *= -y / f64::from(n + 1);
    }
    sum
}

/// Cross-covariance `C_ij(k)` of Haar coefficients at half-widths `mi`, `mj`, lag `k`.
fn cross_covariance(model: &Model, mi: f64, mj: f64, k: f64) -> f64 {
    let mut lags = [0.0; 9];
    let mut coeffs = [0.0; 9];
    for p in 0..3 {
        for q in 0..3 {
            lags[3 * p + q] = k + p as f64 * mi - q as f64 * mj;
            coeffs[3 * p + q] = A[p] * A[q];
        }
    }
    let c: f64 = model
        .terms
        .iter()
        .map(|t| combination(t, &lags, &coeffs))
        .sum();
    c / (4.0 * mi * mj)
}

/// Σ_{k=a}^{b} f(k) for a function smooth between kinks at a and b (see the module docs).
fn panel_sum(f: &dyn Fn(f64) -> f64, a: i64, b: i64) -> f64 {
    let mid = a + (b - a) / 2;
    let half = |from: i64, to: i64, dir: i64| -> f64 {
        // Sums from `from` towards `to` (inclusive), panels growing with the distance.
        let mut sum = 0.0;
        let mut k = from;
        while (to - k) * dir >= 0 {
            let dist = (k - from).abs();
            let h = (dist / 16).max(1).min((to - k).abs() + 1);
            let centre = k as f64 + dir as f64 * (h - 1) as f64 / 2.0;
            sum += h as f64 * f(centre);
            k += dir * h;
        }
        sum
    };
    half(a, mid, 1) + if b > mid { half(b, mid + 1, -1) } else { 0.0 }
}

/// `V` for the fitted `model` at scales `taus` of a record of `n` samples.
pub(crate) fn gaussian_covariance(model: &Model, taus: &[u64], n: usize) -> DMatrix<f64> {
    let j = taus.len();
    let n = n as i64;
    let mut v = DMatrix::zeros(j, j);
    for i in 0..j {
        for l in i..j {
            let (ti, tl) = (taus[i] as i64, taus[l] as i64);
            let (mi, ml) = (ti as f64 / 2.0, tl as f64 / 2.0);
            // n(k) = #{e in [ti, n] : e + k in [tl, n]}
            let count = |k: f64| -> f64 {
                let lo = (ti as f64).max(tl as f64 - k);
                let hi = (n as f64).min(n as f64 - k);
                (hi - lo + 1.0).max(0.0)
            };
            let f = |k: f64| {
                let c = cross_covariance(model, mi, ml, k);
                count(k) * c * c
            };
            let (k_min, k_max) = (tl - n, n - ti);
            let mut kinks: Vec<i64> = vec![k_min, k_max, 0, tl - ti];
            for p in 0..3 {
                for q in 0..3 {
                    kinks.push(q * tl / 2 - p * ti / 2);
                }
            }
            kinks.retain(|&k| (k_min..=k_max).contains(&k));
            kinks.sort_unstable();
            kinks.dedup();
            let mut total = f(kinks[0] as f64);
            for w in kinks.windows(2) {
                total += panel_sum(&f, w[0] + 1, w[1]);
            }
            let mm = ((n - ti + 1) * (n - tl + 1)) as f64;
            v[(i, l)] = 2.0 * total / mm;
            v[(l, i)] = v[(i, l)];
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelSpec;

    #[test]
    fn variance_of_a_coefficient_is_the_wavelet_variance() {
        for spec_theta in [
            ("wn", vec![2.0]),
            ("rw", vec![0.3]),
            ("qn", vec![0.7]),
            ("ar1", vec![0.3, 1.0]),
            ("ar1", vec![0.9, 1.0]),
            ("ar1", vec![0.99999, 1.0]),
        ] {
            let model = ModelSpec::parse(spec_theta.0).unwrap().model(&spec_theta.1);
            for tau in [2.0, 16.0, 1024.0] {
                let c0 = cross_covariance(&model, tau / 2.0, tau / 2.0, 0.0);
                let nu = model.wavelet_variance(tau);
                assert!(
                    (c0 - nu).abs() < 1e-8 * nu,
                    "{:?} tau {tau}: {c0} vs {nu}",
                    spec_theta
                );
            }
        }
    }

    #[test]
    fn ar1_forms_agree_where_they_switch() {
        // Lags spanning delta*h = 1 force the direct form; shifting by a tiny lag keeps the stable one.
        let phi: f64 = 0.999;
        let delta = -phi.ln();
        let m = 0.5 / delta;
        let model = Model {
            terms: vec![Term::Ar1 { phi, sigma2: 1.0 }],
        };
        let a = cross_covariance(&model, m, m, -2.0 * m + 1e-6);
        let b = cross_covariance(&model, m, m, -2.0 * m - 1e-6);
        assert!((a - b).abs() < 1e-6 * a.abs(), "{a} vs {b}");
    }

    /// Haar filter taps of width `tau`: coefficient of `X_{e−1−l}` in `W(e)`.
    fn taps(tau: usize) -> Vec<f64> {
        (0..tau)
            .map(|l| if l < tau / 2 { 1.0 } else { -1.0 } / tau as f64)
            .collect()
    }

    #[test]
    fn ar1_cross_covariance_matches_the_autocovariance_double_sum() {
        let (phi, sigma2) = (0.9_f64, 1.0);
        let s2 = sigma2 / (1.0 - phi * phi);
        let model = Model {
            terms: vec![Term::Ar1 { phi, sigma2 }],
        };
        for (ti, tj, k) in [
            (2_usize, 8_usize, 0_i64),
            (4, 16, 5),
            (16, 4, -9),
            (8, 8, 20),
            (32, 2, -40),
        ] {
            let (hi, hj) = (taps(ti), taps(tj));
            let mut want = 0.0;
            for (l, a) in hi.iter().enumerate() {
                for (q, b) in hj.iter().enumerate() {
                    // W_i(e) uses X_{e−1−l}, W_j(e+k) uses X_{e+k−1−q}.
                    let d = (k - q as i64 + l as i64).unsigned_abs() as i32;
                    want += a * b * s2 * phi.powi(d);
                }
            }
            let got = cross_covariance(&model, ti as f64 / 2.0, tj as f64 / 2.0, k as f64);
            assert!(
                (got - want).abs() < 1e-10 * s2,
                "{ti} {tj} {k}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn covariance_lag_sums_match_brute_force() {
        // V_jl = 2/(M_j M_l) Σ_e Σ_e' C(e' − e)² summed pair by pair: checks the panel
        // quadrature and the pair counts.
        for (spec, theta) in [
            ("wn", vec![1.0]),
            ("ar1", vec![0.95, 1.0]),
            ("rw", vec![1.0]),
        ] {
            let model = ModelSpec::parse(spec).unwrap().model(&theta);
            let n = 400_usize;
            let taus = [2_u64, 4, 8, 64];
            let v = gaussian_covariance(&model, &taus, n);
            for (i, &ti) in taus.iter().enumerate() {
                for (l, &tl) in taus.iter().enumerate() {
                    let (mi, ml) = (ti as f64 / 2.0, tl as f64 / 2.0);
                    let mut s = 0.0;
                    for e in ti as usize..=n {
                        for e2 in tl as usize..=n {
                            let c = cross_covariance(&model, mi, ml, e2 as f64 - e as f64);
                            s += c * c;
                        }
                    }
                    let mm = ((n - ti as usize + 1) * (n - tl as usize + 1)) as f64;
                    let want = 2.0 * s / mm;
                    let tol = 1e-3 * (v[(i, i)] * v[(l, l)]).sqrt();
                    assert!(
                        (v[(i, l)] - want).abs() < tol,
                        "{spec} {i} {l}: {} vs {want}",
                        v[(i, l)]
                    );
                }
            }
        }
    }

    #[test]
    fn white_noise_at_the_shortest_scale_has_the_known_degrees_of_freedom() {
        // τ = 2: ρ(±1) = −½, so Var(ν̂²) ≈ (2ν⁴/M)(1 + 2·¼), i.e. η = M/1.5 (ν² = ½, M = 199).
        let model = ModelSpec::parse("wn").unwrap().model(&[1.0]);
        let v = gaussian_covariance(&model, &[2], 200);
        let eta = 2.0 * 0.5 * 0.5 / v[(0, 0)];
        assert!((eta / (199.0 / 1.5) - 1.0).abs() < 0.01, "{eta}");
    }
}
