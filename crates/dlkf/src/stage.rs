//! One 3-state linear Kalman filter tracking a navigation-fixed vector in body axes
//! (paper Eqs 10–13 with `H = I`). The gravity stage and the magnetic stage are two of these.

use crate::real::all_finite;
use crate::vector::{
    cov_from_na, cov_to_na, from_na, mat_to_na, product, product_transposed, symmetric_product,
    to_na, Mat3, Vec3,
};
use crate::{Outcome, Real};
use nalgebra::{Matrix3, Vector3};

/// The inspectable, restorable state of one stage: the vector estimate and its covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StageState<T> {
    /// The estimated vector in body axes (gravity: m/s², pointing down; field: magnetometer units).
    pub vector: Vec3<T>,
    /// Its error covariance `P` (row-major, symmetric positive definite), units².
    pub covariance: Mat3<T>,
}

/// The transition matrix `Φ = exp(−[ω×]·dt)` of Eq 11 in closed form (Rodrigues):
/// `Φ = I − (sin a/a)[v×] + ((1 − cos a)/a²)[v×]²` with `v = ω·dt`, `a = ‖v‖` (method-notes §1.1),
/// written out entry by entry (`[v×]² = vvᵀ − a²I`), which skips the products with the zeros
/// of `[v×]` and `I` that a generic matrix expression would compute.
#[inline(always)]
pub(crate) fn transition<T: Real>(omega: &Vector3<T>, dt: T) -> Matrix3<T> {
    let v = omega * dt;
    let (sinc, cosc) = rodrigues_coefficients(v.norm_squared());
    let (s, c) = (v * sinc, v * cosc);
    let (xx, yy, zz) = (c.x * v.x, c.y * v.y, c.z * v.z);
    let (xy, xz, yz) = (c.x * v.y, c.x * v.z, c.y * v.z);
    let one = T::one();
    Matrix3::new(
        one - (yy + zz),
        xy + s.z,
        xz - s.y,
        xy - s.z,
        one - (xx + zz),
        yz + s.x,
        xz + s.y,
        yz - s.x,
        one - (xx + yy),
    )
}

/// `(sin a / a, (1 − cos a) / a²)` from `a²`. Below `a = 1/4` (a rotation of 14° in one sample)
/// by their Taylor series to `a¹²`, whose truncation error (< 3·10⁻²¹) is far below `f64`
/// rounding; this needs neither a square root nor `sin`/`cos`, and is exact as `a → 0`.
#[inline(always)]
fn rodrigues_coefficients<T: Real>(a2: T) -> (T, T) {
    if a2 < T::lit(0.0625) {
        // Σ (−a²)ᵏ/(2k+1)!  and  Σ (−a²)ᵏ/(2k+2)!, by Estrin's scheme in x = −a²: three
        // dependent multiply-adds instead of Horner's seven (Φ starts every sample's update)
        let x = -a2;
        let x2 = x * x;
        let x4 = x2 * x2;
        let series = |c: [f64; 7]| {
            // each coefficient converted on its own: a `map` over the array stays a loop of
            // run-time f64 → f32 conversions at opt-level "s" (soft-float on a Cortex-M4F,
            // docs/speed.md)
            let lit = |k: usize| T::lit(c[k]);
            let low = (lit(0) + lit(1) * x) + (lit(2) + lit(3) * x) * x2;
            let high = (lit(4) + lit(5) * x) + lit(6) * x2;
            low + high * x4
        };
        let sinc = series([
            1.0,
            1.0 / 6.0,
            1.0 / 120.0,
            1.0 / 5040.0,
            1.0 / 362_880.0,
            1.0 / 39_916_800.0,
            1.0 / 6_227_020_800.0,
        ]);
        let cosc = series([
            1.0 / 2.0,
            1.0 / 24.0,
            1.0 / 720.0,
            1.0 / 40_320.0,
            1.0 / 3_628_800.0,
            1.0 / 479_001_600.0,
            1.0 / 87_178_291_200.0,
        ]);
        return (sinc, cosc);
    }
    let a = a2.sqrt();
    let (s, c) = (a * T::lit(0.5)).sin_cos();
    // sin a = 2 sin(a/2) cos(a/2), 1 − cos a = 2 sin²(a/2): accurate for every a
    (T::lit(2.0) * s * c / a, T::lit(2.0) * s * s / a2)
}

/// `Q = scale · L S Lᵀ` with `L = −[x×]` (Eq 17–18) and `S = diag(psd)`, written out
/// (`(L S Lᵀ)₀₀ = z²s₁ + y²s₂`, `(L S Lᵀ)₀₁ = −xy·s₂`, …).
#[inline(always)]
pub(crate) fn process_noise<T: Real>(x: &Vector3<T>, psd: &Vector3<T>, scale: T) -> Matrix3<T> {
    let s = psd * scale;
    let (xx, yy, zz) = (x.x * x.x, x.y * x.y, x.z * x.z);
    let (xy, xz, yz) = (-x.x * x.y * s.z, -x.x * x.z * s.y, -x.y * x.z * s.x);
    Matrix3::new(
        zz * s.y + yy * s.z,
        xy,
        xz,
        xy,
        zz * s.x + xx * s.z,
        yz,
        xz,
        yz,
        yy * s.x + xx * s.y,
    )
}

/// A 3-state linear Kalman filter with `H = I` and `R = r·I`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct VectorKf<T: Real> {
    pub(crate) x: Vector3<T>,
    pub(crate) p: Matrix3<T>,
}

/// When a measurement update starts a stage again from the measurement instead.
///
/// A rotation keeps the vector's length, and a correction towards a measurement of about that
/// length less than 120° away leaves more than half of it. Only a measurement far on the other
/// side leaves less: the sensor turned over while the gyro did not report it (it was off, lost or
/// saturated). The linear update then takes the vector through zero, where `Q` (which grows with
/// its square, Eq 17) and the cap on `P⁻` (its squared length) vanish, and the gain with them:
/// the stage would stay near zero length for minutes. So when the corrected vector is shorter
/// than half of both [`Self::length`] and the raw sample [`Self::at`] (or the measurements have
/// pointed away for too long: [`Self::overdue`]), the stage is set to that sample, with
/// `variance·I`, as at initialisation ([`Self::apply`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Restart<T: Real> {
    /// The raw sample to start from (the measurement itself, or the sample a low-pass
    /// measurement was made of: a low-pass across the turn passes through zero too).
    pub(crate) at: Vector3<T>,
    /// Start again whatever the update gives: the measurements have pointed away from the vector
    /// for too long ([`crate::FAR_SIDE_RESTART_TIME`]).
    pub(crate) overdue: bool,
    /// The vector's usual length (gravity: [`crate::Settings::gravity`]; the field: the gate's
    /// reference magnitude), its units.
    pub(crate) length: T,
    /// The variance of each component after a restart, units².
    pub(crate) variance: T,
}

impl<T: Real> Restart<T> {
    /// After a correction of `kf`: starts it again at [`Self::at`] when that is of about the
    /// usual length (within half of [`Self::length`], as a sample that initialises the gravity
    /// stage) and the stage is [`Self::overdue`] or its vector shorter than half of both.
    #[inline(always)]
    pub(crate) fn apply(&self, kf: &mut VectorKf<T>) -> Outcome {
        let x2 = kf.x.norm_squared() * T::lit(4.0);
        let at2 = self.at.norm_squared();
        let needed = self.overdue || x2 < self.length * self.length && x2 < at2;
        if needed && crate::real::near_length(at2, self.length) {
            *kf = VectorKf::new(self.at, self.variance);
            Outcome::Restarted
        } else {
            Outcome::Accepted
        }
    }
}

impl<T: Real> VectorKf<T> {
    /// A stage initialised to the measurement `z` with covariance `variance·I`.
    pub(crate) fn new(z: Vector3<T>, variance: T) -> Self {
        Self {
            x: z,
            p: Matrix3::identity() * variance,
        }
    }

    pub(crate) fn from_state(s: &StageState<T>) -> Self {
        Self {
            x: to_na(s.vector),
            p: cov_to_na(&s.covariance),
        }
    }

    pub(crate) fn state(&self) -> StageState<T> {
        StageState {
            vector: from_na(&self.x),
            covariance: cov_from_na(&self.p),
        }
    }

    /// Time update: `x⁻ = Φx`, `P⁻ = ΦPΦᵀ + Q(x̂_{k−1})` (Eq 10, Q evaluated at the previous
    /// posterior, method-notes §1.4). The predicted stage, or `None` if it would not be finite.
    ///
    /// An uncertainty larger than the vector itself carries no information, so when
    /// `tr P⁻ > ‖x‖²` (after a gap of minutes without measurements) `P⁻` is reset to `‖x‖²/3·I`;
    /// this keeps `P⁻ + R` well conditioned for the next update.
    ///
    /// `Q` has no component along `x` (a rotation keeps the vector's length), so the variance
    /// along it shrinks like `r/n` with every correction, while the rounding of `ΦPΦᵀ` (about
    /// `ε·tr P⁻` per step) random-walks it: in `f32` with a quiet sensor (`accel_noise_std`
    /// ≤ 5e-3 m/s²) it turned negative within 2,600–170,000 steps at 100 Hz, the covariance was
    /// no longer positive definite, and with ≤ 1e-4 m/s² the estimate diverged
    /// (`examples/f32_quiet_accelerometer.rs`). In `f32`, [`Real::COVARIANCE_FLOOR`]` · tr Q`
    /// is therefore added to each variance: a steady inflow, which outgrows that random walk
    /// within a few steps, and a small fraction of the gyro's own process noise.
    #[inline(always)]
    pub(crate) fn predicted(&self, phi: &Matrix3<T>, psd: &Vector3<T>, q_scale: T) -> Option<Self> {
        let mut q = process_noise(&self.x, psd, q_scale);
        if let Some(c) = T::COVARIANCE_FLOOR {
            // relative to `Q`, not `P`: during a gyro-only stretch a floor relative to `P` would
            // make it grow exponentially. Written out: at opt-level "s" a loop stays a loop.
            let floor = (q[(0, 0)] + q[(1, 1)] + q[(2, 2)]) * c;
            q[(0, 0)] += floor;
            q[(1, 1)] += floor;
            q[(2, 2)] += floor;
        }
        let mut next = Self {
            x: product(phi, &self.x),
            // ΦP as ΦPᵀ: P is exactly symmetric (a state restored by `set_state`, which allows an
            // asymmetry of 1e-6, until its first prediction)
            p: symmetric_product(&product_transposed(phi, &self.p), phi) + q,
        };
        let cap = self.x.norm_squared();
        if next.p.trace() > cap {
            next.p = Matrix3::identity() * (cap / T::lit(3.0));
        }
        next.is_finite().then_some(next)
    }

    /// Measurement update with `H = I`, `R = r·I` (Eq 13): `K = P⁻(P⁻ + rI)⁻¹`,
    /// `x = x⁻ + K(z − x⁻)`. Because `P⁻` and `P⁻ + rI` commute, `K` is symmetric (only its
    /// upper triangle is computed) and the Joseph form `(I−K)P⁻(I−K)ᵀ + rKKᵀ` equals
    /// `(I−K)P⁻ = r·K` exactly, which is the posterior: symmetric positive definite by construction.
    /// Returns `false` (state unchanged) when `S = P⁻ + rI` cannot be inverted. A caller then
    /// asks [`Restart::apply`] whether the stage must start again.
    ///
    /// `K` does not depend on the unit of the measured vector, but `det S` grows with its cube:
    /// with variances outside about 5e-11 … 3e10 units² in `f32` (a magnetometer read in tesla: a
    /// noise of 1e-7 T is a variance of 1e-14 T²; 5e-98 … 3e97 in `f64`) it leaves the range
    /// [`gain`] accepts, and the gain is taken again of `P⁻/r`, whose `K = (P⁻/r)(P⁻/r + I)⁻¹` is
    /// the same ([`scaled_gain`], out of line: inlined, the retry made the paper preset's 9D
    /// update 18 % slower on an Intel Xeon, with no clear difference on an AMD EPYC, although the
    /// usual units never take it; docs/speed.md).
    #[inline(always)]
    pub(crate) fn correct(&mut self, z: &Vector3<T>, r: T) -> bool {
        let k = match gain(&self.p, r) {
            Some(k) => k,
            None => match scaled_gain(&self.p, r) {
                Some(k) => k,
                None => return false,
            },
        };
        let x = self.x + product(&k, &(z - self.x));
        let p = k * r;
        let next = Self { x, p };
        if !next.is_finite() {
            return false;
        }
        *self = next;
        true
    }

    /// `true` when the vector and the covariance (exactly symmetric: its upper triangle) are
    /// finite.
    fn is_finite(&self) -> bool {
        let (x, p) = (&self.x, &self.p);
        all_finite(&[
            x.x,
            x.y,
            x.z,
            p[(0, 0)],
            p[(0, 1)],
            p[(0, 2)],
            p[(1, 1)],
            p[(1, 2)],
            p[(2, 2)],
        ])
    }
}

/// The Kalman gain `K = P(P + rI)⁻¹` for a covariance `p` and a measurement variance `r`, as
/// `P·adj(S)·(1/det S)` with `S = P + rI`: the product with the adjugate does not wait for the
/// division, and scaling `K` before it is used keeps every later product in range (`P·adj(S)`
/// is of the order of `det S`). `None` unless `MIN_POSITIVE/ε ≤ det S ≤ MAX·ε`, where `det S`
/// keeps its relative precision (it is not subnormal) and `1/det S` and the products with it stay
/// finite: a positive definite `S` of usual size; see [`VectorKf::correct`] for the others.
#[inline(always)]
fn gain<T: Real>(p: &Matrix3<T>, r: T) -> Option<Matrix3<T>> {
    let mut s = *p;
    for i in 0..3 {
        s[(i, i)] += r; // S = P + rI
    }
    let (adjugate, det) = symmetric_adjugate(&s);
    let eps = T::default_epsilon();
    let in_range = det >= T::MIN_POSITIVE / eps && det <= T::MAX * eps;
    in_range.then(|| symmetric_product(p, &adjugate) * (T::one() / det))
}

/// [`gain`] of `P/r` and `1`: the same `K`, for a `det S` out of range.
#[cold]
#[inline(never)]
fn scaled_gain<T: Real>(p: &Matrix3<T>, r: T) -> Option<Matrix3<T>> {
    gain(&(p * (T::one() / r)), T::one())
}

/// The adjugate (the matrix of cofactors, 6 unique entries) and the determinant of a symmetric
/// 3×3 matrix: `S⁻¹ = adj(S)/det S`.
#[inline(always)]
fn symmetric_adjugate<T: Real>(s: &Matrix3<T>) -> (Matrix3<T>, T) {
    let (a, b, c) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (d, e, f) = (s[(1, 1)], s[(1, 2)], s[(2, 2)]);
    let c00 = d * f - e * e;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let c11 = a * f - c * c;
    let c12 = b * c - a * e;
    let c22 = a * d - b * b;
    let det = a * c00 + b * c01 + c * c02;
    let adjugate = Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, c22);
    (adjugate, det)
}

/// `true` when `s` can be restored: its vector's squared length is neither zero (a vector of
/// 1e-170, whose square underflows to zero, has no direction the filter can compute) nor
/// infinite (the time update's `Q` grows with it), and its covariance is
/// finite with room for the time update (`ΦPΦᵀ` sums nine products of its entries with those of
/// `Φ`, at most 1: sixteen times its largest entry must be finite), symmetric (to 1e-6 of its
/// largest entry) and positive definite. Positive definiteness
/// is tested on the correlations `ρᵢⱼ = Pᵢⱼ/√(PᵢᵢPⱼⱼ)` (a positive diagonal, `|ρᵢⱼ| ≤ 1`, and a
/// correlation determinant `1 + 2ρ₀₁ρ₀₂ρ₁₂ − ρ₀₁² − ρ₀₂² − ρ₁₂²` of at least −1e-5), which does
/// not depend on the covariance's scale and tolerates the large condition numbers of a long
/// gyro-only propagation. Nothing here is squared but the vector, so every state the filter
/// makes passes: a covariance of 5e290 units² (from a field of 1e150), a vector whose square is
/// subnormal (a field of 1.5e-154 after a correction, or 1e-160).
pub(crate) fn valid_stage_state<T: Real>(s: &StageState<T>) -> bool {
    let p = mat_to_na(&s.covariance);
    let (x2, size) = (to_na(s.vector).norm_squared(), p.amax());
    let sized = x2.is_finite() && x2 > T::zero() && (size * T::lit(16.0)).is_finite();
    let symmetric = (p - p.transpose()).amax() <= T::lit(1e-6) * size;
    if !(sized && symmetric && (0..3).all(|i| p[(i, i)] > T::zero())) {
        return false;
    }
    let rho = |i: usize, j: usize| p[(i, j)] / (p[(i, i)].sqrt() * p[(j, j)].sqrt());
    let (r01, r02, r12) = (rho(0, 1), rho(0, 2), rho(1, 2));
    let one = T::lit(1.000_001);
    let det = T::one() + T::lit(2.0) * r01 * r02 * r12 - (r01 * r01 + r02 * r02 + r12 * r12);
    [r01, r02, r12].iter().all(|r| r.abs() <= one) && det >= T::lit(-1e-5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::skew;

    #[test]
    fn process_noise_matches_l_s_lt() {
        let x = Vector3::new(1.5, -2.0, 9.0);
        let psd = Vector3::new(1e-3, 2e-3, 3e-3);
        let l = -skew(&x);
        let expected = l * Matrix3::from_diagonal(&psd) * l.transpose() * 0.01;
        assert!((process_noise(&x, &psd, 0.01) - expected).norm() < 1e-15);
    }

    #[test]
    fn transition_is_the_matrix_exponential() {
        // exp(−[ω×]dt) by its power series, 30 terms
        let w = Vector3::new(0.7, -1.1, 2.3);
        let a = -skew(&w) * 0.37;
        let (mut term, mut sum) = (Matrix3::identity(), Matrix3::identity());
        for k in 1..30 {
            term = term * a / k as f64;
            sum += term;
        }
        assert!((transition(&w, 0.37) - sum).norm() < 1e-14);
        // inside the series branch (a = 0.13 and a just below 1/4) and just above it
        for dt in [0.05, 0.0935, 0.0946] {
            let a = -skew(&w) * dt;
            let (mut term, mut sum) = (Matrix3::identity(), Matrix3::identity());
            for k in 1..30 {
                term = term * a / k as f64;
                sum += term;
            }
            assert!((transition(&w, dt) - sum).norm() < 1e-15, "dt {dt}");
        }
        let tiny = Vector3::new(1e-12, 0.0, 0.0);
        assert!(
            (transition(&tiny, 0.01) - (Matrix3::identity() - skew(&tiny) * 0.01)).norm() < 1e-20
        );
    }
}
