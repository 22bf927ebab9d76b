//! Magnetometer calibration: ellipsoid (or sphere) fit, then the alignment of the magnetometer
//! axes to the accelerometer axes from the constant dip angle over static poses
//! (method-notes §4.2 and §4.3 step 3).

use crate::accel::to_rows;
use crate::fit::{self, Refined, Shape};
use crate::quality::{
    check_handedness, check_samples, check_saturation, coverage, find_outlier_in, FitQuality,
    NormSpread,
};
use crate::static_detect::StaticDetector;
use crate::{CalibError, ImuSample, Sensor};
use dlkf::{Calibration, Mat3, Vec3};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};

/// Which magnetometer model is fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MagModel {
    /// The ellipsoid; when its fit fails for lack of motion, the sphere, with the ellipsoid's
    /// error kept in [`MagFit::fallback`]. The default.
    Auto,
    /// Hard-iron offset and soft-iron matrix (9 parameters).
    Ellipsoid,
    /// Hard-iron offset only (4 parameters: offset and radius).
    Sphere,
}

/// Settings of the magnetometer fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagSettings {
    /// The model. Default [`MagModel::Auto`].
    pub model: MagModel,
    /// Fewest magnetometer samples accepted. Default 100.
    pub min_samples: usize,
    /// Smallest coverage (fraction of the 72 equal-area cells, see [`crate::coverage`]) of the
    /// corrected directions for the ellipsoid. Default 0.5.
    pub ellipsoid_min_coverage: f64,
    /// Smallest coverage for the sphere. Default 0.2.
    pub sphere_min_coverage: f64,
    /// Largest accepted condition number of the ellipsoid or sphere fit. Default 100.
    pub max_condition: f64,
    /// The static-pose detector for the alignment. Default: [`StaticDetector::default`].
    pub detector: StaticDetector,
    /// Fewest static poses for the alignment (the linear system has 10 unknowns). Default 10.
    pub alignment_min_poses: usize,
    /// Largest accepted condition number of the alignment system (dimensionless). Default 1000.
    pub alignment_max_condition: f64,
    /// Where the recording was made, which fixes the sign the dip must have (see [`dip_sign`]);
    /// `None` (default): not known, a negative dip is then [`DipSign::Ambiguous`].
    pub hemisphere: Option<Hemisphere>,
}

/// The magnetic hemisphere of a recording: north of the magnetic equator the field points below
/// the horizon (dip > 0, NED), south of it above (dip < 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hemisphere {
    /// North of the magnetic equator: dip > 0.
    North,
    /// South of the magnetic equator: dip < 0.
    South,
}

impl core::fmt::Display for Hemisphere {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::North => "northern",
            Self::South => "southern",
        })
    }
}

/// Below this absolute dip, rad (10°), the sign of a fitted dip is no evidence of a reversed
/// axis: near the magnetic equator the true dip is small and either sign is plausible.
pub const EQUATOR_DIP: f64 = 10.0 * core::f64::consts::PI / 180.0;

/// What the sign of a fitted dip says about the magnetometer's axes ([`dip_sign`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DipSign {
    /// The sign the hemisphere expects, or a dip ≥ 0 with no hemisphere given.
    Expected,
    /// A negative dip with no hemisphere given: right in the southern hemisphere, a reversed
    /// axis in the northern.
    Ambiguous,
    /// The sign against the hemisphere, but within [`EQUATOR_DIP`] of zero: no evidence.
    NearEquator,
    /// The sign against the hemisphere, at least [`EQUATOR_DIP`] from zero: a magnetometer axis
    /// is reversed relative to the accelerometer's ([`fit_mag`] refuses the fit).
    Reversed,
}

/// What the sign of the fitted `dip` (rad, positive down) says, given the `hemisphere`.
pub fn dip_sign(dip: f64, hemisphere: Option<Hemisphere>) -> DipSign {
    let against = match hemisphere {
        None if dip < 0.0 => return DipSign::Ambiguous,
        None => return DipSign::Expected,
        Some(Hemisphere::North) => dip < 0.0,
        Some(Hemisphere::South) => dip > 0.0,
    };
    if !against {
        DipSign::Expected
    } else if dip.abs() < EQUATOR_DIP {
        DipSign::NearEquator
    } else {
        DipSign::Reversed
    }
}

impl Default for MagSettings {
    fn default() -> Self {
        Self {
            model: MagModel::Auto,
            min_samples: 100,
            ellipsoid_min_coverage: 0.5,
            sphere_min_coverage: 0.2,
            max_condition: 100.0,
            detector: StaticDetector::default(),
            alignment_min_poses: 10,
            alignment_max_condition: 1000.0,
            hemisphere: None,
        }
    }
}

impl MagSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), CalibError> {
        self.detector.validate()?;
        let frac = |x: f64| (0.0..=1.0).contains(&x);
        if !(frac(self.ellipsoid_min_coverage) && frac(self.sphere_min_coverage)) {
            return Err(CalibError::InvalidSettings("coverages must lie in [0, 1]"));
        }
        if !(self.max_condition >= 1.0 && self.alignment_max_condition >= 1.0) {
            return Err(CalibError::InvalidSettings(
                "condition limits must be at least 1",
            ));
        }
        if self.min_samples < 10 || self.alignment_min_poses < 10 {
            return Err(CalibError::InvalidSettings(
                "min_samples and alignment_min_poses must be at least 10",
            ));
        }
        Ok(())
    }
}

/// The magnetometer-to-accelerometer alignment.
#[derive(Clone, Debug, PartialEq)]
pub enum Alignment {
    /// The alignment was estimated and is included in the calibration matrix.
    Aligned {
        /// Rotation `R` (row-major) from the sphere-fit axes to the accelerometer axes.
        rotation: Mat3<f64>,
        /// Dip (inclination) angle, rad, positive down.
        dip: f64,
        /// Standard deviation of the per-pose dip angles about `dip`, rad.
        dip_residual_std: f64,
        /// Number of static poses used.
        poses: usize,
        /// Condition number of the linear system (ratio of its largest singular value to its
        /// second smallest, dimensionless).
        condition: f64,
    },
    /// The alignment could not be estimated; the calibration is not aligned and no dip is given.
    Skipped(CalibError),
}

/// The result of a magnetometer fit.
#[derive(Clone, Debug, PartialEq)]
pub struct MagFit {
    /// The correction to store: `offset` = hard-iron offset (raw units), `matrix` = alignment ·
    /// soft-iron correction, with `det = 1` so corrected values stay in the raw unit.
    pub calibration: Calibration<f64>,
    /// The model actually fitted (`Ellipsoid` or `Sphere`).
    pub model: MagModel,
    /// Why `Auto` fell back to the sphere, if it did.
    pub fallback: Option<CalibError>,
    /// Fitted local field magnitude, raw units: the radius of the corrected sphere (for the
    /// ellipsoid, the geometric mean of the fitted semi-axes).
    pub field_norm: f64,
    /// The alignment and dip.
    pub alignment: Alignment,
    /// Quality: norms before and after, coverage of the 72-cell partition, condition number.
    pub quality: FitQuality,
}

/// Largest corrected-norm standard deviation, as a fraction of the fitted field magnitude,
/// that [`MagFit::mismatch`] accepts: 2 %, four times the tests' noise of 0.25 µT on 50 µT.
pub const MAX_RELATIVE_RESIDUAL: f64 = 0.02;

/// Above this corrected-norm standard deviation, as a fraction of the fitted field magnitude,
/// [`fit_mag`] refuses the fit ([`CalibError::NoEllipsoid`]): 10 %. The sphere fallback on a
/// record tilted ±30° with soft iron leaves 3.4 % (a warning); a static record, whose noise
/// cloud the ellipsoid fit takes for a tiny field (0.94 µT for 50), leaves about 36 %.
pub const MAX_FIT_RESIDUAL: f64 = 0.1;

impl MagFit {
    /// The corrected norm's standard deviation relative to the field magnitude when it exceeds
    /// [`MAX_RELATIVE_RESIDUAL`]: the model does not match the data (soft iron that the sphere
    /// cannot correct, or a field disturbed during the recording).
    pub fn mismatch(&self) -> Option<f64> {
        let r = self.quality.after.std / self.field_norm;
        (!(r <= MAX_RELATIVE_RESIDUAL)).then_some(r)
    }

    /// What the sign of the dip says (see [`dip_sign`]), when the alignment was estimated.
    pub fn dip_sign(&self, hemisphere: Option<Hemisphere>) -> Option<DipSign> {
        self.dip().map(|d| dip_sign(d, hemisphere))
    }

    /// The dip angle, rad, when the alignment was estimated.
    pub fn dip(&self) -> Option<f64> {
        match self.alignment {
            Alignment::Aligned { dip, .. } => Some(dip),
            Alignment::Skipped(_) => None,
        }
    }
}

/// Fits the magnetometer calibration to every sample with a magnetometer reading. The static
/// poses for the alignment use the accelerometer corrected by `accel` (`None`: raw).
pub fn fit_mag(
    samples: &[ImuSample],
    accel: Option<&Calibration<f64>>,
    settings: &MagSettings,
) -> Result<MagFit, CalibError> {
    settings.validate()?;
    let raw: Vec<Vec3<f64>> = samples.iter().filter_map(|s| s.mag).collect();
    check_samples(
        Sensor::Mag,
        "magnetometer samples",
        &raw,
        settings.min_samples,
    )?;
    find_outlier_in(Sensor::Mag, samples, |s| s.mag)?;
    // the alignment's static poses come from the accelerometer's rows
    find_outlier_in(Sensor::Accel, samples, |s| Some(s.accel))?;
    check_saturation(Sensor::Mag, &raw)?;
    let pts: Vec<Vector3<f64>> = raw.iter().map(|p| Vector3::from(*p)).collect();
    let (model, fallback, refined) = match settings.model {
        MagModel::Ellipsoid => (
            MagModel::Ellipsoid,
            None,
            fit_shape(&pts, Shape::Symmetric, settings)?,
        ),
        MagModel::Sphere => (
            MagModel::Sphere,
            None,
            fit_shape(&pts, Shape::Sphere, settings)?,
        ),
        MagModel::Auto => match fit_shape(&pts, Shape::Symmetric, settings) {
            Ok(r) => (MagModel::Ellipsoid, None, r),
            Err(e) if e.is_insufficient_motion() => {
                match fit_shape(&pts, Shape::Sphere, settings) {
                    Ok(r) => (MagModel::Sphere, Some(e), r),
                    Err(_) => return Err(e),
                }
            }
            Err(e) => return Err(e),
        },
    };
    // before the scaling to det 1, which would hide the sign in a negative field magnitude
    check_handedness(
        Sensor::Mag,
        &Calibration {
            matrix: to_rows(&refined.map.matrix),
            offset: refined.map.offset.into(),
        },
    )?;
    let field_norm = 1.0 / refined.map.matrix.determinant().cbrt();
    let unaligned = Calibration {
        matrix: to_rows(&(refined.map.matrix * field_norm)),
        offset: refined.map.offset.into(),
    };
    let alignment = align_static(samples, accel, &unaligned, settings);
    let calibration = match &alignment {
        Alignment::Aligned { rotation, .. } => Calibration {
            matrix: to_rows(&(na(rotation) * na(&unaligned.matrix))),
            ..unaligned
        },
        Alignment::Skipped(_) => unaligned,
    };
    let corrected: Vec<Vec3<f64>> = raw.iter().map(|m| calibration.apply(*m)).collect();
    let fit = MagFit {
        calibration,
        model,
        fallback,
        field_norm,
        alignment,
        quality: FitQuality {
            before: NormSpread::of(&raw),
            after: NormSpread::of(&corrected),
            coverage: coverage(&corrected),
            condition: refined.condition,
        },
    };
    if let Some(residual) = fit.mismatch().filter(|r| *r > MAX_FIT_RESIDUAL) {
        return Err(CalibError::NoEllipsoid {
            sensor: Sensor::Mag,
            residual,
        });
    }
    match (fit.dip(), settings.hemisphere) {
        (Some(dip), Some(hemisphere)) if dip_sign(dip, Some(hemisphere)) == DipSign::Reversed => {
            Err(CalibError::ReversedAxis { dip, hemisphere })
        }
        _ => Ok(fit),
    }
}

fn na(m: &Mat3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

/// Fits one shape and checks its condition number and the coverage of the corrected directions.
fn fit_shape(
    pts: &[Vector3<f64>],
    shape: Shape,
    settings: &MagSettings,
) -> Result<Refined, CalibError> {
    let sensor = Sensor::Mag;
    let refined = fit::fit(pts, shape, None)
        .map_err(|reason| CalibError::NotAnEllipsoid { sensor, reason })?;
    if !(refined.condition <= settings.max_condition) {
        return Err(CalibError::IllConditioned {
            sensor,
            condition: refined.condition,
            max: settings.max_condition,
        });
    }
    let dirs: Vec<Vec3<f64>> = pts
        .iter()
        .map(|p| (refined.map.matrix * (p - refined.map.offset)).into())
        .collect();
    let (cov, required) = match shape {
        Shape::Sphere => (coverage(&dirs), settings.sphere_min_coverage),
        _ => (coverage(&dirs), settings.ellipsoid_min_coverage),
    };
    if cov < required {
        return Err(CalibError::InsufficientCoverage {
            sensor,
            of: "the 72 equal-area cells of the sphere of directions",
            coverage: cov,
            required,
        });
    }
    Ok(refined)
}

/// Detects the static poses and estimates the alignment; any failure becomes `Skipped`.
fn align_static(
    samples: &[ImuSample],
    accel: Option<&Calibration<f64>>,
    mag: &Calibration<f64>,
    settings: &MagSettings,
) -> Alignment {
    let poses = settings
        .detector
        .segments(samples, Sensor::MagAlignment)
        .map(|segs| {
            segs.iter()
                .filter_map(|s| {
                    let with_mag: Vec<&ImuSample> = samples[s.start..s.end]
                        .iter()
                        .filter(|x| x.mag.is_some())
                        .collect();
                    let n = with_mag.len();
                    (n > 0).then(|| {
                        let sum = |f: &dyn Fn(&ImuSample) -> Vec3<f64>| {
                            with_mag
                                .iter()
                                .fold(Vector3::zeros(), |acc, x| acc + Vector3::from(f(x)))
                                / n as f64
                        };
                        let f = sum(&|x| accel.map_or(x.accel, |c| c.apply(x.accel)));
                        let m = sum(&|x| mag.apply(x.mag.unwrap_or([0.0; 3])));
                        (f, m)
                    })
                })
                .collect::<Vec<_>>()
        });
    match poses.and_then(|p| align(&p, settings)) {
        Ok(a) => a,
        Err(e) => Alignment::Skipped(e),
    }
}

/// §4.3 step 3: `ĝᵢᵀ R m̂ᵢ = sin I` for every pose, solved as the null vector of the rows
/// `[vec(ĝᵢ m̂ᵢᵀ)ᵀ, −1]`, scaled to `det R = 1` and projected onto SO(3).
/// `poses` holds (specific force, corrected field); gravity is `ĝ = −f/‖f‖`.
pub(crate) fn align(
    poses: &[(Vector3<f64>, Vector3<f64>)],
    settings: &MagSettings,
) -> Result<Alignment, CalibError> {
    let sensor = Sensor::MagAlignment;
    if poses.len() < settings.alignment_min_poses {
        return Err(CalibError::TooFew {
            sensor,
            what: "static poses",
            got: poses.len(),
            needed: settings.alignment_min_poses,
        });
    }
    for (pose, (f, m)) in poses.iter().enumerate() {
        let zero = [(f, "specific force"), (m, "magnetic field")]
            .into_iter()
            .find(|(v, _)| v.norm() == 0.0);
        if let Some((_, reading)) = zero {
            return Err(CalibError::ZeroReading {
                sensor,
                pose,
                reading,
            });
        }
    }
    let unit: Vec<(Vector3<f64>, Vector3<f64>)> = poses
        .iter()
        .map(|(f, m)| (-f.normalize(), m.normalize()))
        .collect();
    let mut a = DMatrix::zeros(unit.len(), 10);
    for (i, (g, m)) in unit.iter().enumerate() {
        for j in 0..3 {
            for k in 0..3 {
                a[(i, 3 * j + k)] = g[j] * m[k];
            }
        }
        a[(i, 9)] = -1.0;
    }
    let eig = SymmetricEigen::new(a.transpose() * &a);
    let mut order: Vec<usize> = (0..10).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let ev = |i: usize| eig.eigenvalues[order[i]].max(0.0);
    let condition = (ev(9) / ev(1)).sqrt();
    if !(condition <= settings.alignment_max_condition) {
        return Err(CalibError::IllConditioned {
            sensor,
            condition,
            max: settings.alignment_max_condition,
        });
    }
    let x = eig.eigenvectors.column(order[0]);
    let r = Matrix3::from_fn(|j, k| x[3 * j + k]);
    let det = r.determinant();
    if !(det.abs() > 1e-12) {
        return Err(CalibError::IllConditioned {
            sensor,
            condition: f64::INFINITY,
            max: settings.alignment_max_condition,
        });
    }
    let rotation = nearest_rotation(&(r / det.cbrt()));
    let sines: Vec<f64> = unit
        .iter()
        .map(|(g, m)| g.dot(&(rotation * m)).clamp(-1.0, 1.0))
        .collect();
    let dips: Vec<f64> = sines.iter().map(|s| s.asin()).collect();
    let dip = (sines.iter().sum::<f64>() / sines.len() as f64).asin();
    let var = dips.iter().map(|d| (d - dip).powi(2)).sum::<f64>() / (dips.len() - 1) as f64;
    Ok(Alignment::Aligned {
        rotation: to_rows(&rotation),
        dip,
        dip_residual_std: var.sqrt(),
        poses: unit.len(),
        condition,
    })
}

/// The rotation matrix closest (Frobenius) to `m`: `U D Vᵀ`, `D` the identity with
/// `det(UVᵀ)` in place of the entry of the smallest singular value.
fn nearest_rotation(m: &Matrix3<f64>) -> Matrix3<f64> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let mut d = Vector3::repeat(1.0);
    d[svd.singular_values.imin()] = (u * v_t).determinant().signum();
    u * Matrix3::from_diagonal(&d) * v_t
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    /// Static poses `(specific force, field)` in body axes for orientations `rots` (body → NED),
    /// field 50 µT at 60° dip, the field seen through the misalignment `mis` (mag → accel).
    fn poses(rots: &[Rotation3<f64>], mis: &Rotation3<f64>) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let dip = 60f64.to_radians();
        let h = Vector3::new(dip.cos(), 0.0, dip.sin()) * 50.0;
        let g = Vector3::new(0.0, 0.0, 9.8);
        rots.iter()
            .map(|r| (-(r.inverse() * g), mis.inverse() * (r.inverse() * h)))
            .collect()
    }

    fn rotations(n: usize, tilt: bool) -> Vec<Rotation3<f64>> {
        (0..n)
            .map(|i| {
                let a = i as f64;
                let (roll, pitch) = if tilt {
                    (1.3 * (a * 0.9).sin(), 0.8 * (a * 1.7).cos())
                } else {
                    (0.0, 0.0)
                };
                Rotation3::from_euler_angles(roll, pitch, 0.61 * a)
            })
            .collect()
    }

    /// Noise-free poses: the misalignment is recovered to 1e-9 rad and the dip to 1e-9 rad.
    #[test]
    fn alignment_recovers_a_known_rotation() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        let mis = Rotation3::from_axis_angle(&axis, 0.05);
        let Alignment::Aligned { rotation, dip, .. } =
            align(&poses(&rotations(12, true), &mis), &MagSettings::default()).unwrap()
        else {
            panic!("not aligned");
        };
        let r = Rotation3::from_matrix_unchecked(na(&rotation));
        assert!(r.angle_to(&mis) < 1e-9, "{}", r.angle_to(&mis));
        assert!((dip - 60f64.to_radians()).abs() < 1e-9);
    }

    /// A magnetometer in other axes than the accelerometer's (an MPU-9250's AK8963 reads
    /// `(y, x, −z)` of the accelerometer's axes: a half turn, determinant +1) is aligned as any
    /// rotation: docs/calibration.md, "A magnetometer in other axes".
    #[test]
    fn alignment_recovers_a_permutation_of_the_axes() {
        let ak8963 = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let mis = Rotation3::from_matrix_unchecked(ak8963);
        let Alignment::Aligned { rotation, dip, .. } =
            align(&poses(&rotations(12, true), &mis), &MagSettings::default()).unwrap()
        else {
            panic!("not aligned");
        };
        // entry by entry: the angle between two equal half turns rounds to acos(1 + ε), NaN
        let error = (na(&rotation) - ak8963).amax();
        assert!(error < 1e-9, "{error}");
        assert!((dip - 60f64.to_radians()).abs() < 1e-9);
    }

    /// Heading changes only (gravity fixed in the body): the alignment is undetermined.
    #[test]
    fn heading_only_poses_are_ill_conditioned() {
        let p = poses(&rotations(12, false), &Rotation3::identity());
        let err = align(&p, &MagSettings::default()).unwrap_err();
        assert!(
            matches!(
                err,
                CalibError::IllConditioned {
                    sensor: Sensor::MagAlignment,
                    ..
                }
            ),
            "{err}"
        );
        let few = align(&p[..9], &MagSettings::default()).unwrap_err();
        assert!(
            matches!(few, CalibError::TooFew { needed: 10, .. }),
            "{few}"
        );
    }

    /// The sign of the dip against the hemisphere: expected, reversed, or no evidence within
    /// 10° of the magnetic equator; unknown hemisphere: a negative dip is ambiguous.
    #[test]
    fn the_dip_sign_is_judged_by_the_hemisphere() {
        let deg = f64::to_radians;
        let (n, s) = (Some(Hemisphere::North), Some(Hemisphere::South));
        let cases = [
            (60.0, None, DipSign::Expected),
            (-60.0, None, DipSign::Ambiguous),
            (-5.0, None, DipSign::Ambiguous),
            (60.0, n, DipSign::Expected),
            (-60.0, n, DipSign::Reversed),
            (-10.5, n, DipSign::Reversed),
            (-9.5, n, DipSign::NearEquator),
            (-60.0, s, DipSign::Expected),
            (60.0, s, DipSign::Reversed),
            (9.5, s, DipSign::NearEquator),
            (0.0, s, DipSign::Expected),
        ];
        for (dip, hemisphere, expected) in cases {
            assert_eq!(
                dip_sign(deg(dip), hemisphere),
                expected,
                "{dip}° {hemisphere:?}"
            );
        }
    }

    /// A pose whose accelerometer (or magnetometer) reads zero is named, not a NaN condition.
    #[test]
    fn a_zero_reading_names_its_pose() {
        let mut p = poses(&rotations(12, true), &Rotation3::identity());
        p[3].0 = Vector3::zeros();
        let err = align(&p, &MagSettings::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "magnetometer-to-accelerometer alignment: static pose 3 (0-based) has a zero mean \
             specific force, expected a reading with a direction"
        );
        p[3].0 = Vector3::new(0.0, 0.0, -9.8);
        p[5].1 = Vector3::zeros();
        let err = align(&p, &MagSettings::default()).unwrap_err();
        assert!(
            matches!(
                err,
                CalibError::ZeroReading {
                    pose: 5,
                    reading: "magnetic field",
                    ..
                }
            ),
            "{err}"
        );
    }
}
