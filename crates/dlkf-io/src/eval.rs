//! Accuracy of orientation estimates against ground truth: roll/pitch/yaw RMSE and the BROAD
//! benchmark's total, heading and inclination errors (Laidig et al., *Data* 6(7):72, 2021).
//!
//! For every sample the error quaternion is `q_err = q_est ⊗ q_gt⁻¹` (the error expressed in the
//! navigation frame; normalised, so files with rounded quaternions are handled), and
//! - total error `e = 2·acos(|w|)`,
//! - heading error `e_h = 2·atan(|z / w|)` (rotation about the vertical axis),
//! - inclination error `e_i = 2·acos(√(w² + z²))`,
//! - roll/pitch/yaw error: differences of the ZYX Euler angles of estimate and truth, each wrapped
//!   to (−180°, 180°].
//!
//! Per file, `RMSE = √(nanmean(e²))` over the evaluated samples (finite truth and estimate, and
//! mask = 1 when a mask is given); over several files, the plain mean of the per-file RMSEs.
//! Estimate and truth must be expressed in the same navigation frame.

use crate::error::{InputError, InputErrorKind};
use crate::table::{CsvReader, Row};
use dlkf::Quaternion;
use std::f64::consts::PI;
use std::path::Path;

/// Orientation errors of one sample, rad (NaN where undefined, e.g. a heading error for a
/// 180° rotation about a horizontal axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleErrors {
    /// Roll error, rad, in (−π, π].
    pub roll: f64,
    /// Pitch error, rad.
    pub pitch: f64,
    /// Yaw error, rad, in (−π, π].
    pub yaw: f64,
    /// Total error angle, rad, in [0, π].
    pub total: f64,
    /// Heading error, rad, in [0, π].
    pub heading: f64,
    /// Inclination error, rad, in [0, π].
    pub inclination: f64,
}

impl SampleErrors {
    fn as_array(&self) -> [f64; 6] {
        [
            self.roll,
            self.pitch,
            self.yaw,
            self.total,
            self.heading,
            self.inclination,
        ]
    }
}

/// Wraps an angle (rad) to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a - 2.0 * PI * (a / (2.0 * PI)).round();
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

/// The errors of `estimate` against `truth` (both rotating body into the same navigation frame);
/// all NaN when either has a NaN component (no estimate, or no truth).
pub fn sample_errors(estimate: &Quaternion<f64>, truth: &Quaternion<f64>) -> SampleErrors {
    let e = *estimate * truth.conjugate();
    let e = e.normalized();
    let (w, z) = (e.w.abs(), e.z.abs());
    let est = estimate.normalized().to_euler();
    let gt = truth.normalized().to_euler();
    // the angles from atan2 of the sine and cosine halves: `2·acos(w)` cannot resolve an
    // angle below about 1e-6° (w rounds to 1)
    let tilt = (e.x * e.x + e.y * e.y).sqrt();
    SampleErrors {
        roll: wrap_angle(est.roll - gt.roll),
        pitch: wrap_angle(est.pitch - gt.pitch),
        yaw: wrap_angle(est.yaw - gt.yaw),
        total: 2.0 * (tilt * tilt + z * z).sqrt().atan2(w),
        heading: 2.0 * (z / w).atan(),
        inclination: 2.0 * tilt.atan2((w * w + z * z).sqrt()),
    }
}

/// Root-mean-square errors, degrees, and the number of samples they were computed from.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Rmse {
    /// Evaluated samples (for a mean over files: their sum).
    pub samples: u64,
    /// Rows of the truth (finite, and mask 1 when masked) left out because the estimate has
    /// none there: an empty or NaN quaternion, or, joined on time, no estimate row at that
    /// time. Not in `samples`; for a mean over files, their sum.
    pub unestimated: u64,
    /// Roll RMSE, degrees.
    pub roll: f64,
    /// Pitch RMSE, degrees.
    pub pitch: f64,
    /// Yaw RMSE, degrees.
    pub yaw: f64,
    /// BROAD total error RMSE, degrees.
    pub total: f64,
    /// BROAD heading error RMSE, degrees.
    pub heading: f64,
    /// BROAD inclination error RMSE, degrees.
    pub inclination: f64,
}

impl Rmse {
    fn from_array(samples: u64, v: [f64; 6]) -> Self {
        Self {
            samples,
            unestimated: 0,
            roll: v[0],
            pitch: v[1],
            yaw: v[2],
            total: v[3],
            heading: v[4],
            inclination: v[5],
        }
    }

    fn as_array(&self) -> [f64; 6] {
        [
            self.roll,
            self.pitch,
            self.yaw,
            self.total,
            self.heading,
            self.inclination,
        ]
    }

    /// The plain mean of per-file RMSEs (`samples` is the total). `None` for no files.
    pub fn mean(per_file: &[Rmse]) -> Option<Rmse> {
        if per_file.is_empty() {
            return None;
        }
        let n = per_file.len() as f64;
        let mut sum = [0.0; 6];
        for r in per_file {
            for (s, v) in sum.iter_mut().zip(r.as_array()) {
                *s += v;
            }
        }
        let samples = per_file.iter().map(|r| r.samples).sum();
        Some(Rmse {
            unestimated: per_file.iter().map(|r| r.unestimated).sum(),
            ..Rmse::from_array(samples, sum.map(|s| s / n))
        })
    }
}

/// Accumulates squared errors for `√(nanmean(e²))`, each metric ignoring its own NaNs.
#[derive(Clone, Debug, Default)]
pub struct RmseAccumulator {
    sum_sq: [f64; 6],
    count: [u64; 6],
    samples: u64,
}

impl RmseAccumulator {
    /// Adds one sample's errors.
    pub fn add(&mut self, e: &SampleErrors) {
        self.samples += 1;
        for ((s, c), v) in self
            .sum_sq
            .iter_mut()
            .zip(&mut self.count)
            .zip(e.as_array())
        {
            if !v.is_nan() {
                *s += v * v;
                *c += 1;
            }
        }
    }

    /// The RMSEs in degrees (NaN for a metric without any sample).
    pub fn finish(&self) -> Rmse {
        let mut v = [f64::NAN; 6];
        for ((r, s), c) in v.iter_mut().zip(self.sum_sq).zip(self.count) {
            if c > 0 {
                *r = (s / c as f64).sqrt().to_degrees();
            }
        }
        Rmse::from_array(self.samples, v)
    }
}

/// An orientation time series read from a CSV file with columns `qw,qx,qy,qz` and optionally
/// `t` and a mask column. Empty quaternion fields are read as NaN (no estimate at that row).
#[derive(Clone, Debug, Default)]
pub struct Orientations {
    /// The file name, for messages.
    pub file: String,
    /// Timestamps, s, when the file has a `t` column.
    pub t: Option<Vec<f64>>,
    /// Quaternions (w, x, y, z), possibly NaN.
    pub q: Vec<Quaternion<f64>>,
    /// Mask values, when a mask column was requested.
    pub mask: Option<Vec<f64>>,
    /// The file's line of each row (for messages), when read from a file.
    pub lines: Option<Vec<u64>>,
    /// The first row whose quaternion's norm is more than 1 % from 1 (its line and the
    /// norm): quaternions are used normalised, but such a norm suggests wrong columns.
    pub first_non_unit: Option<(u64, f64)>,
}

impl Orientations {
    /// [`EvalError::UnsortedTimes`] at the first timestamp that is not finite or not later than
    /// the previous one; `Ok` without a `t` column.
    pub fn check_times(&self) -> Result<(), EvalError> {
        let Some(t) = &self.t else {
            return Ok(());
        };
        match (0..t.len()).find(|&i| !t[i].is_finite() || i > 0 && t[i] <= t[i - 1]) {
            Some(i) => Err(EvalError::UnsortedTimes {
                file: self.file.clone(),
                line: self.lines.as_ref().map(|l| l[i]),
                row: i + 1,
                t: t[i],
            }),
            None => Ok(()),
        }
    }

    /// Reads `qw,qx,qy,qz` (and `t` if present, and `mask_column` if given, which must exist).
    pub fn read(path: &Path, mask_column: Option<&str>) -> Result<Self, InputError> {
        let mut csv = CsvReader::open(path)?;
        let qi = [
            csv.require("qw", None)?,
            csv.require("qx", None)?,
            csv.require("qy", None)?,
            csv.require("qz", None)?,
        ];
        let ti = csv.column("t");
        let mi = mask_column.map(|m| csv.require(m, None)).transpose()?;
        let mut out = Orientations {
            file: csv.file().to_string(),
            t: ti.map(|_| Vec::new()),
            mask: mi.map(|_| Vec::new()),
            lines: Some(Vec::new()),
            ..Default::default()
        };
        csv.for_each_row(|row| {
            let (q, norm) = quaternion(row, &qi)?;
            if (norm - 1.0).abs() > 0.01 && out.first_non_unit.is_none() {
                out.first_non_unit = Some((row.line(), norm));
            }
            out.q.push(q);
            if let Some(lines) = out.lines.as_mut() {
                lines.push(row.line());
            }
            if let (Some(i), Some(t)) = (ti, out.t.as_mut()) {
                t.push(row.required(i)?);
            }
            if let (Some(i), Some(m)) = (mi, out.mask.as_mut()) {
                m.push(row.number(i)?.unwrap_or(f64::NAN));
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// Whether row `i` holds an estimate (its four components finite).
    fn finite(&self, i: usize) -> bool {
        let q = &self.q[i];
        [q.w, q.x, q.y, q.z].iter().all(|v| v.is_finite()) && q.norm() > 0.0
    }
}

/// The quaternion of a row, scaled by its largest component, and its norm as written (NaN
/// for no estimate): all four fields empty (or NaN) is "no estimate"; some but not all empty,
/// all zero, or an infinite component (`inf`, `1e999`) is an error naming the line and column.
fn quaternion(row: &Row<'_>, qi: &[usize; 4]) -> Result<(Quaternion<f64>, f64), InputError> {
    let mut v = [f64::NAN; 4];
    let mut empty = None;
    for (slot, &i) in v.iter_mut().zip(qi) {
        match row.number(i)? {
            Some(x) if x.is_infinite() => {
                let found = crate::error::shorten(row.text(i));
                return Err(row.error(i, InputErrorKind::NonFinite { found }));
            }
            Some(x) => *slot = x,
            None => empty = empty.or(Some(i)),
        }
    }
    // scaled by its largest component, so that a finite quaternion of any size has a finite
    // norm (components of 1e160 would overflow it and read as a 180° error)
    let largest = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let scale = if largest.is_finite() && largest > 0.0 {
        largest
    } else {
        1.0
    };
    let q = Quaternion::new(v[0] / scale, v[1] / scale, v[2] / scale, v[3] / scale);
    match empty {
        Some(i) if v.iter().any(|x| !x.is_nan()) => {
            Err(row.error(i, InputErrorKind::PartialQuaternion))
        }
        None if q.norm() == 0.0 => Err(row.error(qi[0], InputErrorKind::ZeroQuaternion)),
        _ => Ok((q, q.norm() * scale)),
    }
}

/// Why two files could not be evaluated together.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A file could not be read.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The row counts differ and the rows cannot be matched by time.
    #[error("{estimate} has {estimate_rows} rows but {truth} has {truth_rows}: expected equal row counts, or a `t` column in both files to join on time")]
    Length {
        /// Estimate file name.
        estimate: String,
        /// Estimate row count.
        estimate_rows: usize,
        /// Truth file name.
        truth: String,
        /// Truth row count.
        truth_rows: usize,
    },
    /// A series to be joined or drawn on time has a timestamp that is not finite or not later
    /// than the previous one (the rows are joined by walking both files in time order).
    #[error("{file}: {}: column `t`: timestamp {} s, expected finite timestamps that increase strictly", .line.map_or(format!("data row {row}"), |l| format!("line {l}")), crate::Shortest(*.t))]
    UnsortedTimes {
        /// The series' file name.
        file: String,
        /// The file's line of the first such timestamp, when the series was read from a file.
        line: Option<u64>,
        /// The 1-based data row (after the header, blank lines not counted) of that timestamp.
        row: usize,
        /// That timestamp, s.
        t: f64,
    },
    /// Joined on time, the two files have no timestamp in common (within [`TIME_TOLERANCE`]).
    #[error("{estimate} against {truth}: no timestamps in common (within 1e-6 s), expected the estimate's `t` to be the truth's (e.g. `dlkf filter` run on the truth's own file)")]
    NoCommonTimes {
        /// Estimate file name.
        estimate: String,
        /// Truth file name.
        truth: String,
    },
    /// No row pair survived the filtering (mask, NaN truth, time matching).
    #[error("{estimate} against {truth}: no samples to evaluate (expected rows with finite truth{mask})")]
    NoSamples {
        /// Estimate file name.
        estimate: String,
        /// Truth file name.
        truth: String,
        /// Description of the mask condition, if any.
        mask: String,
    },
}

/// How estimate and truth rows were matched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Join {
    /// Row `i` with row `i` (equal row counts).
    RowOrder,
    /// Rows with the same timestamp (within [`TIME_TOLERANCE`]).
    Time,
}

/// Two timestamps closer than this are the same sample when joining on time, s.
pub const TIME_TOLERANCE: f64 = 1e-6;

/// Pairs of (estimate row, truth row): by row order for equal lengths (when both files have
/// timestamps, only if they agree row by row within [`TIME_TOLERANCE`]), else by time, which
/// must pair at least one row ([`EvalError::NoCommonTimes`]).
pub fn pair_rows(
    est: &Orientations,
    truth: &Orientations,
) -> Result<(Vec<(usize, usize)>, Join), EvalError> {
    let same_times = match (&est.t, &truth.t) {
        (Some(te), Some(tg)) => te
            .iter()
            .zip(tg)
            .all(|(a, b)| (a - b).abs() <= TIME_TOLERANCE),
        _ => true,
    };
    if est.q.len() == truth.q.len() && same_times {
        return Ok(((0..est.q.len()).map(|i| (i, i)).collect(), Join::RowOrder));
    }
    let (Some(te), Some(tg)) = (&est.t, &truth.t) else {
        return Err(EvalError::Length {
            estimate: est.file.clone(),
            estimate_rows: est.q.len(),
            truth: truth.file.clone(),
            truth_rows: truth.q.len(),
        });
    };
    est.check_times()?;
    truth.check_times()?;
    let mut pairs = Vec::with_capacity(te.len().min(tg.len()));
    let (mut i, mut j) = (0, 0);
    while i < te.len() && j < tg.len() {
        let d = te[i] - tg[j];
        if d.abs() <= TIME_TOLERANCE {
            pairs.push((i, j));
            i += 1;
            j += 1;
        } else if d < 0.0 {
            i += 1;
        } else {
            j += 1;
        }
    }
    if pairs.is_empty() {
        return Err(EvalError::NoCommonTimes {
            estimate: est.file.clone(),
            truth: truth.file.clone(),
        });
    }
    Ok((pairs, Join::Time))
}

/// The RMSEs of one estimate against its truth: rows with finite truth and estimate and, when
/// the truth was read with a mask, mask exactly 1. The truth's other such rows are counted in
/// [`Rmse::unestimated`].
pub fn evaluate(est: &Orientations, truth: &Orientations) -> Result<(Rmse, Join), EvalError> {
    let (pairs, join) = pair_rows(est, truth)?;
    let scored = |j: usize| truth.mask.as_ref().is_none_or(|m| m[j] == 1.0) && truth.finite(j);
    let mut acc = RmseAccumulator::default();
    for (i, j) in pairs {
        if scored(j) && est.finite(i) {
            acc.add(&sample_errors(&est.q[i], &truth.q[j]));
        }
    }
    // every truth row is in at most one pair
    let unestimated = (0..truth.q.len()).filter(|&j| scored(j)).count() as u64 - acc.samples;
    if acc.samples == 0 {
        return Err(EvalError::NoSamples {
            estimate: est.file.clone(),
            truth: truth.file.clone(),
            mask: if truth.mask.is_some() {
                " and mask = 1".into()
            } else {
                String::new()
            },
        });
    }
    Ok((
        Rmse {
            unestimated,
            ..acc.finish()
        },
        join,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlkf::EulerAngles;

    const DEG: f64 = PI / 180.0;

    fn about(axis: [f64; 3], deg: f64) -> Quaternion<f64> {
        Quaternion::from_axis_angle(axis, deg * DEG)
    }

    #[test]
    fn pure_heading_error() {
        // 10° about the vertical: total = heading = 10°, inclination 0, yaw 10°.
        let gt = Quaternion::from_euler(EulerAngles::from_degrees(20.0, -30.0, 40.0));
        let est = about([0.0, 0.0, 1.0], 10.0) * gt;
        let e = sample_errors(&est, &gt);
        assert!((e.total / DEG - 10.0).abs() < 1e-9);
        assert!((e.heading / DEG - 10.0).abs() < 1e-9);
        assert!(e.inclination.abs() < 1e-6);
        assert!((e.yaw / DEG - 10.0).abs() < 1e-9);
        assert!(e.roll.abs() < 1e-9 && e.pitch.abs() < 1e-9);
    }

    #[test]
    fn pure_inclination_error() {
        // 5° about the navigation x axis at zero truth: inclination 5°, heading 0.
        let gt = Quaternion::identity();
        let est = about([1.0, 0.0, 0.0], 5.0);
        let e = sample_errors(&est, &gt);
        assert!((e.total / DEG - 5.0).abs() < 1e-9);
        assert!((e.inclination / DEG - 5.0).abs() < 1e-9);
        assert!(e.heading.abs() < 1e-12);
        assert!((e.roll / DEG - 5.0).abs() < 1e-9);
    }

    #[test]
    fn hand_computed_mixed_error() {
        // q_err = (cos 15°, 0, sin 15°·0.6, sin 15°·0.8) is a 30° rotation about (0, .6, .8):
        // heading 2·atan(0.8·sin15/cos15), inclination 2·acos(√(cos²15 + 0.64 sin²15)).
        let (s, c) = (15.0 * DEG).sin_cos();
        let qe = Quaternion::new(c, 0.0, 0.6 * s, 0.8 * s);
        let e = sample_errors(&qe, &Quaternion::identity());
        assert!((e.total / DEG - 30.0).abs() < 1e-9);
        let h = 2.0 * (0.8 * s / c).atan();
        let i = 2.0 * (c * c + 0.64 * s * s).sqrt().acos();
        assert!((e.heading - h).abs() < 1e-12);
        assert!((e.inclination - i).abs() < 1e-12);
        // numbers written out (computed independently): 24.1976°, 17.8674°
        assert!((h / DEG - 24.1976).abs() < 1e-3, "{}", h / DEG);
        assert!((i / DEG - 17.8674).abs() < 1e-3, "{}", i / DEG);
    }

    #[test]
    fn sign_and_norm_of_quaternions_do_not_matter() {
        let gt = about([0.3, -0.2, 0.9], 70.0);
        let est = about([1.0, 1.0, 0.0], 3.0) * gt;
        let a = sample_errors(&est, &gt);
        let neg = Quaternion::new(-2.0 * est.w, -2.0 * est.x, -2.0 * est.y, -2.0 * est.z);
        let b = sample_errors(&neg, &gt);
        for (x, y) in a.as_array().iter().zip(b.as_array()) {
            assert!((x - y).abs() < 1e-12);
        }
    }

    #[test]
    fn a_missing_estimate_or_truth_has_no_error_not_a_zero_one() {
        let q = about([0.3, -0.2, 0.9], 70.0);
        let nan = Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        for e in [sample_errors(&nan, &q), sample_errors(&q, &nan)] {
            assert!(e.as_array().iter().all(|v| v.is_nan()), "{e:?}");
        }
        // a cosine rounded just above 1 is still a zero angle
        let e = sample_errors(&q, &q);
        assert_eq!((e.total, e.inclination), (0.0, 0.0));
    }

    /// Errors far below 1e-6° are resolved (`2·acos(w)` gave 0 for all of them).
    #[test]
    fn tiny_errors_are_resolved() {
        for deg in [1e-9, 1e-6, 1e-3] {
            let e = sample_errors(&about([1.0, 0.0, 0.0], deg), &Quaternion::identity());
            let (total, incl) = (e.total.to_degrees(), e.inclination.to_degrees());
            assert!((total - deg).abs() < 1e-9 * deg, "{deg}: {total}");
            assert!((incl - deg).abs() < 1e-9 * deg, "{deg}: {incl}");
            let e = sample_errors(&about([0.0, 0.0, 1.0], deg), &Quaternion::identity());
            assert!((e.total.to_degrees() - deg).abs() < 1e-9 * deg, "{deg}");
        }
    }

    /// Near ±90° of pitch a tiny error moves roll and yaw a lot (docs/cli.md): at pitch
    /// 89.999°, 0.001° about north.
    #[test]
    fn roll_and_yaw_differences_are_large_near_gimbal_lock() {
        let truth = Quaternion::from_euler(dlkf::EulerAngles::from_degrees(0.0, 89.999, 0.0));
        let e = sample_errors(&(about([1.0, 0.0, 0.0], 0.001) * truth), &truth);
        let deg = |a: f64| a.to_degrees().abs();
        assert!((deg(e.total) - 0.001).abs() < 1e-9, "{e:?}");
        assert!(
            (deg(e.roll) - 45.0).abs() < 0.01 && (deg(e.yaw) - 45.0).abs() < 0.01,
            "{e:?}"
        );
    }

    #[test]
    fn yaw_error_wraps_across_180() {
        let gt = Quaternion::from_euler(EulerAngles::from_degrees(0.0, 0.0, 179.0));
        let est = Quaternion::from_euler(EulerAngles::from_degrees(0.0, 0.0, -179.0));
        let e = sample_errors(&est, &gt);
        assert!((e.yaw / DEG - 2.0).abs() < 1e-9, "{}", e.yaw / DEG);
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn rmse_is_root_nanmean_of_squares_and_mean_is_plain() {
        let mut acc = RmseAccumulator::default();
        let mk = |v: f64, h: f64| SampleErrors {
            roll: v,
            pitch: v,
            yaw: v,
            total: v,
            heading: h,
            inclination: v,
        };
        acc.add(&mk(3.0 * DEG, f64::NAN));
        acc.add(&mk(4.0 * DEG, 2.0 * DEG));
        let r = acc.finish();
        assert_eq!(r.samples, 2);
        assert!((r.total - (12.5f64).sqrt()).abs() < 1e-9);
        assert!((r.heading - 2.0).abs() < 1e-9, "NaN sample ignored");
        let m = Rmse::mean(&[r, Rmse { total: 1.0, ..r }]).unwrap();
        assert!((m.total - ((12.5f64).sqrt() + 1.0) / 2.0).abs() < 1e-9);
        assert_eq!(m.samples, 4);
        assert!(Rmse::mean(&[]).is_none());
    }

    fn series(
        t: Option<Vec<f64>>,
        q: Vec<Quaternion<f64>>,
        mask: Option<Vec<f64>>,
    ) -> Orientations {
        Orientations {
            file: "f".into(),
            t,
            q,
            mask,
            lines: None,
            first_non_unit: None,
        }
    }

    #[test]
    fn evaluate_skips_nan_truth_and_masked_rows() {
        let id = Quaternion::identity();
        let nan = Quaternion::new(f64::NAN, 0.0, 0.0, 0.0);
        let est = series(
            None,
            vec![
                about([1.0, 0.0, 0.0], 2.0),
                about([1.0, 0.0, 0.0], 50.0),
                about([1.0, 0.0, 0.0], 4.0),
                id,
            ],
            None,
        );
        let truth = series(None, vec![id, id, id, nan], Some(vec![1.0, 0.0, 1.0, 1.0]));
        let (r, join) = evaluate(&est, &truth).unwrap();
        assert_eq!(join, Join::RowOrder);
        assert_eq!((r.samples, r.unestimated), (2, 0));
        assert!((r.total - 10f64.sqrt()).abs() < 1e-9, "{}", r.total);
        assert!((r.roll - 10f64.sqrt()).abs() < 1e-9);
        // an estimate missing where the truth is valid and masked in is counted, not used
        let mut gap = est.clone();
        gap.q[2] = nan;
        let (r, _) = evaluate(&gap, &truth).unwrap();
        assert_eq!((r.samples, r.unestimated), (1, 1));
        assert!((r.total - 2.0).abs() < 1e-9, "{}", r.total);
        assert_eq!(Rmse::mean(&[r, r]).unwrap().unestimated, 2);
    }

    #[test]
    fn empty_rows_are_no_estimate_and_partial_or_zero_quaternions_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let read = |text: &str| {
            let p = dir.path().join("e.csv");
            std::fs::write(&p, text).unwrap();
            Orientations::read(&p, None).map_err(|e| e.to_string())
        };
        let ok = read("t,qw,qx,qy,qz\n0,,,,\n0.01,1,0,0,0\n").unwrap();
        assert!(!ok.finite(0) && ok.finite(1));
        // a quaternion of any finite size is its direction: 1e160 components do not overflow
        let big = read("t,qw,qx,qy,qz\n0,1e160,1e160,0,0\n").unwrap();
        let e = sample_errors(&big.q[0], &about([1.0, 0.0, 0.0], 90.0));
        assert!(e.total.abs() < 1e-12, "{}", e.total);
        let tiny = read("t,qw,qx,qy,qz\n0,1e-320,0,0,0\n").unwrap();
        assert!(tiny.finite(0) && (tiny.q[0].norm() - 1.0).abs() < 1e-15);
        // an infinite component is an error, a norm far from 1 is remembered (wrong columns?)
        let e = read("t,qw,qx,qy,qz\n0,1e999,0,0,0\n").unwrap_err();
        assert!(
            e.ends_with("line 2: column `qw`: expected a finite number, found `1e999`"),
            "{e}"
        );
        let loose = read("t,qw,qx,qy,qz\n0,1,0,0,0\n1,0.001,0,0,0.001\n").unwrap();
        let (line, norm) = loose.first_non_unit.unwrap();
        assert!(
            line == 3 && (norm - 0.001 * 2f64.sqrt()).abs() < 1e-12,
            "{line} {norm}"
        );
        assert_eq!(ok.first_non_unit, None);
        let e = read("t,qw,qx,qy,qz\n0,,0,0,0\n").unwrap_err();
        assert!(e.ends_with("line 2: column `qw`: empty, expected all four of qw,qx,qy,qz or none (no estimate at this row)"), "{e}");
        let e = read("t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,0,0,0,0\n").unwrap_err();
        assert!(
            e.ends_with("line 3: column `qw`: quaternion is zero, expected a unit quaternion"),
            "{e}"
        );
        // a repeated time is read (it matters only when the files are joined on time), and a
        // time out of order is reported at its line, blank lines counted
        let repeated = read("t,qw,qx,qy,qz\n\n0,1,0,0,0\n0,1,0,0,0\n").unwrap();
        let e = repeated.check_times().unwrap_err().to_string();
        assert_eq!(e, "f: line 4: column `t`: timestamp 0 s, expected finite timestamps that increase strictly".replace("f:", &format!("{}:", repeated.file)));
        // a huge time in its shortest form, not three hundred digits
        let huge = read("t,qw,qx,qy,qz\n1e300,1,0,0,0\n-1e300,1,0,0,0\n").unwrap();
        let e = huge.check_times().unwrap_err().to_string();
        assert!(e.ends_with("line 3: column `t`: timestamp -1e300 s, expected finite timestamps that increase strictly"), "{e}");
    }

    #[test]
    fn joining_on_time_refuses_unsorted_times_and_row_order_does_not_need_them() {
        let id = Quaternion::identity();
        let unsorted = series(Some(vec![0.2, 0.1, 0.3]), vec![id; 3], None);
        let truth = series(Some(vec![0.1, 0.2, 0.3, 0.4]), vec![id; 4], None);
        assert!(matches!(
            evaluate(&unsorted, &truth),
            Err(EvalError::UnsortedTimes { .. })
        ));
        let nan = series(Some(vec![0.1, f64::NAN, 0.3]), vec![id; 3], None);
        let e = evaluate(&truth, &nan).unwrap_err();
        assert!(matches!(e, EvalError::UnsortedTimes { row: 2, .. }), "{e}");
        // equal lengths, one file without times: joined by row order, the times are not used
        let repeated = series(Some(vec![0.1, 0.1, 0.2]), vec![id; 3], None);
        let untimed = series(None, vec![id; 3], None);
        assert_eq!(evaluate(&untimed, &repeated).unwrap().1, Join::RowOrder);
    }

    #[test]
    fn evaluate_joins_on_time_when_lengths_differ() {
        let id = Quaternion::identity();
        let x3 = about([0.0, 0.0, 1.0], 3.0);
        let est = series(Some(vec![0.1, 0.3]), vec![x3, x3], None);
        let truth = series(Some(vec![0.0, 0.1, 0.2, 0.3 + 1e-9]), vec![id; 4], None);
        let (r, join) = evaluate(&est, &truth).unwrap();
        assert_eq!(join, Join::Time);
        // the truth's rows at 0.0 and 0.2 have no estimate row: counted, not scored
        assert_eq!((r.samples, r.unestimated), (2, 2));
        assert!((r.heading - 3.0).abs() < 1e-9);
        let no_t = series(None, vec![x3, x3], None);
        assert!(matches!(
            evaluate(&no_t, &truth),
            Err(EvalError::Length { .. })
        ));
        let all_masked = series(None, vec![id, id], Some(vec![0.0, 0.0]));
        assert!(matches!(
            evaluate(&no_t, &all_masked),
            Err(EvalError::NoSamples { .. })
        ));
        // equal lengths but different times: joined on time, so a shifted record has no pairs
        let shifted = series(Some(vec![1000.1, 1000.3]), vec![x3, x3], None);
        let two = series(Some(vec![0.1, 0.3]), vec![id, id], None);
        assert!(matches!(
            evaluate(&shifted, &two),
            Err(EvalError::NoCommonTimes { .. })
        ));
        assert_eq!(evaluate(&est, &two).unwrap().1, Join::RowOrder);
    }
}
