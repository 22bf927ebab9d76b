//! Quality figures shared by every fit: spread of the norm, coverage of the sphere of directions.

use crate::{CalibError, ImuSample, Sensor};
use dlkf::Vec3;

/// Number of latitude bands of the equal-area partition used by [`coverage`].
pub const COVERAGE_BANDS: usize = 6;
/// Number of longitude sectors of the equal-area partition used by [`coverage`].
pub const COVERAGE_SECTORS: usize = 12;

/// Statistics of the vector norm over a set of samples, in the samples' unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormSpread {
    /// Mean norm.
    pub mean: f64,
    /// Standard deviation of the norm (population, divisor N).
    pub std: f64,
    /// Largest absolute deviation of a norm from the mean.
    pub max_abs_dev: f64,
}

impl NormSpread {
    /// The statistics of `‖v‖` over `samples` (all zero for an empty slice).
    pub fn of(samples: &[Vec3<f64>]) -> Self {
        let norms: Vec<f64> = samples.iter().map(norm).collect();
        let n = norms.len().max(1) as f64;
        let mean = norms.iter().sum::<f64>() / n;
        let var = norms.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let max_abs_dev = norms.iter().fold(0.0_f64, |m, x| m.max((x - mean).abs()));
        Self {
            mean,
            std: var.sqrt(),
            max_abs_dev,
        }
    }

    /// `std / mean`, dimensionless (0 when the mean is 0).
    pub fn relative_std(&self) -> f64 {
        if self.mean > 0.0 {
            self.std / self.mean
        } else {
            0.0
        }
    }
}

/// The quality of one fit, as printed by `dlkf calib`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitQuality {
    /// Norm statistics of the raw samples (raw units).
    pub before: NormSpread,
    /// Norm statistics of the corrected samples (corrected units).
    pub after: NormSpread,
    /// Fraction (0–1) of occupied cells of the equal-area partition of the sphere of directions
    /// (see [`coverage`]; for the accelerometer, of the six cube faces, see [`face_coverage`]).
    pub coverage: f64,
    /// Condition number of the column-scaled Jacobian of the norm residuals at the solution
    /// (dimensionless; 1 is ideal, large means the data do not determine the parameters).
    pub condition: f64,
}

/// Fraction of the [`COVERAGE_BANDS`] × [`COVERAGE_SECTORS`] cells of an equal-area partition of
/// the unit sphere that hold at least one of the directions `dirs` (zero vectors are ignored).
///
/// The bands are equal steps of the z component (equal area by Archimedes' theorem), the sectors
/// equal steps of the azimuth, so every cell has the area 4π/72 sr.
pub fn coverage(dirs: &[Vec3<f64>]) -> f64 {
    let mut occupied = [false; COVERAGE_BANDS * COVERAGE_SECTORS];
    for d in dirs {
        let n = norm(d);
        if n.is_finite() && n > 0.0 {
            let z = (d[2] / n).clamp(-1.0, 1.0);
            let band = (((z + 1.0) / 2.0 * COVERAGE_BANDS as f64) as usize).min(COVERAGE_BANDS - 1);
            let az = d[1].atan2(d[0]) + core::f64::consts::PI;
            let sector = ((az / core::f64::consts::TAU * COVERAGE_SECTORS as f64) as usize)
                .min(COVERAGE_SECTORS - 1);
            occupied[band * COVERAGE_SECTORS + sector] = true;
        }
    }
    occupied.iter().filter(|&&o| o).count() as f64 / occupied.len() as f64
}

/// Fraction (0–1) of the six faces of the cube (±x, ±y, ±z: the axis with the largest absolute
/// component and its sign) that hold at least one of the directions; six-position coverage.
pub fn face_coverage(dirs: &[Vec3<f64>]) -> f64 {
    let mut occupied = [false; 6];
    for d in dirs {
        let axis = (0..3)
            .max_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()))
            .unwrap_or(0);
        occupied[2 * axis + usize::from(d[axis] < 0.0)] = true;
    }
    occupied.iter().filter(|&&o| o).count() as f64 / 6.0
}

/// Euclidean norm of a 3-vector, scaled so that it overflows only when the norm itself does
/// (1e200 on one axis gives 1e200, not infinity).
pub(crate) fn norm(v: &Vec3<f64>) -> f64 {
    root_sum_squares(v)
}

/// `√(Σ xᵢ²)`, computed on the values scaled by the largest one, so that it overflows only when
/// the result does (infinite or NaN values give the largest magnitude or NaN).
fn root_sum_squares(values: &[f64]) -> f64 {
    let scale = values.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0) || scale.is_infinite() {
        return scale;
    }
    scale
        * values
            .iter()
            .map(|x| (x / scale).powi(2))
            .sum::<f64>()
            .sqrt()
}

/// A reading is an outlier when its magnitude exceeds this many times the median magnitude of
/// the readings (a sensor's readings never vary so much: a hard-iron offset as large as the field
/// leaves every magnitude below about 4 times the median).
pub const OUTLIER_RATIO: f64 = 10.0;

/// The first reading whose magnitude is more than [`OUTLIER_RATIO`] times the median magnitude
/// of `samples`, as [`CalibError::Outlier`] with its index in `samples`.
pub fn find_outlier(sensor: Sensor, samples: &[Vec3<f64>]) -> Result<(), CalibError> {
    let norms: Vec<f64> = samples.iter().map(norm).collect();
    let mut sorted = norms.clone();
    sorted.sort_by(f64::total_cmp);
    let Some(&median) = sorted.get(sorted.len() / 2) else {
        return Ok(());
    };
    match norms.iter().position(|n| *n > OUTLIER_RATIO * median) {
        Some(index) => {
            let v = samples[index];
            let axis = (0..3)
                .max_by(|&i, &j| v[i].abs().total_cmp(&v[j].abs()))
                .unwrap_or(0);
            Err(CalibError::Outlier {
                sensor,
                index,
                axis,
                value: v[axis],
                median,
            })
        }
        None => Ok(()),
    }
}

/// [`find_outlier`] over the readings `read` takes from the rows of `samples` (rows where it
/// gives `None` are skipped), with the error's index the row's index in `samples`: the one glitch
/// check of every sensor (the magnetometer's readings, the accelerometer's rows).
pub(crate) fn find_outlier_in(
    sensor: Sensor,
    samples: &[ImuSample],
    read: impl Fn(&ImuSample) -> Option<Vec3<f64>>,
) -> Result<(), CalibError> {
    let (rows, values): (Vec<usize>, Vec<Vec3<f64>>) = samples
        .iter()
        .enumerate()
        .filter_map(|(i, s)| read(s).map(|v| (i, v)))
        .unzip();
    find_outlier(sensor, &values).map_err(|e| match e {
        CalibError::Outlier {
            sensor,
            index,
            axis,
            value,
            median,
        } => CalibError::Outlier {
            sensor,
            index: rows.get(index).copied().unwrap_or(index),
            axis,
            value,
            median,
        },
        other => other,
    })
}

/// Refuses a fitted correction whose matrix mirrors the axes (a negative
/// [`dlkf::Calibration::determinant`]): the magnitudes a fit matches are the same for a matrix
/// and its mirror image, so the sign is the fit's choice, never the data's, and a mirrored
/// correction would turn the sensor's triad left-handed.
pub(crate) fn check_handedness(
    sensor: Sensor,
    calibration: &dlkf::Calibration<f64>,
) -> Result<(), CalibError> {
    let determinant = calibration.determinant();
    if determinant < 0.0 {
        return Err(CalibError::Mirrored {
            sensor,
            determinant,
        });
    }
    Ok(())
}

/// Rows at one extreme value, at least, that make a plateau (and at least 1 in 1000 samples), as
/// in `dlkf_io::SaturationCheck`.
const PLATEAU_MIN_ROWS: usize = 20;

/// Refuses an axis that saturates: its largest (or smallest) value is read on at least 20 samples
/// (and 1 in 1000), more often than the value next to it, while the other two axes vary (at
/// least 10 different pairs of their readings on those samples). Clipping
/// piles the readings up at the end of the range whatever the other axes read; noise, even
/// quantised, reads its extreme values least often. A finely quantised sensor held still (noise
/// below one step) reads one value on every axis for a whole pose, which is no clipping: the
/// other axes' pairs then take only a few values (a 0.6 µT step with 0.1 µT of noise on a
/// turntable's 5 s holds was refused before this condition).
pub fn check_saturation(sensor: Sensor, samples: &[Vec3<f64>]) -> Result<(), CalibError> {
    let min_rows = PLATEAU_MIN_ROWS.max(samples.len() / 1000);
    for axis in 0..3 {
        let mut v: Vec<f64> = samples.iter().map(|s| s[axis]).collect();
        v.sort_by(f64::total_cmp);
        for largest in [true, false] {
            if !largest {
                v.reverse();
            }
            let (rows, next) = end_runs(&v);
            let value = v[v.len() - 1];
            if rows >= min_rows && rows > next && others_vary(samples, axis, value) {
                return Err(CalibError::Saturated {
                    sensor,
                    axis,
                    value,
                    largest,
                    rows,
                });
            }
        }
    }
    Ok(())
}

/// The fewest different pairs of the other two axes' readings on the samples of a plateau that
/// make it clipping (see [`check_saturation`]).
const PLATEAU_MIN_OTHERS: usize = 10;

/// `true` when the samples whose `axis` reads `value` have at least [`PLATEAU_MIN_OTHERS`]
/// different pairs of readings on the other two axes.
fn others_vary(samples: &[Vec3<f64>], axis: usize, value: f64) -> bool {
    let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut pairs: Vec<(u64, u64)> = samples
        .iter()
        .filter(|s| s[axis] == value)
        .map(|s| (s[a].to_bits(), s[b].to_bits()))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs.len() >= PLATEAU_MIN_OTHERS
}

/// The lengths of the last run of equal values of `sorted` and of the run before it.
fn end_runs(sorted: &[f64]) -> (usize, usize) {
    let run = |v: &[f64]| {
        v.last()
            .map_or(0, |&x| v.iter().rev().take_while(|&&y| y == x).count())
    };
    let last = run(sorted);
    (last, run(&sorted[..sorted.len() - last]))
}

/// Checks a set of samples before a fit: at least `needed`, all finite, not all identical.
pub(crate) fn check_samples(
    sensor: Sensor,
    what: &'static str,
    samples: &[Vec3<f64>],
    needed: usize,
) -> Result<(), CalibError> {
    check_finite(sensor, samples)?;
    if samples.len() < needed {
        return Err(CalibError::TooFew {
            sensor,
            what,
            got: samples.len(),
            needed,
        });
    }
    let m = mean(samples);
    let spread = rms_distance(samples, &m);
    let scale = norm(&m).max(spread);
    if !(spread > 1e-9 * scale) {
        return Err(CalibError::Identical { sensor, spread });
    }
    Ok(())
}

/// Error for the first sample with a NaN or infinite component.
pub(crate) fn check_finite(sensor: Sensor, samples: &[Vec3<f64>]) -> Result<(), CalibError> {
    match samples
        .iter()
        .position(|v| !v.iter().all(|x| x.is_finite()))
    {
        Some(index) => Err(CalibError::NonFinite { sensor, index }),
        None => Ok(()),
    }
}

/// RMS distance of the samples from `m`, computed on scaled values so that it overflows only
/// when the result does.
fn rms_distance(samples: &[Vec3<f64>], m: &Vec3<f64>) -> f64 {
    let d: Vec<f64> = samples
        .iter()
        .map(|v| norm(&core::array::from_fn(|i| v[i] - m[i])))
        .collect();
    root_sum_squares(&d) / (d.len().max(1) as f64).sqrt()
}

/// Component-wise mean (zero for an empty slice), summing `x/n` so that finite samples give a
/// finite mean.
pub(crate) fn mean(v: &[Vec3<f64>]) -> Vec3<f64> {
    let n = v.len().max(1) as f64;
    core::array::from_fn(|k| v.iter().map(|x| x[k] / n).sum::<f64>())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fitted matrix with a reversed axis (determinant −1.02) is refused, naming the sensor
    /// and the determinant; a sensor's positive matrix is accepted.
    #[test]
    fn a_mirroring_fit_is_refused() {
        let mirrored = dlkf::Calibration {
            matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.02]],
            offset: [0.0; 3],
        };
        let err = check_handedness(Sensor::Accel, &mirrored).unwrap_err();
        assert_eq!(
            err.to_string(),
            "accelerometer: the fitted matrix has the determinant -1.0200: it mirrors the axes, \
             which the magnitudes fitted cannot choose, expected a positive determinant (a fit \
             gone astray; record the motion again)"
        );
        let right = dlkf::Calibration {
            matrix: [[1.02, 0.01, 0.0], [0.01, 0.98, 0.0], [0.0, 0.0, 1.0]],
            ..mirrored
        };
        assert_eq!(check_handedness(Sensor::Accel, &right), Ok(()));
    }
}
