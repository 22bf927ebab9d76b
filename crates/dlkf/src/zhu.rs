//! Method B, the paper's comparison filter (Table 2): the 6-state linear Kalman filter of
//! Zhu et al. (Measurement 2007) with state `[m^b; g^b]`, as reconstructed in method-notes §2.
//!
//! Both vectors are rotated by the same noisy gyro, so the process noise has cross-covariance
//! blocks `dt²·L(m̂) R_g L(ĝ)ᵀ`; through them a magnetometer update also moves the gravity
//! estimate, which is why a magnetic disturbance corrupts roll and pitch in this method.
//! A forgetting factor `λ` inflates the predicted covariance (fading memory). There is no Eq 14
//! gate; the accelerometer uses the same adaptive covariance as Method A.

use crate::estimate::FieldUncertainty;
use crate::filter::sequential_measurements;
use crate::frame::declination_sin_cos;
use crate::real::{checked_gyro, checked_vector};
use crate::stage::transition;
use crate::vector::{from_na, skew};
use crate::{
    Estimate, OrientationFilter, Outcome, Real, Rejection, Report, Settings, SettingsError,
    UpdateReport, Vec3,
};
use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

/// The transition matrix used by Method B for each 3-vector block.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ZhuTransition {
    /// `Φ = exp(−[ω×]dt)`, the same as Method A. The default.
    #[default]
    Exact,
    /// `Φ = I − [ω×]dt`, the first-order form of Zhu & Zhou 2004.
    FirstOrder,
}

/// Settings of Method B.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        default,
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct ZhuSettings<T> {
    /// Noise, frame, gravity, declination and accelerometer adaptation settings shared with
    /// Method A (its extensions and magnetometer gates are not used by Method B, nor
    /// [`crate::MagGate::glitch_ratio`]: a magnetometer glitch is taken in, and since Method B's
    /// joint state couples the field to gravity, it can tilt the attitude, as in the paper's
    /// Table 2 comparison; the gyro's and accelerometer's glitch limits and
    /// [`Settings::max_time_step`] apply). Default
    /// [`Settings::paper`].
    pub base: Settings<T>,
    /// Forgetting factor `λ ∈ [0.5, 1]`: `P⁻ = ΦPΦᵀ/λ + Q`; 1 is the ordinary Kalman filter.
    /// Below 0.5 the covariance would more than double every step. Default 0.999 (the value
    /// used by Zhu et al. is not known; method-notes §2).
    pub forgetting_factor: T,
    /// The transition matrix. Default [`ZhuTransition::Exact`].
    pub transition: ZhuTransition,
}

impl<T: Real> Default for ZhuSettings<T> {
    fn default() -> Self {
        Self {
            base: Settings::paper(),
            forgetting_factor: T::lit(0.999),
            transition: ZhuTransition::Exact,
        }
    }
}

impl<T: Real> ZhuSettings<T> {
    /// Checks the base settings and `0.5 ≤ λ ≤ 1`.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.base.validate()?;
        let l = self.forgetting_factor;
        if l >= T::lit(0.5) && l <= T::one() {
            Ok(())
        } else {
            Err(SettingsError {
                field: "forgetting_factor",
                requirement: "in [0.5, 1]",
            })
        }
    }
}

/// Method B: one 6-state linear Kalman filter on `[m^b; g^b]` (Zhu et al. 2007).
#[derive(Clone, Debug)]
pub struct Zhu<T: Real> {
    settings: ZhuSettings<T>,
    /// `[m^b; g^b]`; the field half is zero (with zero covariance) until initialised.
    x: Vector6<T>,
    p: Matrix6<T>,
    gravity_ready: bool,
    field_ready: bool,
    last_rate_squared: T,
    /// Sine and cosine of the declination setting.
    declination: [T; 2],
}

const FIELD: usize = 0;
const GRAVITY: usize = 3;

impl<T: Real> Zhu<T> {
    /// A filter with the given settings, not yet initialised.
    pub fn new(settings: ZhuSettings<T>) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            declination: declination_sin_cos(settings.base.declination),
            settings,
            x: Vector6::zeros(),
            p: Matrix6::zeros(),
            gravity_ready: false,
            field_ready: false,
            last_rate_squared: T::zero(),
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &ZhuSettings<T> {
        &self.settings
    }

    fn block(&self, at: usize) -> Vector3<T> {
        self.x.fixed_rows::<3>(at).into_owned()
    }

    /// At a gap ([`Settings::max_time_step`]): both blocks wait for their next measurement.
    fn drop_at_gap(&mut self) -> Report<T> {
        (self.gravity_ready, self.field_ready) = (false, false);
        Report::rejected(Rejection::TimeGap)
    }

    fn init_block(&mut self, at: usize, z: &Vector3<T>, std: T) {
        self.x.fixed_rows_mut::<3>(at).copy_from(z);
        // uncorrelated with the other block (whose cross-covariance may be left from before a
        // gap)
        self.p.fixed_view_mut::<3, 6>(at, 0).fill(T::zero());
        self.p.fixed_view_mut::<6, 3>(0, at).fill(T::zero());
        self.p
            .fixed_view_mut::<3, 3>(at, at)
            .copy_from(&(Matrix3::identity() * (std * std)));
    }

    fn accel_variance(&self, z: &Vector3<T>) -> Result<T, Rejection> {
        let base = &self.settings.base;
        base.plausible_accel(z.norm_squared())?;
        base.accel_variance(z.norm(), Some(self.last_rate_squared))
    }

    /// Kalman update of `N` measured components selected by `h` (rows of I₆), Joseph form.
    fn correct<const N: usize>(
        &mut self,
        h: &SMatrix<T, N, 6>,
        z: &SVector<T, N>,
        r: &SVector<T, N>,
    ) -> Option<SVector<T, N>> {
        let innovation = z - h * self.x;
        let r_mat = SMatrix::<T, N, N>::from_diagonal(r);
        let s = h * self.p * h.transpose() + r_mat;
        let s_inv = s.cholesky()?.inverse();
        let k = self.p * h.transpose() * s_inv;
        let x = self.x + k * innovation;
        let i_kh = Matrix6::identity() - k * h;
        let p = i_kh * self.p * i_kh.transpose() + k * r_mat * k.transpose();
        if !(x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return None;
        }
        self.x = x;
        self.p = (p + p.transpose()) * T::lit(0.5);
        Some(innovation)
    }

    /// The stacked measurement `[m; −a]` and its variances when both stages are initialised and
    /// both samples are usable, for the joint 6×6 update.
    fn joint_measurement(
        &self,
        accel: &Vec3<T>,
        mag: &Vec3<T>,
    ) -> Option<(Vector6<T>, Vector6<T>)> {
        if !(self.gravity_ready && self.field_ready && self.settings.base.magnetic_stage) {
            return None;
        }
        let a = -checked_vector(accel).ok()?;
        let m = checked_vector(mag).ok()?;
        let ra = self.accel_variance(&a).ok()?;
        let b = &self.settings.base;
        let rm = b.mag_noise_std * b.mag_noise_std;
        Some((
            Vector6::new(m.x, m.y, m.z, a.x, a.y, a.z),
            Vector6::new(rm, rm, rm, ra, ra, ra),
        ))
    }

    /// A 3-component update of the block at `at`.
    fn correct_block(&mut self, at: usize, z: &Vector3<T>, r: T) -> Report<T> {
        let mut h = SMatrix::<T, 3, 6>::zeros();
        h.fixed_view_mut::<3, 3>(0, at).fill_with_identity();
        match self.correct(&h, z, &Vector3::repeat(r)) {
            Some(nu) => Report {
                outcome: Outcome::Accepted,
                innovation: Some(from_na(&nu)),
            },
            None => Report::rejected(Rejection::Numerical),
        }
    }
}

/// The predicted covariance with each block capped as in Method A ([`VectorKf::predicted`]):
/// a block less certain than its vector is long (`tr P_bb > ‖x_b‖²`, after minutes without
/// its measurement) carries no information, so it is reset to `‖x_b‖²/3·I` and its
/// cross-covariances are dropped. This keeps `P` positive definite and stops `P/λ` from
/// growing by `1/λ` per step until it overflows (about 90,000 steps in `f32` at λ = 0.999).
///
/// [`VectorKf::predicted`]: crate::stage::VectorKf
fn capped<T: Real>(mut p: Matrix6<T>, x: &Vector6<T>) -> Matrix6<T> {
    for at in [FIELD, GRAVITY] {
        let cap = x.fixed_rows::<3>(at).norm_squared();
        if p.fixed_view::<3, 3>(at, at).trace() > cap {
            p.fixed_view_mut::<3, 6>(at, 0).fill(T::zero());
            p.fixed_view_mut::<6, 3>(0, at).fill(T::zero());
            p.fixed_view_mut::<3, 3>(at, at)
                .copy_from(&(Matrix3::identity() * (cap / T::lit(3.0))));
        }
    }
    p
}

impl<T: Real> OrientationFilter<T> for Zhu<T> {
    fn update_gyro(&mut self, gyro: Vec3<T>, dt: T) -> Report<T> {
        // a gap: both blocks start again from their next measurements, as in Method A, also
        // after a glitch
        let gap = self.settings.base.max_time_step.is_some_and(|max| dt > max);
        let omega = match checked_gyro(&gyro, dt, self.settings.base.gyro_max_rate) {
            Ok(w) => w,
            Err(Rejection::GyroRange) if gap => return self.drop_at_gap(),
            Err(r) => return Report::rejected(r),
        };
        if gap {
            self.last_rate_squared = omega.norm_squared();
            return self.drop_at_gap();
        }
        if !self.gravity_ready {
            self.last_rate_squared = omega.norm_squared();
            return Report::rejected(Rejection::NotInitialised);
        }
        let phi = match self.settings.transition {
            ZhuTransition::Exact => transition(&omega, dt),
            ZhuTransition::FirstOrder => Matrix3::identity() - skew(&omega) * dt,
        };
        let b = &self.settings.base;
        let scale = b.q_scale(dt);
        // G = [L(m̂); L(ĝ)] (6×3), Q₆ = scale · G S Gᵀ (method-notes §2).
        let mut g = SMatrix::<T, 6, 3>::zeros();
        g.fixed_view_mut::<3, 3>(FIELD, 0)
            .copy_from(&skew(&self.block(FIELD)));
        g.fixed_view_mut::<3, 3>(GRAVITY, 0)
            .copy_from(&skew(&self.block(GRAVITY)));
        let psd = Vector3::from(b.gyro_noise_density.map(|d| d * d));
        let gs = SMatrix::<T, 6, 3>::from_fn(|r, c| g[(r, c)] * psd[c]);
        let q = gs * g.transpose() * scale;
        let mut phi6 = Matrix6::zeros();
        phi6.fixed_view_mut::<3, 3>(FIELD, FIELD).copy_from(&phi);
        phi6.fixed_view_mut::<3, 3>(GRAVITY, GRAVITY)
            .copy_from(&phi);
        let x = phi6 * self.x;
        let p = capped(
            phi6 * self.p * phi6.transpose() / self.settings.forgetting_factor + q,
            &x,
        );
        if !x.iter().chain(p.iter()).all(|v| v.is_finite()) {
            return Report::rejected(Rejection::Numerical);
        }
        (self.x, self.p, self.last_rate_squared) = (x, p, omega.norm_squared());
        Report::outcome(Outcome::Accepted)
    }

    fn update_accel(&mut self, accel: Vec3<T>) -> Report<T> {
        let z = match checked_vector(&accel) {
            Ok(f) => -f,
            Err(r) => return Report::rejected(r),
        };
        if !self.gravity_ready {
            if !self.settings.base.initialises(z.norm_squared()) {
                return Report::rejected(Rejection::AccelerationNorm);
            }
            self.init_block(GRAVITY, &z, self.settings.base.initial_gravity_std);
            self.gravity_ready = true;
            return Report::outcome(Outcome::Initialised);
        }
        match self.accel_variance(&z) {
            Ok(r) => self.correct_block(GRAVITY, &z, r),
            Err(reason) => Report::rejected(reason),
        }
    }

    fn update_mag(&mut self, mag: Vec3<T>) -> Report<T> {
        if !self.settings.base.magnetic_stage {
            return Report::rejected(Rejection::StageDisabled);
        }
        let m = match checked_vector(&mag) {
            Ok(m) => m,
            Err(r) => return Report::rejected(r),
        };
        if !self.gravity_ready {
            return Report::rejected(Rejection::NotInitialised);
        }
        if !self.field_ready {
            self.init_block(FIELD, &m, self.settings.base.initial_mag_std);
            self.field_ready = true;
            return Report::outcome(Outcome::Initialised);
        }
        let b = &self.settings.base;
        self.correct_block(FIELD, &m, b.mag_noise_std * b.mag_noise_std)
    }

    /// One step with the joint 6×6 update of Zhu et al. when both measurements are usable.
    fn update(
        &mut self,
        gyro: Vec3<T>,
        accel: Vec3<T>,
        mag: Option<Vec3<T>>,
        dt: T,
    ) -> UpdateReport<T> {
        let gyro_report = self.update_gyro(gyro, dt);
        let Some((z, r)) = mag.and_then(|m| self.joint_measurement(&accel, &m)) else {
            return sequential_measurements(self, gyro_report, accel, mag);
        };
        let (accel_report, mag_report) = match self.correct(&Matrix6::identity(), &z, &r) {
            Some(nu) => (
                Report {
                    outcome: Outcome::Accepted,
                    innovation: Some([nu[3], nu[4], nu[5]]),
                },
                Report {
                    outcome: Outcome::Accepted,
                    innovation: Some([nu[0], nu[1], nu[2]]),
                },
            ),
            None => (
                Report::rejected(Rejection::Numerical),
                Report::rejected(Rejection::Numerical),
            ),
        };
        UpdateReport {
            gyro: gyro_report,
            accel: accel_report,
            mag: Some(mag_report),
        }
    }

    fn estimate(&self) -> Option<Estimate<T>> {
        if !self.gravity_ready {
            return None;
        }
        let g = self.block(GRAVITY);
        let pg = self.p.fixed_view::<3, 3>(GRAVITY, GRAVITY).into_owned();
        let m = self.block(FIELD);
        let pm = self.p.fixed_view::<3, 3>(FIELD, FIELD).into_owned();
        let b = &self.settings.base;
        let field = self
            .field_ready
            .then_some((m, FieldUncertainty::Covariance(pm)));
        Some(Estimate::new(b.frame, self.declination, (g, pg), field))
    }

    fn set_magnetic_stage(&mut self, enabled: bool) {
        self.settings.base.magnetic_stage = enabled;
        if !enabled && self.field_ready {
            self.field_ready = false;
            self.x.fixed_rows_mut::<3>(FIELD).fill(T::zero());
            self.p.fixed_view_mut::<3, 6>(FIELD, 0).fill(T::zero());
            self.p.fixed_view_mut::<6, 3>(0, FIELD).fill(T::zero());
        }
    }
}
