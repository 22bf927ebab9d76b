//! The filter's outputs, computed on demand from the two estimated vectors (paper Eq 12).

use crate::frame::{horizontal_axes, zero_yaw_axes, zero_yaw_quaternion};
use crate::real::max;
use crate::vector::{from_na, unit, Mat3};
use crate::{EulerAngles, NavigationFrame, Quaternion, Real, Vec3};
use nalgebra::{Matrix3, Vector3};

/// A snapshot of the filter's estimate. Every output (angles, quaternions, uncertainties) is
/// computed on demand from the estimated gravity and field vectors, so a caller that only needs
/// the quaternion does not pay for the Euler angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<T: Real> {
    frame: NavigationFrame,
    declination: [T; 2],
    gravity: Vector3<T>,
    gravity_covariance: Matrix3<T>,
    /// The field vector and its uncertainty.
    field: Option<(Vector3<T>, FieldUncertainty<T>)>,
}

/// How the uncertainty of a field estimate is known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FieldUncertainty<T: Real> {
    /// The covariance of the field vector (vector model), units².
    Covariance(Matrix3<T>),
    /// The heading variance (heading model), rad².
    HeadingVariance(T),
}

impl<T: Real> Estimate<T> {
    pub(crate) fn new(
        frame: NavigationFrame,
        declination: [T; 2],
        gravity: (Vector3<T>, Matrix3<T>),
        field: Option<(Vector3<T>, FieldUncertainty<T>)>,
    ) -> Self {
        Self {
            frame,
            declination,
            gravity: gravity.0,
            gravity_covariance: gravity.1,
            field,
        }
    }

    fn down(&self) -> Vector3<T> {
        unit(&self.gravity)
    }

    /// `C_b^n` with heading, or `None` without a usable field estimate.
    #[inline(always)]
    fn full_matrix(&self) -> Option<Mat3<T>> {
        let (m, _) = self.field.as_ref()?;
        let axes = horizontal_axes(&self.gravity, m, self.declination)?;
        Some(self.frame.matrix(&axes))
    }

    /// `C_b^n` of the zero-yaw attitude (x axis turned to north: NED yaw 0, ENU yaw 90°).
    fn tilt_matrix(&self) -> Mat3<T> {
        self.frame.matrix(&zero_yaw_axes(&self.gravity))
    }

    /// Roll, rad: the ZYX Euler angle in the chosen navigation frame, from gravity only (Eq 12).
    pub fn roll(&self) -> T {
        let c = self.tilt_matrix();
        c[2][1].atan2(c[2][2])
    }

    /// Pitch, rad, in `[−π/2, π/2]`: the ZYX Euler angle, from gravity only (Eq 12).
    pub fn pitch(&self) -> T {
        EulerAngles::from_rotation_matrix(&self.tilt_matrix()).pitch
    }

    /// Yaw, rad, in `(−π, π]`: the ZYX Euler angle in the chosen frame (NED: the heading,
    /// clockwise from north; ENU: counter-clockwise from east, `π/2 −` [`Self::heading`]).
    /// `None` when the magnetic stage is off or not initialised, or the field is vertical.
    pub fn yaw(&self) -> Option<T> {
        self.full_matrix().map(|c| c[1][0].atan2(c[0][0]))
    }

    /// Heading, rad, in `(−π, π]`: the azimuth of the body x axis, clockwise from north
    /// (magnetic, plus the declination setting: true north when it is set), whatever the chosen
    /// frame; in NED it is [`Self::yaw`]. `None` when [`Self::yaw`] is.
    pub fn heading(&self) -> Option<T> {
        let c = self.full_matrix()?;
        // column 0 is the body x axis in navigation axes: (north, east, down) or (east, north, up)
        Some(match self.frame {
            NavigationFrame::Ned => c[1][0].atan2(c[0][0]),
            NavigationFrame::Enu => c[0][0].atan2(c[1][0]),
        })
    }

    /// Roll, pitch and yaw together: the Euler angles of [`Self::best_quaternion`], so without
    /// heading those of the tilt-only attitude (yaw 0 in NED, `π/2` in ENU).
    pub fn euler(&self) -> EulerAngles<T> {
        let c = self.full_matrix().unwrap_or_else(|| self.tilt_matrix());
        EulerAngles::from_rotation_matrix(&c)
    }

    /// The full orientation, body → navigation (Hamilton, w first), from both vectors (TRIAD).
    /// `None` without heading.
    #[inline(always)]
    pub fn quaternion(&self) -> Option<Quaternion<T>> {
        self.full_matrix()
            .map(|c| Quaternion::from_rotation_matrix(&c))
    }

    /// The attitude with zero yaw: `C_b^n = Ry(pitch)·Rx(roll)` in NED, or the same physical
    /// orientation expressed in ENU; canonical (`w ≥ 0`) in both frames. Defined without a
    /// magnetometer.
    #[inline(always)]
    pub fn tilt_quaternion(&self) -> Quaternion<T> {
        self.frame.express(zero_yaw_quaternion(&self.gravity))
    }

    /// [`Self::quaternion`] when heading is available, otherwise [`Self::tilt_quaternion`].
    #[inline(always)]
    pub fn best_quaternion(&self) -> Quaternion<T> {
        self.quaternion().unwrap_or_else(|| self.tilt_quaternion())
    }

    /// The estimated gravity vector `g^b` in body axes, m/s² (points down).
    pub fn gravity(&self) -> Vec3<T> {
        from_na(&self.gravity)
    }

    /// The estimated field vector `m^b` in body axes, magnetometer units, when available.
    pub fn field(&self) -> Option<Vec3<T>> {
        self.field.as_ref().map(|(m, _)| from_na(m))
    }

    /// One-sigma tilt error, rad: `√(tr P₁ − ĝᵀP₁ĝ) / ‖g^b‖`, the gravity covariance across the
    /// gravity direction.
    pub fn tilt_std(&self) -> T {
        let down = self.down();
        let p = &self.gravity_covariance;
        let across = p.trace() - (p * down).dot(&down);
        max(across, T::zero()).sqrt() / self.gravity.norm()
    }

    /// One-sigma heading error, rad (the tilt uncertainty is not included): for the vector model
    /// `√(êᵀP₂ê)/‖m_h‖` with `ê` the estimated east axis and `m_h` the horizontal field; for the
    /// heading model the heading filter's own sigma. `None` without heading.
    pub fn heading_std(&self) -> Option<T> {
        self.full_matrix()?;
        let (m, uncertainty) = self.field?;
        let variance = match uncertainty {
            FieldUncertainty::Covariance(p) => {
                crate::magnetic::heading_variance(&self.down(), &m, &p)
            }
            FieldUncertainty::HeadingVariance(v) => v,
        };
        Some(max(variance, T::zero()).sqrt())
    }
}
