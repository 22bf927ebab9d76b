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
//! avoids the cancellation.
//!
//! For a Gaussian record, `cov(W², W'²) = 2 cov(W, W')²`, hence exactly
//! `V^noise_ij = 2/(M_i M_j) Σ_k n_ij(k) C_ij(k)²` with `n_ij(k)` the number of coefficient pairs
//! at lag `k`. The lag sum is evaluated exactly within 32 lags of every kink of the summand and by
//! a midpoint rule on panels growing geometrically (1/16 of the distance to the kink) elsewhere.
//!
//! # Drift
//! A drift `ω t` (u, ω in u per sample, summed over the drift terms) adds the constant
//! `c_i = ω τ_i / 4` (u) to every coefficient: `W_i(e) = c_i + w_i(e)` with `w` the zero-mean
//! Gaussian noise part, `ν²_drift = c_i²`. Then `ν̂_i = c_i² + 2 c_i w̄_i + mean_e w_i(e)²`,
//! `w̄_i = Σ_e w_i(e) / M_i`, and since odd Gaussian moments vanish
//! `V_ij = V^noise_ij + 4 c_i c_j cov(w̄_i, w̄_j)` (u⁴).
//!
//! The coefficient sum telescopes to the ends of the record. With `U_k = Σ_{s<k} S_s` (the
//! double cumulative sum), `τ_i Σ_e W_i(e) = Σ_p a_p U_{N+1−p m_i} − Σ_p a_p U_{(2−p) m_i}`: a
//! second difference of `U` at each end. `U`'s generalised covariance (defined up to even
//! polynomials of degree ≤ 4) is `K(h) = −½ Σ_{|u|<h} (h − |u|) G(|u|)`, whose second difference is
//! `−G`; per term (h ≥ 0): white `σ²(h³ − h)/12`; quantisation `−Q² h/2`; random walk
//! `−γ² h(h² − 1)(h² − 4)/240`; AR1 `σ² [(h³ − h)/(12ε²) + φh/(2ε⁴) + c φ^h]`, `ε = 1 − φ`,
//! `c = φ²/(ε⁴(1 − φ²))`. With `a = max(m_i, m_j)`, `b = min(m_i, m_j)`, `h₀ = N + 1 − 2a − 2b`:
//!
//! `cov(Σ_e w_i, Σ_e w_j) = 2 D_ij / (τ_i τ_j)`, `D = Q − R`,
//! `Q = Σ_pq a_p a_q K(|p a − q b|)` (each end with itself),
//! `R = Σ_pq a_p a_q K(|h₀ + p a + q b|)` (one end with the other), hence
//! `ΔV_ij = ω² D_ij / (2 M_i M_j)`.
//!
//! Taking the 18 values of `K` as they are would cancel catastrophically (R's lags are about N,
//! `D` can be as small as `b³`). `K(|h|)` is therefore split into the smooth extension `K_ext` of
//! its `h ≥ 0` form and kinks at the few lags `h < 0` (all shorter than `2b`):
//! `D = E(0, a, −b) − E(h₀, a, b) + Σ_{h<0} ± a_p a_q [K_ext(−h) − K_ext(h)]`,
//! `E(x, a, β) = Σ_pq a_p a_q K_ext(x + p a + q β)` (a fourth difference, exact in closed form):
//! a polynomial `Σ k_n hⁿ` of degree ≤ 5 gives `E(0, a, −b) − E(h₀, a, b) = −120 k₅ a²b²(h₀ + 2b)`
//! (only the random walk has a `k₅`: `γ² a²b²(h₀ + 2b)/2`, the growth with the record length), an
//! exponential `c φ^h` gives `c (1 − φ^a)² (1 − φ^b)² (φ^{−2b} − φ^{h₀})`. The kink sums of integer
//! polynomials are summed exactly in i128. Near φ = 1 the AR1 form cancels (`c ~ 1/δ⁵`,
//! `δ = −ln φ`); it is rewritten, up to even polynomials, as
//! `σ² [A₁h + A₃h³ + A₅h⁵ + c R₅(δh)]`, `R₅(y) = e^{−y} − Σ_{n≤5} (−y)ⁿ/n!`, with (`x = δ/2`)
//! `A₅ = −e^δ (x/sinh x)⁵/(240 cosh x)` and `A₁`, `A₃` from the all-same-sign series of
//! `−sinh(4x)/2 + 4 sinh(2x) − 6x` and `(sinh 4x − 2 sinh 2x)/8 − x³` (both `O(x⁵)`); its smooth
//! part is the same exponential difference. It is used for φ > ½ when `δb < ½` or
//! `e^{2δb}(δb)⁵ < b²` (the two forms' roundoff growths), `δb < 8`.
//!
//! Test `coefficient_sum_covariance_matches_the_sample_double_sum`: `2D/(τ_iτ_j)` against
//! `Σ_t Σ_u α^i_t α^j_u cov(X_t, X_u)`, the weights `α` of `Σ_e W(e)` summed tap by tap, for every
//! term kind and scale pair, N = 200 … 2048: within 1.1e-11 of `√(cov_ii cov_jj)`.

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

/// The lags where `K(|h|)` leaves its smooth extension from `h ≥ 0`: `(a_p a_q, −h)` for the
/// `h = p·a − q·b < 0` of Q (sign +1) and the `h = h0 + p·a + q·b < 0` of R (sign −1).
fn kinks(a: i64, b: i64, h0: i64) -> impl Iterator<Item = (i64, i64)> {
    const AI: [i64; 3] = [1, -2, 1];
    (0..3_i64).flat_map(move |p| {
        (0..3_i64).flat_map(move |q| {
            let w = AI[p as usize] * AI[q as usize];
            let hq = p * a - q * b;
            let hr = h0 + p * a + q * b;
            [(hq < 0).then_some((w, -hq)), (hr < 0).then_some((-w, -hr))]
                .into_iter()
                .flatten()
        })
    })
}

/// `Σ_kinks ± a_p a_q odd(y)`: what the kink of `K(|h|)` at 0 adds to the smooth extension
/// `K_ext` of `K` from `h ≥ 0`, with `odd(y) = K_ext(y) − K_ext(−y)`.
fn kink_corrections(a: i64, b: i64, h0: i64, odd: &dyn Fn(f64) -> f64) -> f64 {
    kinks(a, b, h0).map(|(w, y)| w as f64 * odd(y as f64)).sum()
}

/// [`kink_corrections`] of the odd polynomial `c₁y + c₃y³ + c₅y⁵` with integer coefficients,
/// summed exactly in i128 (these sums cancel to a small fraction of their terms when the two ends
/// of the record overlap); in f64 if that overflows (lags beyond about 2^24).
fn kink_polynomial(a: i64, b: i64, h0: i64, c: [i128; 3]) -> f64 {
    let exact = kinks(a, b, h0).try_fold(0_i128, |sum, (w, y)| {
        let y = i128::from(y);
        let y2 = y.checked_mul(y)?;
        let y3 = y2.checked_mul(y)?;
        let y5 = y3.checked_mul(y2)?;
        let p = c[0]
            .checked_mul(y)?
            .checked_add(c[1].checked_mul(y3)?)?
            .checked_add(c[2].checked_mul(y5)?)?;
        sum.checked_add(i128::from(w).checked_mul(p)?)
    });
    match exact {
        Some(v) => v as f64,
        None => kink_corrections(a, b, h0, &|y| {
            c[0] as f64 * y + c[1] as f64 * y.powi(3) + c[2] as f64 * y.powi(5)
        }),
    }
}

/// `D = Q − R` of one term (see the module docs), half-widths `a ≥ b`, `h0 = N + 1 − 2a − 2b`.
fn term_sum_covariance(term: &Term, a: i64, b: i64, h0: i64) -> f64 {
    match *term {
        Term::White { sigma2 } => sigma2 / 6.0 * kink_polynomial(a, b, h0, [-1, 1, 0]),
        Term::Quantization { q2 } => -q2 * kink_polynomial(a, b, h0, [1, 0, 0]),
        Term::RandomWalk { gamma2 } => {
            let (af, bf) = (a as f64, b as f64);
            let smooth = 0.5 * gamma2 * (af * af) * (bf * bf) * (h0 + 2 * b) as f64;
            smooth - gamma2 / 120.0 * kink_polynomial(a, b, h0, [4, -5, 1])
        }
        Term::Drift { .. } => 0.0,
        Term::Ar1 { phi, sigma2 } => {
            if phi >= 1.0 {
                // The limit φ → 1 of the AR1 is the random walk of innovation variance σ².
                term_sum_covariance(&Term::RandomWalk { gamma2: sigma2 }, a, b, h0)
            } else if phi <= 0.0 {
                term_sum_covariance(&Term::White { sigma2 }, a, b, h0)
            } else {
                sigma2 * ar1_unit_sum_covariance(phi, a, b, h0)
            }
        }
    }
}

/// AR1 `D` per unit innovation variance, 0 < φ < 1 (module docs: direct and stable forms).
/// With `z = δb`, the direct form loses about `b²/z⁵` of the unit roundoff (its terms `c ~ 1/δ⁵`
/// against a `D` as small as `b³`), the stable one about `e^{2z}` (its kink terms grow as
/// `c sinh(2z)`): the stable form is used for φ > ½ when `z < ½` or `e^{2z} z⁵ < b²` (`z < 8`).
fn ar1_unit_sum_covariance(phi: f64, a: i64, b: i64, h0: i64) -> f64 {
    let z = -phi.ln() * b as f64;
    let bf = b as f64;
    if phi > 0.5 && (z < 0.5 || (z < 8.0 && (2.0 * z).exp() * z.powi(5) < bf * bf)) {
        ar1_unit_sum_covariance_stable(phi, a, b, h0)
    } else {
        ar1_unit_sum_covariance_direct(phi, a, b, h0)
    }
}

/// The direct form: `K = (h³ − h)/(12ε²) + φh/(2ε⁴) + c φ^h`, `ε = 1 − φ`,
/// `c = φ²/(ε⁴(1 − φ²))`.
fn ar1_unit_sum_covariance_direct(phi: f64, a: i64, b: i64, h0: i64) -> f64 {
    let delta = -phi.ln();
    let (eps, one_minus_phi2) = if phi <= 0.5 {
        (1.0 - phi, 1.0 - phi * phi)
    } else {
        (-(-delta).exp_m1(), -(-2.0 * delta).exp_m1())
    };
    let (e2, e4) = (eps * eps, eps.powi(4));
    let c = phi * phi / (e4 * one_minus_phi2);
    let poly = kink_polynomial(a, b, h0, [-1, 1, 0]) / (6.0 * e2)
        + phi / e4 * kink_polynomial(a, b, h0, [1, 0, 0]);
    let exp_sum = |x0: i64, beta: i64| -> f64 {
        let mut s = 0.0;
        for (p, ap) in A.iter().enumerate() {
            for (q, aq) in A.iter().enumerate() {
                let h = (x0 + p as i64 * a + q as i64 * beta).abs();
                s += ap * aq * phi.powf(h as f64);
            }
        }
        s
    };
    let q_exp = exp_sum(0, -b);
    let r_exp = if h0 >= 0 {
        let (pa, pb) = (phi.powf(a as f64), phi.powf(b as f64));
        phi.powf(h0 as f64) * (1.0 - pa).powi(2) * (1.0 - pb).powi(2)
    } else {
        exp_sum(h0, b)
    };
    poly + c * (q_exp - r_exp)
}

/// The stable form: `K = A₁h + A₃h³ + A₅h⁵ + c R₅(δh)`, for φ > ½ and `δb < 8`.
fn ar1_unit_sum_covariance_stable(phi: f64, a: i64, b: i64, h0: i64) -> f64 {
    let delta = -phi.ln();
    let (af, bf, h0f) = (a as f64, b as f64, h0 as f64);
    // x = δ/2 < ln2/2 and xy ≤ δb < 8: the series below converge within their 40 terms.
    let x = 0.5 * delta;
    let pre = delta.exp() * (x / x.sinh()).powi(5) / x.cosh();
    let a1 = pre / 192.0 * odd_series_from(5, x, &|n| 2f64.powi(n + 2) - 2f64.powi(2 * n - 1));
    let a3 = pre / 48.0 * odd_series_from(5, x, &|n| (4f64.powi(n) - 2f64.powi(n + 1)) / 8.0);
    let a5 = -pre / 240.0;
    let poly = 2.0
        * (a1 * kink_polynomial(a, b, h0, [1, 0, 0])
            + a3 * kink_polynomial(a, b, h0, [0, 1, 0])
            + a5 * kink_polynomial(a, b, h0, [0, 0, 1]));
    // c [R₅(δy) − R₅(−δy)] = −(pre/32) y⁵ Σ_{n ≥ 7 odd} 2ⁿ (xy)^{n−5}/n!
    let tail = kink_corrections(a, b, h0, &|y| {
        y.powi(5) * odd_series_from(7, x * y, &|n| 2f64.powi(n))
    });
    // c (1 − φ^a)² (1 − φ^b)² (φ^{−2b} − φ^{h0}) with c = pre/(64 x⁵).
    let ua = -(-delta * af).exp_m1() / x;
    let ub = -(-delta * bf).exp_m1() / x;
    let smooth = pre / 64.0 * ua * ua * ub * ub / x
        * (2.0 * delta * bf).exp()
        * -(-delta * (h0f + 2.0 * bf)).exp_m1();
    smooth + poly - pre / 32.0 * tail
}

/// `Σ_{n = n0, n0+2, …} coeff(n) z^{n−5} / n!` (`n0 ≥ 5` odd, `|z| < 1`), 40 terms.
fn odd_series_from(n0: i32, z: f64, coeff: &dyn Fn(i32) -> f64) -> f64 {
    let mut term = z.powi(n0 - 5) / (1..=n0).map(f64::from).product::<f64>();
    let mut sum = 0.0;
    let mut n = n0;
    while n < n0 + 80 {
        sum += coeff(n) * term;
        term *= z * z / (f64::from(n + 1) * f64::from(n + 2));
        n += 2;
    }
    sum
}

/// `D_ij`, with `cov(Σ_e W_i(e), Σ_e W_j(e)) = 2 D_ij / (τ_i τ_j)` (module docs), for scales
/// `ti`, `tj` (even, ≤ n) on a record of `n` samples.
fn sum_covariance(model: &Model, ti: u64, tj: u64, n: usize) -> f64 {
    let (a, b) = (ti.max(tj) / 2, ti.min(tj) / 2);
    let (a, b) = (a as i64, b as i64);
    let h0 = n as i64 + 1 - 2 * a - 2 * b;
    model
        .terms
        .iter()
        .map(|t| term_sum_covariance(t, a, b, h0))
        .sum()
}

/// `V` for the fitted `model` at scales `taus` of a record of `n` samples.
pub(crate) fn gaussian_covariance(model: &Model, taus: &[u64], n: usize) -> DMatrix<f64> {
    let mut v = noise_covariance(model, taus, n);
    let omega: f64 = model
        .terms
        .iter()
        .map(|t| match *t {
            Term::Drift { omega } => omega,
            _ => 0.0,
        })
        .sum();
    if omega != 0.0 {
        let j = taus.len();
        for i in 0..j {
            for l in i..j {
                let mm = (n as f64 - taus[i] as f64 + 1.0) * (n as f64 - taus[l] as f64 + 1.0);
                let d = sum_covariance(model, taus[i], taus[l], n);
                v[(i, l)] += omega * omega * (d / (2.0 * mm));
                v[(l, i)] = v[(i, l)];
            }
        }
    }
    v
}

/// The noise part `2/(M_i M_j) Σ_k n_ij(k) C_ij(k)²` of `V` (all of it without a drift).
fn noise_covariance(model: &Model, taus: &[u64], n: usize) -> DMatrix<f64> {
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

    /// Neumaier-compensated sum.
    fn compensated(terms: impl Iterator<Item = f64>) -> f64 {
        let (mut sum, mut comp) = (0.0_f64, 0.0_f64);
        for t in terms {
            let s = sum + t;
            comp += if sum.abs() >= t.abs() {
                (sum - s) + t
            } else {
                (t - s) + sum
            };
            sum = s;
        }
        sum + comp
    }

    /// Weights `α_t` of `Σ_e W(e) = Σ_t α_t X_t`, summed tap by tap over the `N − τ + 1`
    /// coefficients (no telescoping).
    fn sum_weights(tau: usize, n: usize) -> Vec<f64> {
        let mut w = vec![0.0; n];
        for e in tau..=n {
            for (l, tap) in taps(tau).iter().enumerate() {
                w[e - 1 - l] += tap;
            }
        }
        w
    }

    /// `cov(X_t, X_u)` of one term. The weights sum to zero, so a constant can be added to it:
    /// the random walk starts at 0 (`γ² min(t, u)`), the AR1 uses `s²(φ^|t−u| − 1)`, which is
    /// better conditioned near φ = 1 than `s² φ^|t−u|` (and `1 − φ²` from `ln φ`, exact there).
    fn sample_covariance(term: &Term, t: usize, u: usize) -> f64 {
        let d = t.abs_diff(u);
        match *term {
            Term::White { sigma2 } => sigma2 * f64::from(u8::from(d == 0)),
            Term::Quantization { q2 } => q2 * [2.0, -1.0].get(d).copied().unwrap_or(0.0),
            Term::RandomWalk { gamma2 } => gamma2 * t.min(u) as f64,
            Term::Ar1 { phi, sigma2 } => {
                let ln_phi = phi.ln();
                sigma2 / -(2.0 * ln_phi).exp_m1() * (d as f64 * ln_phi).exp_m1()
            }
            Term::Drift { .. } => 0.0,
        }
    }

    #[test]
    fn coefficient_sum_covariance_matches_the_sample_double_sum() {
        // cov(Σ_e W_i(e), Σ_e W_j(e)) = Σ_t Σ_u α^i_t α^j_u cov(X_t, X_u), term by term, over all
        // scale pairs, for record lengths with and without overlapping ends (τ_i + τ_j > N + 1)
        // and AR1s on both sides of the switch between the direct and the stable form.
        let terms = [
            Term::White { sigma2: 1.7 },
            Term::Quantization { q2: 0.6 },
            Term::RandomWalk { gamma2: 0.3 },
            Term::Ar1 {
                phi: 0.2,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 0.5,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 0.7,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 0.99,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 0.999,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 0.99999,
                sigma2: 1.0,
            },
            Term::Ar1 {
                phi: 1.0 - 1e-9,
                sigma2: 1.0,
            },
        ];
        let mut worst = 0.0_f64;
        for n in [200_usize, 256, 257, 1000, 2048] {
            let taus: Vec<usize> = (1..=n.ilog2()).map(|j| 1 << j).collect();
            let weights: Vec<Vec<f64>> = taus.iter().map(|&t| sum_weights(t, n)).collect();
            let support = |w: &[f64]| -> Vec<(usize, f64)> {
                w.iter()
                    .enumerate()
                    .filter(|(_, &x)| x != 0.0)
                    .map(|(t, &x)| (t, x))
                    .collect()
            };
            let supports: Vec<_> = weights.iter().map(|w| support(w)).collect();
            for term in &terms {
                let model = Model { terms: vec![*term] };
                let brute = |i: usize, l: usize| {
                    compensated(supports[i].iter().flat_map(|&(t, wt)| {
                        supports[l]
                            .iter()
                            .map(move |&(u, wu)| wt * wu * sample_covariance(term, t, u))
                    }))
                };
                let diag: Vec<f64> = (0..taus.len()).map(|i| brute(i, i)).collect();
                for i in 0..taus.len() {
                    for l in 0..taus.len() {
                        let (ti, tl) = (taus[i] as f64, taus[l] as f64);
                        let got = 2.0 * sum_covariance(&model, taus[i] as u64, taus[l] as u64, n)
                            / (ti * tl);
                        let want = brute(i, l);
                        let err = (got - want).abs() / (diag[i] * diag[l]).sqrt();
                        worst = worst.max(err);
                        assert!(
                            err < 1e-10,
                            "{term:?} N {n} τ {ti} {tl}: {got:e} vs {want:e} ({err:e})"
                        );
                    }
                }
            }
        }
        eprintln!("largest error relative to the diagonal: {worst:e}");
    }

    #[test]
    fn ar1_sum_covariance_forms_agree_where_they_switch() {
        // Both forms hold everywhere; just below the switch for b = 200 (δb ≈ 2.72) they agree.
        let phi: f64 = 0.9865;
        let delta = -phi.ln();
        let b = 200_i64;
        let z = delta * b as f64;
        assert!((2.0 * z).exp() * z.powi(5) < (b * b) as f64 && z > 2.7);
        for (a, n) in [(b, 4 * b + 10), (4 * b, 20 * b), (4 * b, 8 * b + 2)] {
            let h0 = n + 1 - 2 * a - 2 * b;
            let stable = ar1_unit_sum_covariance(phi, a, b, h0);
            let direct = ar1_unit_sum_covariance_direct(phi, a, b, h0);
            assert!(
                (stable - direct).abs() < 1e-11 * stable.abs(),
                "{a} {n}: {stable} vs {direct}"
            );
        }
    }

    #[test]
    fn drift_adds_the_mean_cross_term_to_v() {
        // V(with drift) − V(noise only) = 4 c_i c_j cov(w̄_i, w̄_j), c = ωτ/4, summed pair by pair.
        let omega = 0.05;
        for spec in ["wn", "rw", "ar1"] {
            let theta = match spec {
                "ar1" => vec![0.95, 1.0],
                _ => vec![1.0],
            };
            let noise = ModelSpec::parse(spec).unwrap().model(&theta);
            let mut with_drift = noise.clone();
            with_drift.terms.push(Term::Drift { omega });
            let n = 300_usize;
            let taus = [2_u64, 8, 32, 256];
            let dv =
                gaussian_covariance(&with_drift, &taus, n) - gaussian_covariance(&noise, &taus, n);
            for (i, &ti) in taus.iter().enumerate() {
                for (l, &tl) in taus.iter().enumerate() {
                    let (mi, ml) = (ti as f64 / 2.0, tl as f64 / 2.0);
                    let sum = compensated((ti as usize..=n).flat_map(|e| {
                        let noise = &noise;
                        (tl as usize..=n)
                            .map(move |e2| cross_covariance(noise, mi, ml, e2 as f64 - e as f64))
                    }));
                    let mm = ((n - ti as usize + 1) * (n - tl as usize + 1)) as f64;
                    let (ci, cl) = (omega * ti as f64 / 4.0, omega * tl as f64 / 4.0);
                    let want = 4.0 * ci * cl * sum / mm;
                    assert!(
                        (dv[(i, l)] - want).abs() < 1e-9 * want.abs(),
                        "{spec} {ti} {tl}: {} vs {want}",
                        dv[(i, l)]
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
