//! The magnetic (heading) stage: the paper's vector filter or the heading-only model, and the
//! magnetometer gate with its online reference.

use crate::estimate::FieldUncertainty;
use crate::real::{all_finite, max, min};
use crate::rest::{growing_memory_gain, lowpass_gain};
use crate::stage::{Restart, VectorKf};
use crate::state::{FieldCandidate, FieldState, MagneticState};
use crate::vector::{cov_to_na, from_na, product, to_na, unit, Vec3};
use crate::{FieldReference, MagGate, MagneticModel, Outcome, Real, Rejection, Settings};
use nalgebra::{Matrix3, Vector3};

/// How long a run of samples outside [`MagGate::glitch_ratio`]'s limits lasts before it is
/// taken as the field rather than glitches, s.
pub const MAG_GLITCH_RUN_TIME: f64 = 1.0;

/// What the magnetic stage needs to know about the moment of a magnetometer sample.
pub(crate) struct Context<T> {
    /// The gravity estimate, body axes, m/s².
    pub gravity: Vector3<T>,
    /// Time since the previous magnetometer sample (the time step of the gate's low-passes and
    /// timers), s.
    pub sample_dt: T,
    /// The last gyro time step, s.
    pub gyro_dt: T,
    /// The last bias-corrected angular rate magnitude, rad/s.
    pub rate: T,
    /// `Some(fast_time)` during the start-up phase.
    pub startup_fast_time: Option<T>,
    /// Whether start-up is configured at all (growing-memory gains).
    pub growing_memory: bool,
    /// The unit down vector of `gravity`, computed once up front when the settings use it (the
    /// dip gate, the heading gate and the heading model's correction do; the paper's Eq 14 gate
    /// and vector model do not).
    pub down: Option<Vector3<T>>,
}

impl<T: Real> Context<T> {
    /// Unit down vector of the gravity estimate, body axes.
    #[inline(always)]
    pub(crate) fn down(&self) -> Vector3<T> {
        self.down.unwrap_or_else(|| unit(&self.gravity))
    }
}

/// The magnetic stage's time update (what [`MagneticState::predicted`] changes).
pub(crate) struct PredictedField<T> {
    /// The propagated field estimate.
    pub field: FieldState<T>,
    /// The propagated gate low-pass, body axes.
    pub filtered: Vec3<T>,
}

/// The dip angle of field `m` below the horizontal plane of unit down vector `down`, rad:
/// `atan2(m·d, ‖m_h‖)` with `‖m_h‖² = ‖m‖² − (m·d)²` (clamped at 0 against rounding). Not `asin`:
/// `libm`'s `asinf` works in `f64` above 30°, in software on a Cortex-M4F, where `atan2f` stays
/// in `f32` (docs/speed.md).
pub(crate) fn dip_angle<T: Real>(m: &Vector3<T>, down: &Vector3<T>) -> T {
    let vertical = m.dot(down);
    let horizontal = max(m.norm_squared() - vertical * vertical, T::zero()).sqrt();
    vertical.atan2(horizontal)
}

/// The heading variance of a vector field estimate: `êᵀPê / ‖m_h‖²` (ê: the unit east axis),
/// rad². With `e = d × m` (`‖e‖ = ‖m_h‖`) and `u = e / max|eᵢ|` it is `uᵀPu / (‖u‖²‖e‖²)`: the
/// scaling keeps `‖e‖⁴` out of it, which underflowed for the smallest accepted fields (about
/// 1e-154 in `f64`, where the variance came out infinite or zero).
pub(crate) fn heading_variance<T: Real>(down: &Vector3<T>, m: &Vector3<T>, p: &Matrix3<T>) -> T {
    let east = down.cross(m);
    let n2 = east.norm_squared();
    if n2 > T::zero() {
        let u = east / east.amax();
        (p * u).dot(&u) / (u.norm_squared() * n2)
    } else {
        T::zero()
    }
}

/// Sine and cosine (both scaled by the product of the horizontal lengths) of the signed angle
/// from `a` to `b` about the unit axis `u`, after projecting both on the plane ⟂ u:
/// with `h = v − u(u·v)`, `(h_a × h_b)·u = (a × b)·u` and `h_a·h_b = a·b − (u·a)(u·b)`, so that
/// the products of `a` and `b` do not wait for `u`.
#[inline(always)]
fn sin_cos_about<T: Real>(u: &Vector3<T>, a: &Vector3<T>, b: &Vector3<T>) -> (T, T) {
    (a.cross(b).dot(u), a.dot(b) - u.dot(a) * u.dot(b))
}

/// A low-pass gain `dt/τ`, with the growing-memory floor `1/(n+1)` when start-up is configured.
fn gain<T: Real>(ctx: &Context<T>, tau: T, n: T) -> T {
    let a = lowpass_gain(ctx.sample_dt, tau);
    if ctx.growing_memory {
        growing_memory_gain(a, n + T::one())
    } else {
        a
    }
}

impl<T: Real> MagneticState<T> {
    /// A stage initialised to the sample `m` (field units) with gravity's down vector `down`.
    pub(crate) fn new(settings: &Settings<T>, m: &Vector3<T>, down: &Vector3<T>) -> Self {
        let field = initial_field(settings, m, down);
        let (norm, dip) = match settings.mag_gate.map(|g| g.reference) {
            Some(FieldReference::Known { norm, dip }) => {
                (norm, dip.unwrap_or_else(|| dip_angle(m, down)))
            }
            _ => (m.norm(), dip_angle(m, down)),
        };
        Self {
            field,
            filtered: from_na(m),
            reference_norm: norm,
            reference_dip: dip,
            accepted: T::one(),
            samples: T::one(),
            candidate: FieldCandidate {
                norm,
                dip,
                steady_time: T::zero(),
            },
            heading_rejected_time: T::zero(),
            last_sample: from_na(m),
            since_sample: T::zero(),
            outside_glitch_limits: T::zero(),
        }
    }

    /// The field vector estimate in body axes.
    pub(crate) fn vector(&self) -> Vector3<T> {
        match &self.field {
            FieldState::Vector(s) => to_na(s.vector),
            FieldState::Heading { vector, .. } => to_na(*vector),
        }
    }

    /// The field vector and its uncertainty, for an [`crate::Estimate`].
    pub(crate) fn uncertainty(&self) -> (Vector3<T>, FieldUncertainty<T>) {
        match &self.field {
            FieldState::Vector(s) => (
                to_na(s.vector),
                FieldUncertainty::Covariance(cov_to_na(&s.covariance)),
            ),
            FieldState::Heading {
                vector,
                heading_variance,
            } => (
                to_na(*vector),
                FieldUncertainty::HeadingVariance(*heading_variance),
            ),
        }
    }

    /// The time update over one gyro step (Eq 10 for the vector model; rotation plus heading
    /// variance growth `q_scale·uᵀSu + process_noise·dt`, `u` the vertical, for the heading
    /// model): the new field estimate and gate low-pass, to be stored with [`Self::set_predicted`].
    /// `None` when the result would not be finite.
    #[inline(always)]
    pub(crate) fn predicted(
        &self,
        settings: &Settings<T>,
        phi: &Matrix3<T>,
        psd: &Vector3<T>,
        q_scale: T,
        dt: T,
        gravity: &Vector3<T>,
    ) -> Option<PredictedField<T>> {
        let field = match (&self.field, &settings.magnetic_model) {
            (FieldState::Vector(s), _) => FieldState::Vector(
                VectorKf::from_state(s)
                    .predicted(phi, psd, q_scale)?
                    .state(),
            ),
            (
                FieldState::Heading {
                    vector,
                    heading_variance,
                },
                model,
            ) => {
                let m = product(phi, &to_na(*vector));
                let extra = match model {
                    MagneticModel::Heading(h) => h.process_noise * dt,
                    MagneticModel::Vector => T::zero(),
                };
                // gyro noise about the vertical: uᵀ S u = gᵀ S g / ‖g‖²
                let vertical_psd =
                    psd.dot(&gravity.component_mul(gravity)) / gravity.norm_squared();
                // a heading can be no more uncertain than ±π
                let variance = *heading_variance + q_scale * vertical_psd + extra;
                if !all_finite(&from_na(&m)) {
                    return None;
                }
                FieldState::Heading {
                    vector: from_na(&m),
                    heading_variance: min(variance, T::pi() * T::pi()),
                }
            }
        };
        let filtered = if settings.mag_gate.is_some_and(|g| g.filter_time.is_some()) {
            from_na(&product(phi, &to_na(self.filtered)))
        } else {
            self.filtered
        };
        all_finite(&filtered).then_some(PredictedField { field, filtered })
    }

    /// Stores a time update over `dt` seconds computed by [`Self::predicted`].
    pub(crate) fn set_predicted(&mut self, p: PredictedField<T>, dt: T) {
        self.field = p.field;
        self.filtered = p.filtered;
        self.since_sample += dt;
    }

    /// The gravity stage's tilt correction (the rotation taking `before` to `after`) applied to
    /// the carried field vector of the heading model, to first order: `m ← m + d × m`,
    /// `d = (g⁻ × g⁺)/(‖g⁻‖‖g⁺‖)`. `None` for the vector model, which is not coupled.
    #[inline(always)]
    pub(crate) fn tilt_coupled(
        &self,
        before: &Vector3<T>,
        after: &Vector3<T>,
    ) -> Option<FieldState<T>> {
        let FieldState::Heading {
            vector,
            heading_variance,
        } = self.field
        else {
            return None;
        };
        let d = before.cross(after) * (T::one() / (before.norm() * after.norm()));
        let m = to_na(vector);
        Some(FieldState::Heading {
            vector: from_na(&(m + d.cross(&m))),
            heading_variance,
        })
    }

    /// [`MagGate::glitch_ratio`]'s test of the sample `m`: more than that many times both the
    /// reference magnitude and the gate's low-passed field, or, with a low-pass
    /// ([`MagGate::filter_time`]), less than the low-passed field divided by it, unless it
    /// continues a run of such samples (at least one before it) that has lasted
    /// [`MAG_GLITCH_RUN_TIME`] since the last sample the stage took in: then the field has
    /// changed, and the low-pass restarts at `m` (averaging across a jump of that size means
    /// nothing). Counts the run in `outside_glitch_limits`.
    ///
    /// The lower limit is the low-pass's own: a field that comes back after a run taken as the
    /// field (1e100 µT, say) would otherwise wait for the low-pass to decay from the run's
    /// magnitude, 0.7 s per factor of 10 with `filter_time` 0.3 s (a minute for 1e100). Without
    /// a low-pass nothing remembers the run, and there is no lower limit.
    #[inline(always)]
    pub(crate) fn is_glitch(&mut self, g: &MagGate<T>, m: &Vector3<T>) -> bool {
        let Some(ratio) = g.glitch_ratio else {
            return false;
        };
        let filtered = to_na(self.filtered).norm_squared();
        let usual = max(self.reference_norm * self.reference_norm, filtered);
        let (m2, r2) = (m.norm_squared(), ratio * ratio);
        let above_lower = g.filter_time.is_none() || m2 * r2 >= filtered;
        if m2 <= r2 * usual && above_lower {
            self.outside_glitch_limits = T::zero();
            return false;
        }
        let lasted = self.since_sample >= T::lit(MAG_GLITCH_RUN_TIME);
        let persists = self.outside_glitch_limits >= T::one() && lasted;
        self.outside_glitch_limits += T::one();
        if persists {
            self.filtered = from_na(m);
        }
        !persists
    }

    /// The magnetometer gate for sample `m`: `Ok` to use it. Also feeds the low-pass, learns the
    /// reference from accepted samples and adopts a new steady field.
    #[inline(always)]
    pub(crate) fn gate(
        &mut self,
        g: &MagGate<T>,
        m: &Vector3<T>,
        ctx: &Context<T>,
    ) -> Result<(), Rejection> {
        let z = match g.filter_time {
            Some(tau) => {
                let f = to_na(self.filtered);
                f + (m - f) * gain(ctx, tau, self.samples)
            }
            None => *m,
        };
        let norm = z.norm();
        // the dip (a root and an atan2) only when something uses it: the Eq 14 gate alone does not
        let dip = if g.uses_dip() {
            dip_angle(&z, &ctx.down())
        } else {
            self.reference_dip
        };
        // finite inputs can still overflow; from here on every change is a convex combination
        // of finite values, so checking these keeps the whole stage finite
        if !(all_finite(&from_na(&z)) && all_finite(&[norm, dip])) {
            return Err(Rejection::Numerical);
        }
        self.filtered = from_na(&z); // without a low-pass, the last sample the gate saw
        self.samples += T::one();
        let norm_ok = (norm - self.reference_norm).abs() < g.norm_threshold * self.reference_norm;
        let dip_ok = g
            .dip_threshold
            .is_none_or(|t| (dip - self.reference_dip).abs() < t);
        let mut verdict = match (norm_ok, dip_ok) {
            (true, true) => Ok(()),
            (false, _) => Err(Rejection::MagneticNorm),
            (true, false) => Err(Rejection::MagneticDip),
        };
        if ctx.startup_fast_time.is_some() {
            verdict = Ok(());
        }
        if let Some(t_new) = g.new_field_time {
            if self.track_candidate(g, norm, dip, norm_ok && dip_ok, t_new, ctx.sample_dt) {
                verdict = Ok(());
            }
        }
        if let (Ok(()), Some(tau)) = (verdict, g.learning_time) {
            self.accepted += T::one();
            let mut a = gain(ctx, tau, self.accepted);
            if let Some(fast) = ctx.startup_fast_time {
                a = max(a, lowpass_gain(ctx.sample_dt, fast));
            }
            self.reference_norm += (norm - self.reference_norm) * a;
            self.reference_dip += (dip - self.reference_dip) * a;
        }
        verdict
    }

    /// Tracks the candidate new field; returns `true` when it has just become the reference.
    /// A sample the gate rejects either agrees with the candidate (within the gate widths around
    /// it: the candidate's mean follows it with time constant 1 s and its steady time grows) or
    /// restarts the candidate at itself; a candidate steady for `t_new` seconds is adopted.
    fn track_candidate(
        &mut self,
        g: &MagGate<T>,
        norm: T,
        dip: T,
        accepted: bool,
        t_new: T,
        dt: T,
    ) -> bool {
        let c = &mut self.candidate;
        let near = (norm - c.norm).abs() < g.norm_threshold * c.norm
            && g.dip_threshold.is_none_or(|t| (dip - c.dip).abs() < t);
        if accepted || !near {
            *c = FieldCandidate {
                norm,
                dip,
                steady_time: T::zero(),
            };
            return false;
        }
        let a = lowpass_gain(dt, T::one());
        c.norm += (norm - c.norm) * a;
        c.dip += (dip - c.dip) * a;
        c.steady_time += dt;
        if c.steady_time > t_new {
            self.reference_norm = c.norm;
            self.reference_dip = c.dip;
            c.steady_time = T::zero();
            true
        } else {
            false
        }
    }

    /// The heading-innovation gate: rejects a sample whose (low-passed) heading differs from the
    /// carried one by more than `threshold`, for at most `max_time` seconds in a row.
    /// `threshold` is given as its sine and cosine.
    #[inline(always)]
    pub(crate) fn heading_gate(
        &mut self,
        threshold: [T; 2],
        max_time: T,
        ctx: &Context<T>,
    ) -> Result<(), Rejection> {
        let u = -ctx.down();
        let (sin, cos) = sin_cos_about(&u, &self.vector(), &to_na(self.filtered));
        // |angle| > threshold without atan2: |sin|·cos(th) > cos·sin(th) (both scaled by ‖a‖‖b‖)
        let off = sin.abs() * threshold[1] > cos * threshold[0];
        if !off || ctx.startup_fast_time.is_some() {
            self.heading_rejected_time = T::zero();
            return Ok(());
        }
        self.heading_rejected_time += ctx.sample_dt;
        if self.heading_rejected_time > max_time {
            Ok(())
        } else {
            Err(Rejection::HeadingInnovation)
        }
    }

    /// The measurement update with an accepted sample `m`: [`Outcome::Accepted`], or
    /// [`Outcome::Restarted`] when the vector model's stage starts again at `m` (see
    /// [`Restart`]; its usual length is the gate's reference magnitude, its variance
    /// [`Settings::initial_mag_std`] squared).
    #[inline(always)]
    pub(crate) fn correct(
        &mut self,
        settings: &Settings<T>,
        m: &Vector3<T>,
        ctx: &Context<T>,
    ) -> Result<Outcome, Rejection> {
        let r = settings.mag_noise_std * settings.mag_noise_std;
        match (&mut self.field, &settings.magnetic_model) {
            (FieldState::Vector(s), _) => {
                let restart = Restart {
                    at: *m,
                    overdue: false,
                    length: self.reference_norm,
                    variance: settings.initial_mag_std * settings.initial_mag_std,
                };
                let mut kf = VectorKf::from_state(s);
                if !kf.correct(m, r) {
                    return Err(Rejection::Numerical);
                }
                let outcome = restart.apply(&mut kf);
                *s = kf.state();
                Ok(outcome)
            }
            (
                FieldState::Heading {
                    vector,
                    heading_variance,
                },
                model,
            ) => {
                let u = -ctx.down();
                let horizontal_squared = (m - u * u.dot(m)).norm_squared();
                if horizontal_squared.partial_cmp(&T::zero()) != Some(core::cmp::Ordering::Greater)
                {
                    return Err(Rejection::Numerical);
                }
                let timing = match model {
                    MagneticModel::Heading(h) => h
                        .timing_uncertainty
                        .map_or(T::zero(), |t| t * ctx.gyro_dt * ctx.rate),
                    MagneticModel::Vector => T::zero(),
                };
                let r_heading = r / horizontal_squared + timing * timing;
                let mut k = *heading_variance / (*heading_variance + r_heading);
                if let Some(fast) = ctx.startup_fast_time {
                    k = max(k, lowpass_gain(ctx.sample_dt, fast));
                }
                let v = to_na(*vector);
                let (sin, cos) = sin_cos_about(&u, &v, m);
                let dpsi = sin.atan2(cos);
                let next = v + u.cross(&v) * (k * dpsi);
                // Joseph form: exact for any gain, also the start-up's raised one (for the optimal
                // gain it equals (1 − k)·p)
                let variance =
                    (T::one() - k) * (T::one() - k) * *heading_variance + k * k * r_heading;
                if !(all_finite(&from_na(&next)) && variance.is_finite()) {
                    return Err(Rejection::Numerical);
                }
                *vector = from_na(&next);
                *heading_variance = variance;
                Ok(Outcome::Accepted)
            }
        }
    }
}

/// The field estimate a stage starts with at the sample `m` (field units), with gravity's down
/// vector `down`: the vector model's `m` with [`Settings::initial_mag_std`], the heading
/// model's heading with the start-up's `heading_std`, or the magnetometer noise's share of
/// `m`'s horizontal part (at most π rad).
fn initial_field<T: Real>(
    settings: &Settings<T>,
    m: &Vector3<T>,
    down: &Vector3<T>,
) -> FieldState<T> {
    match settings.magnetic_model {
        MagneticModel::Vector => {
            let var = settings.initial_mag_std * settings.initial_mag_std;
            FieldState::Vector(VectorKf::new(*m, var).state())
        }
        MagneticModel::Heading(_) => {
            let horizontal = (m - down * m.dot(down)).norm();
            // at most π: a field along the vertical (no horizontal part) says nothing of heading
            let from_noise = min(settings.mag_noise_std / horizontal, T::pi());
            let std = settings.startup.map_or(from_noise, |s| s.heading_std);
            FieldState::Heading {
                vector: from_na(m),
                heading_variance: std * std,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vertical_first_field_starts_the_heading_model_with_a_finite_variance() {
        // without start-up the heading's variance is the noise's share of the horizontal part,
        // which a field along the vertical does not have: π², not infinity (an invalid state)
        let settings = Settings::<f64> {
            startup: None,
            ..Settings::default()
        };
        let down = Vector3::new(0.0, 0.0, 1.0);
        let variance = |m: Vector3<f64>| match MagneticState::new(&settings, &m, &down).field {
            FieldState::Heading {
                heading_variance, ..
            } => heading_variance,
            FieldState::Vector(_) => panic!("the default is the heading model"),
        };
        assert_eq!(
            variance(Vector3::new(0.0, 0.0, 45.0)),
            core::f64::consts::PI.powi(2)
        );
        assert_eq!(
            variance(Vector3::new(20.0, 0.0, 45.0)),
            (settings.mag_noise_std / 20.0).powi(2)
        );
    }

    #[test]
    fn dip_angles_known_by_hand() {
        let down = Vector3::new(0.0, 0.0, 1.0);
        let (c, s) = (60f64.to_radians().cos(), 60f64.to_radians().sin());
        for (m, degrees) in [
            (Vector3::new(48.0 * c, 0.0, 48.0 * s), 60.0), // 60° down, north
            (Vector3::new(0.0, -3.0, -3.0), -45.0),        // 45° up, west
            (Vector3::new(3.0, 4.0, 0.0), 0.0),            // horizontal
            (Vector3::new(0.0, 0.0, -5.0), -90.0),         // straight up
        ] {
            let dip = dip_angle(&m, &down).to_degrees();
            assert!((dip - degrees).abs() < 1e-12, "{m:?}: {dip}° ≠ {degrees}°");
        }
        // near the vertical in f32: 1 µT horizontal under 1,000 µT vertical, 90° − 0.0573°
        let dip = dip_angle(
            &Vector3::new(1.0f32, 0.0, 1e3),
            &Vector3::new(0.0, 0.0, 1.0),
        );
        assert!(
            (dip.to_degrees() - (90.0 - 0.057_295_7)).abs() < 2e-3,
            "{dip}"
        );
    }

    #[test]
    fn a_raised_start_up_gain_keeps_the_heading_variance_honest() {
        // Level, horizontal field 20 µT north; heading variance 1e-4 rad² against a measurement
        // variance of (0.7/20)² = 1.2e-3 rad²: the optimal gain 0.075 is raised to
        // dt/fast_time = 0.5. The posterior variance of a gain k is (1 − k)²p + k²r (3.3e-4 here;
        // (1 − k)p = 5e-5 holds only for the optimal gain and would be overconfident).
        let settings = Settings::<f64>::default();
        let down = Vector3::new(0.0, 0.0, 1.0);
        let field = Vector3::new(20.0, 0.0, 40.0);
        let mut stage = MagneticState::new(&settings, &field, &down);
        let p = 1e-4;
        if let FieldState::Heading {
            heading_variance, ..
        } = &mut stage.field
        {
            *heading_variance = p;
        }
        let ctx = Context {
            gravity: down * 9.81,
            sample_dt: 0.5,
            gyro_dt: 0.01,
            rate: 0.0,
            startup_fast_time: Some(1.0),
            growing_memory: true,
            down: None,
        };
        let turned = Vector3::new(20.0 * 0.01f64.cos(), 20.0 * 0.01f64.sin(), 40.0);
        stage.correct(&settings, &turned, &ctx).unwrap();
        let r = (settings.mag_noise_std / 20.0).powi(2);
        let (k, expected) = (0.5, 0.25 * p + 0.25 * r);
        assert!(p / (p + r) < k, "the gain is raised");
        let FieldState::Heading {
            heading_variance, ..
        } = stage.field
        else {
            panic!("heading model");
        };
        assert!(
            (heading_variance - expected).abs() < 1e-15,
            "{heading_variance} vs {expected}"
        );
    }
}
