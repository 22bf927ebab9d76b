//! IEEE Std 952 read-out of an Allan deviation curve.
//!
//! On a log–log Allan plot each noise type is a straight line of known slope:
//! quantisation `σ_A = √3 Q / T` (slope −1), angle random walk `σ_A = N / √T` (−½), bias
//! instability a flat floor `σ_A = √(2 ln 2 / π) B ≈ 0.664 B` (0), rate random walk
//! `σ_A = K √(T/3)` (+½) and rate ramp `σ_A = R T / √2` (+1).
//!
//! **Method (robust slope fitting).** Only points with at least `min_edf` equivalent degrees of
//! freedom are used. For slope `s`, the local slopes `Δ ln σ_A / Δ ln T` between neighbouring
//! points are compared with `s`; the longest contiguous run of points joined by local slopes
//! within `slope_tolerance` of `s` is the region of that noise type (at least `min_points`
//! points). There, `c = ln σ_A − s ln T` is constant up to noise, and its *median* over the run
//! (insensitive to the bend points at the ends of the run) gives the line's intercept, from which
//! the coefficient follows. Bias instability is read the same way as a slope-0 line: the median
//! Allan deviation over the longest flat run, divided by 0.6643 (the median rather than the
//! minimum, which noise biases low).
//!
//! Units: with the input in u (e.g. rad/s) and T in s, N is in u·√s = u/√Hz, B in u, K in u/√s,
//! Q in u·s, R in u/s. [`crate::units`] converts rad/s-based values to °/√h, °/h, etc.

use crate::allan::AllanDeviation;
use crate::error::{NoiseError, Result};

/// `√(2 ln 2 / π)`, the Allan deviation floor per unit bias instability.
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664_282_523_477_323_4;

/// Settings of [`allan_readout`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReadoutSettings {
    /// Maximum deviation of the local log–log slope from the nominal slope (default 0.1).
    pub slope_tolerance: f64,
    /// Minimum number of points of a slope region (default 3).
    pub min_points: usize,
    /// Minimum equivalent degrees of freedom of a usable point (default 10).
    pub min_edf: f64,
}

impl Default for ReadoutSettings {
    fn default() -> Self {
        Self {
            slope_tolerance: 0.1,
            min_points: 3,
            min_edf: 10.0,
        }
    }
}

impl ReadoutSettings {
    /// Checks that the tolerance is positive, `min_points >= 2` and `min_edf >= 1`.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(NoiseError::InvalidSetting {
                name,
                reason: reason.into(),
            })
        };
        if self.slope_tolerance.is_nan() || self.slope_tolerance <= 0.0 {
            return bad("slope_tolerance", "must be positive");
        }
        if self.min_points < 2 {
            return bad("min_points", "must be at least 2");
        }
        if self.min_edf.is_nan() || self.min_edf < 1.0 {
            return bad("min_edf", "must be at least 1");
        }
        Ok(())
    }
}

/// One read-out coefficient and where on the curve it was read.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficient {
    /// The coefficient, in the unit documented on the [`AllanReadout`] field.
    pub value: f64,
    /// Shortest averaging time used (s).
    pub tau_from_s: f64,
    /// Longest averaging time used (s).
    pub tau_to_s: f64,
    /// Number of Allan points used.
    pub points: usize,
}

/// IEEE Std 952 coefficients; `None` where the curve shows no region of that slope.
/// Input units u (e.g. rad/s), times in s.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanReadout {
    /// Quantisation Q (u·s) (e.g. rad), slope −1.
    pub quantization: Option<Coefficient>,
    /// Angle random walk N (u/√Hz) (e.g. rad/s/√Hz = rad/√s), slope −½.
    pub angle_random_walk: Option<Coefficient>,
    /// Bias instability B (u) (floor / 0.6643), slope 0.
    pub bias_instability: Option<Coefficient>,
    /// Rate random walk K (u/√s) (e.g. rad/s/√s), slope +½.
    pub rate_random_walk: Option<Coefficient>,
    /// Rate ramp R (u/s), slope +1.
    pub rate_ramp: Option<Coefficient>,
}

/// Reads the IEEE Std 952 coefficients off an Allan deviation curve.
pub fn allan_readout(adev: &AllanDeviation, settings: &ReadoutSettings) -> Result<AllanReadout> {
    settings.validate()?;
    let points: Vec<(f64, f64)> = (0..adev.adev.len())
        .filter(|&i| adev.edf[i] >= settings.min_edf && adev.adev[i] > 0.0)
        .map(|i| (adev.tau_s[i].ln(), adev.adev[i].ln()))
        .collect();
    let line = |slope: f64, scale: f64| {
        slope_region(&points, slope, settings).map(|(c, run)| Coefficient {
            value: c.exp() * scale,
            tau_from_s: points[run.0].0.exp(),
            tau_to_s: points[run.1].0.exp(),
            points: run.1 - run.0 + 1,
        })
    };
    Ok(AllanReadout {
        quantization: line(-1.0, 1.0 / 3.0_f64.sqrt()),
        angle_random_walk: line(-0.5, 1.0),
        bias_instability: line(0.0, 1.0 / BIAS_INSTABILITY_FACTOR),
        rate_random_walk: line(0.5, 3.0_f64.sqrt()),
        rate_ramp: line(1.0, 2.0_f64.sqrt()),
    })
}

/// Longest run of points joined by local slopes within tolerance of `slope`; returns the median
/// intercept `ln σ − slope ln T` over the run and the run's first and last index.
fn slope_region(
    points: &[(f64, f64)],
    slope: f64,
    settings: &ReadoutSettings,
) -> Option<(f64, (usize, usize))> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = 0;
    for i in 0..points.len() {
        let joined = i + 1 < points.len() && {
            let (t0, s0) = points[i];
            let (t1, s1) = points[i + 1];
            ((s1 - s0) / (t1 - t0) - slope).abs() <= settings.slope_tolerance
        };
        if !joined {
            if best.is_none_or(|(a, b)| i - start > b - a) {
                best = Some((start, i));
            }
            start = i + 1;
        }
    }
    let (a, b) = best.filter(|(a, b)| b - a + 1 >= settings.min_points)?;
    let mut intercepts: Vec<f64> = points[a..=b].iter().map(|(t, s)| s - slope * t).collect();
    Some((median(&mut intercepts), (a, b)))
}

/// Median of a non-empty slice (sorts it).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ideal curve σ_A² = N²/T + (0.664 B)² + K² T/3 on octaves of 0.01 s.
    fn ideal(n: f64, b: f64, k: f64) -> AllanDeviation {
        let tau_s: Vec<f64> = (0..24).map(|j| 0.01 * 2f64.powi(j)).collect();
        let adev: Vec<f64> = tau_s
            .iter()
            .map(|t| (n * n / t + (BIAS_INSTABILITY_FACTOR * b).powi(2) + k * k * t / 3.0).sqrt())
            .collect();
        AllanDeviation {
            sample_period_s: 0.01,
            cluster_lengths: (0..24).map(|j| 1 << j).collect(),
            ci_low: adev.clone(),
            ci_high: adev.clone(),
            edf: vec![100.0; 24],
            tau_s,
            adev,
        }
    }

    #[test]
    fn reads_white_and_random_walk_lines() {
        let r = allan_readout(&ideal(2e-4, 0.0, 1e-6), &ReadoutSettings::default()).unwrap();
        let n = r.angle_random_walk.unwrap();
        assert!((n.value / 2e-4 - 1.0).abs() < 0.01, "{n:?}");
        let k = r.rate_random_walk.unwrap();
        assert!((k.value / 1e-6 - 1.0).abs() < 0.01, "{k:?}");
        assert!(r.quantization.is_none() && r.rate_ramp.is_none());
    }

    #[test]
    fn reads_a_floor_and_finds_none_on_a_pure_slope() {
        let r = allan_readout(&ideal(2e-4, 1e-4, 1e-7), &ReadoutSettings::default()).unwrap();
        let b = r.bias_instability.unwrap();
        assert!((b.value / 1e-4 - 1.0).abs() < 0.1, "{b:?}");
        let white = allan_readout(&ideal(2e-4, 0.0, 0.0), &ReadoutSettings::default()).unwrap();
        assert!(white.bias_instability.is_none());
    }
}
