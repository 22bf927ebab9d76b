//! Gyroscope bias (and its uncertainty) from automatically detected static segments.

use crate::quality::{check_finite, mean};
use crate::static_detect::{Segment, StaticDetector};
use crate::{CalibError, ImuSample, Sensor};
use dlkf::{Calibration, Vec3};

/// Settings of the gyroscope bias fit.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GyroSettings {
    /// The static-segment detector. Default: [`StaticDetector::default`].
    pub detector: StaticDetector,
}

impl GyroSettings {
    /// Checks the settings (the detector's).
    pub fn validate(&self) -> Result<(), CalibError> {
        self.detector.validate()
    }
}

/// The result of a gyroscope bias fit.
#[derive(Clone, Debug, PartialEq)]
pub struct GyroFit {
    /// The correction to store: offset = bias, identity matrix.
    pub calibration: Calibration<f64>,
    /// Estimated bias per axis, rad/s (mean of all static samples).
    pub bias: Vec3<f64>,
    /// One-sigma uncertainty of the bias per axis, rad/s: the standard error from batch means
    /// (batches of one detector window inside the static segments), which accounts for noise
    /// correlated up to the window length; the white-noise value `noise_std/√N` when fewer than
    /// two batches exist.
    pub bias_std_error: Vec3<f64>,
    /// Noise standard deviation per axis, rad/s: pooled over the batches of
    /// [`Self::bias_std_error`], each less its own straight-line trend (so that the slow start of
    /// a motion at a segment's end, which the detector lets in, is not taken for noise: on a
    /// simulated tumble with σ = 0.002 rad/s the plain standard deviation of the static samples
    /// was 0.006); the plain standard deviation when fewer than two batches exist.
    pub noise_std: Vec3<f64>,
    /// The static segments used.
    pub segments: Vec<Segment>,
    /// Total number of static samples used.
    pub static_samples: usize,
    /// The axes whose reading did not change in any static sample: a quantisation step coarser
    /// than the noise (then the bias is known to one step only), or a stuck or saturated sensor.
    pub constant_axes: [bool; 3],
}

/// Estimates the gyro bias from the static segments of `samples`.
///
/// The segments must agree ([`CalibError::SegmentsDisagree`] otherwise): on every axis the mean
/// rates of any two segments lie within the detector's limit
/// [`StaticDetector::gyro_std_max`] of each other, and the standard deviation of all static
/// samples is at most twice that limit. A constant turn looks still to the detector's per-window
/// statistic (a turn about a near-vertical axis leaves the accelerometer still too), but its
/// segments read the turn rate while the others read the bias.
pub fn fit_gyro(samples: &[ImuSample], settings: &GyroSettings) -> Result<GyroFit, CalibError> {
    settings.validate()?;
    let gyro: Vec<Vec3<f64>> = samples.iter().map(|s| s.gyro).collect();
    check_finite(Sensor::Gyro, &gyro)?;
    let segments = settings.detector.segments(samples, Sensor::Gyro)?;
    let values: Vec<Vec3<f64>> = segments
        .iter()
        .flat_map(|s| gyro[s.start..s.end].iter().copied())
        .collect();
    let n = values.len();
    let bias = mean(&values);
    let plain_std: Vec3<f64> = core::array::from_fn(|k| {
        let ss: f64 = values.iter().map(|v| (v[k] - bias[k]).powi(2)).sum();
        (ss / (n.max(2) - 1) as f64).sqrt()
    });
    check_agreement(
        samples,
        &segments,
        &plain_std,
        settings.detector.gyro_std_max,
    )?;
    let constant_axes = core::array::from_fn(|k| values.iter().all(|v| v[k] == values[0][k]));
    let batch_len = settings.detector.window_len(samples)?;
    let batches: Vec<&[Vec3<f64>]> = segments
        .iter()
        .flat_map(|s| gyro[s.start..s.end].chunks_exact(batch_len))
        .collect();
    // the batch statistics need two batches; with fewer, the white-noise values of all samples
    let (noise_std, bias_std_error) = if batches.len() >= 2 {
        (detrended_std(&batches), batch_means_std_error(&batches))
    } else {
        (plain_std, plain_std.map(|s| s / (n as f64).sqrt()))
    };
    Ok(GyroFit {
        calibration: Calibration::offset_only(bias),
        bias,
        bias_std_error,
        noise_std,
        segments,
        static_samples: n,
        constant_axes,
    })
}

/// The standard error per axis of the mean of all batches from the scatter of the batch means.
fn batch_means_std_error(batches: &[&[Vec3<f64>]]) -> Vec3<f64> {
    let means: Vec<Vec3<f64>> = batches.iter().map(|b| mean(b)).collect();
    let nb = means.len() as f64;
    let bm = mean(&means);
    core::array::from_fn(|k| {
        let ss: f64 = means.iter().map(|v| (v[k] - bm[k]).powi(2)).sum();
        (ss / (nb - 1.0) / nb).sqrt()
    })
}

/// The pooled standard deviation per axis of the residuals of each batch about its own
/// least-squares straight line in the sample index (`n − 2` degrees of freedom per batch).
fn detrended_std(batches: &[&[Vec3<f64>]]) -> Vec3<f64> {
    let (mut ss, mut dof) = ([0.0; 3], 0.0);
    for b in batches {
        let n = b.len() as f64;
        let centre = (n - 1.0) / 2.0;
        let sxx: f64 = (0..b.len()).map(|i| (i as f64 - centre).powi(2)).sum();
        let m = mean(b);
        for (k, ss_k) in ss.iter_mut().enumerate() {
            let sxy: f64 = b
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64 - centre) * (v[k] - m[k]))
                .sum();
            let slope = sxy / sxx;
            *ss_k += b
                .iter()
                .enumerate()
                .map(|(i, v)| (v[k] - m[k] - slope * (i as f64 - centre)).powi(2))
                .sum::<f64>();
        }
        dof += n - 2.0;
    }
    ss.map(|s| (s / dof).sqrt())
}

/// [`CalibError::SegmentsDisagree`] when, on some axis, two segments' mean rates differ by more
/// than `limit` (rad/s) or the pooled standard deviation exceeds `2·limit`.
fn check_agreement(
    samples: &[ImuSample],
    segments: &[Segment],
    pooled_std: &Vec3<f64>,
    limit: f64,
) -> Result<(), CalibError> {
    let means: Vec<(f64, Vec3<f64>)> = segments
        .iter()
        .map(|s| (samples[s.start].t, s.mean(samples, |x| x.gyro)))
        .collect();
    for (axis, &pooled) in pooled_std.iter().enumerate() {
        let by_axis =
            |a: &&(f64, Vec3<f64>), b: &&(f64, Vec3<f64>)| a.1[axis].total_cmp(&b.1[axis]);
        let (Some(lo), Some(hi)) = (means.iter().min_by(by_axis), means.iter().max_by(by_axis))
        else {
            continue;
        };
        if hi.1[axis] - lo.1[axis] > limit || pooled > 2.0 * limit {
            return Err(CalibError::SegmentsDisagree {
                sensor: Sensor::Gyro,
                axis,
                lowest: lo.1[axis],
                lowest_t: lo.0,
                highest: hi.1[axis],
                highest_t: hi.0,
                pooled_std: pooled,
                limit,
            });
        }
    }
    Ok(())
}
