//! Accelerometer multi-pose (six-position or more) static calibration against the local gravity
//! magnitude: offsets, scale factors and, with nine or more poses, cross-axis terms.

use crate::fit::{self, Shape, SphereMap};
use crate::quality::{
    check_finite, check_handedness, check_saturation, face_coverage, find_outlier_in, FitQuality,
    NormSpread,
};
use crate::static_detect::{Segment, StaticDetector};
use crate::{CalibError, ImuSample, Sensor};
use dlkf::{Calibration, Vec3};
use nalgebra::{Matrix3, Vector3};

/// Which accelerometer model is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelModel {
    /// `Full` when there are at least nine poses and it is well conditioned, else `Diagonal`
    /// (the reason is kept in [`AccelFit::fallback`]). The default.
    Auto,
    /// Offsets, scale factors and cross-axis terms (symmetric matrix, 9 parameters, ≥ 9 poses).
    Full,
    /// Offsets and scale factors only (diagonal matrix, 6 parameters, ≥ 6 poses).
    Diagonal,
}

/// Settings of the accelerometer fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelSettings {
    /// Local gravity magnitude, m/s² (1e-6 … 1e6: any unit of acceleration). Default 9.80665.
    pub gravity: f64,
    /// The model. Default [`AccelModel::Auto`].
    pub model: AccelModel,
    /// The static-segment detector (one segment = one pose). Default: [`StaticDetector::default`].
    pub detector: StaticDetector,
    /// Largest accepted condition number of the fit (dimensionless). Default 100.
    pub max_condition: f64,
}

impl Default for AccelSettings {
    fn default() -> Self {
        Self {
            gravity: dlkf::STANDARD_GRAVITY,
            model: AccelModel::Auto,
            detector: StaticDetector::default(),
            max_condition: 100.0,
        }
    }
}

impl AccelSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), CalibError> {
        self.detector.validate()?;
        if !(1e-6..=1e6).contains(&self.gravity) {
            return Err(CalibError::InvalidSettings(
                "gravity must lie between 1e-6 and 1e6 m/s²",
            ));
        }
        if !(self.max_condition >= 1.0) {
            return Err(CalibError::InvalidSettings(
                "max_condition must be at least 1",
            ));
        }
        Ok(())
    }
}

/// The result of an accelerometer fit.
#[derive(Clone, Debug, PartialEq)]
pub struct AccelFit {
    /// The correction to store (m/s² in, m/s² out).
    pub calibration: Calibration<f64>,
    /// The model actually fitted (`Full` or `Diagonal`).
    pub model: AccelModel,
    /// Why `Auto` fell back to `Diagonal`, if it did.
    pub fallback: Option<CalibError>,
    /// The static poses used, one per segment.
    pub segments: Vec<Segment>,
    /// Mean raw specific force of each pose, m/s².
    pub poses: Vec<Vec3<f64>>,
    /// Quality: norms of the pose means before and after, six-face coverage, condition number.
    pub quality: FitQuality,
}

/// Fits the accelerometer calibration to the static poses found in `samples`.
pub fn fit_accel(samples: &[ImuSample], settings: &AccelSettings) -> Result<AccelFit, CalibError> {
    settings.validate()?;
    let accel: Vec<Vec3<f64>> = samples.iter().map(|s| s.accel).collect();
    check_finite(Sensor::Accel, &accel)?;
    // before the detector: a glitch row cuts its pose, or drops it (a missing face then reads as
    // too little motion)
    find_outlier_in(Sensor::Accel, samples, |s| Some(s.accel))?;
    let segments = settings.detector.segments(samples, Sensor::Accel)?;
    let poses: Vec<Vec3<f64>> = segments
        .iter()
        .map(|s| s.mean(samples, |x| x.accel))
        .collect();
    let coverage = face_coverage(&poses);
    if coverage < 1.0 {
        return Err(CalibError::InsufficientCoverage {
            sensor: Sensor::Accel,
            of: "the six axis directions (±x, ±y, ±z up)",
            coverage,
            required: 1.0,
        });
    }
    let fitted: Vec<Vec3<f64>> = segments
        .iter()
        .flat_map(|s| accel[s.start..s.end].iter().copied())
        .collect();
    check_saturation(Sensor::Accel, &fitted)?;
    let (shape, fallback, map, condition) = match settings.model {
        AccelModel::Full => {
            let (m, c) = fit_shape(&poses, Shape::Symmetric, settings)?;
            (AccelModel::Full, None, m, c)
        }
        AccelModel::Diagonal => {
            let (m, c) = fit_shape(&poses, Shape::Diagonal, settings)?;
            (AccelModel::Diagonal, None, m, c)
        }
        AccelModel::Auto => match fit_shape(&poses, Shape::Symmetric, settings) {
            Ok((m, c)) => (AccelModel::Full, None, m, c),
            Err(e) => {
                let (m, c) = fit_shape(&poses, Shape::Diagonal, settings)?;
                (AccelModel::Diagonal, Some(e), m, c)
            }
        },
    };
    let calibration = Calibration {
        matrix: to_rows(&(map.matrix * settings.gravity)),
        offset: [map.offset.x, map.offset.y, map.offset.z],
    };
    check_handedness(Sensor::Accel, &calibration)?;
    let corrected: Vec<Vec3<f64>> = poses.iter().map(|p| calibration.apply(*p)).collect();
    Ok(AccelFit {
        calibration,
        model: shape,
        fallback,
        segments,
        quality: FitQuality {
            before: NormSpread::of(&poses),
            after: NormSpread::of(&corrected),
            coverage,
            condition,
        },
        poses,
    })
}

/// Fits one shape to the pose means, starting from the identity scaled to the mean norm.
fn fit_shape(
    poses: &[Vec3<f64>],
    shape: Shape,
    settings: &AccelSettings,
) -> Result<(SphereMap, f64), CalibError> {
    let needed = if shape == Shape::Symmetric { 9 } else { 6 };
    if poses.len() < needed {
        return Err(CalibError::TooFew {
            sensor: Sensor::Accel,
            what: "static poses",
            got: poses.len(),
            needed,
        });
    }
    let pts: Vec<Vector3<f64>> = poses.iter().map(|p| Vector3::from(*p)).collect();
    let mean_norm = pts.iter().map(|p| p.norm()).sum::<f64>() / pts.len() as f64;
    let start = SphereMap {
        matrix: Matrix3::identity() / mean_norm,
        offset: Vector3::zeros(),
    };
    let refined =
        fit::fit(&pts, shape, Some(start)).map_err(|reason| CalibError::NotAnEllipsoid {
            sensor: Sensor::Accel,
            reason,
        })?;
    if !(refined.condition <= settings.max_condition) {
        return Err(CalibError::IllConditioned {
            sensor: Sensor::Accel,
            condition: refined.condition,
            max: settings.max_condition,
        });
    }
    Ok((refined.map, refined.condition))
}

/// A nalgebra matrix as the core's row-major `[[f64; 3]; 3]`.
pub(crate) fn to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    core::array::from_fn(|r| core::array::from_fn(|c| m[(r, c)]))
}
