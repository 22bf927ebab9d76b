//! Automatic detection of static segments (the sensor held still).
//!
//! Statistic: the per-axis sample standard deviation of the gyroscope, of the accelerometer and
//! (optionally) of the magnetometer over a sliding window of [`StaticDetector::window_s`]
//! seconds. A window is static when every axis of every sensor is at or below its threshold;
//! a sample is static when a static window covers it. Each maximal run of static samples loses
//! half a window at both ends (a window may straddle the slow start of a motion), and what is
//! left is a segment if it lasts at least [`StaticDetector::min_duration_s`]; so a pose must be
//! held for about `window_s + min_duration_s` (1.5 s with the defaults).
//!
//! A constant rotation about the vertical axis is invisible to the gyro and accelerometer
//! statistics; enable the magnetometer threshold to reject it.

use crate::{CalibError, ImuSample, Sensor};
use dlkf::Vec3;

/// Settings of the static-segment detector (all thresholds in physical units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticDetector {
    /// Length of the sliding window, s. Default 0.5.
    pub window_s: f64,
    /// Largest per-axis gyro standard deviation over a window, rad/s. Default 0.02 (≈ 1.15 °/s).
    pub gyro_std_max: f64,
    /// Largest per-axis accelerometer standard deviation over a window, m/s². Default 0.1.
    pub accel_std_max: f64,
    /// Largest per-axis magnetometer standard deviation over a window, field units;
    /// `None` (default): the magnetometer is not used by the detector.
    pub mag_std_max: Option<f64>,
    /// Shortest segment kept (after the half-window trimming at both ends), s. Default 1.0.
    pub min_duration_s: f64,
}

impl Default for StaticDetector {
    fn default() -> Self {
        Self {
            window_s: 0.5,
            gyro_std_max: 0.02,
            accel_std_max: 0.1,
            mag_std_max: None,
            min_duration_s: 1.0,
        }
    }
}

/// A static segment: samples `start..end` (0-based, end exclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// First sample of the segment.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
}

impl Segment {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// `true` when the segment holds no sample.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }

    /// Mean of `f(sample)` over the segment.
    pub fn mean(&self, samples: &[ImuSample], f: impl Fn(&ImuSample) -> Vec3<f64>) -> Vec3<f64> {
        let v: Vec<Vec3<f64>> = samples[self.start..self.end].iter().map(f).collect();
        crate::quality::mean(&v)
    }
}

impl StaticDetector {
    /// Checks that every setting is finite and positive.
    pub fn validate(&self) -> Result<(), CalibError> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !(pos(self.window_s) && pos(self.min_duration_s)) {
            return Err(CalibError::InvalidSettings(
                "detector durations must be positive",
            ));
        }
        if !(pos(self.gyro_std_max) && pos(self.accel_std_max) && self.mag_std_max.is_none_or(pos))
        {
            return Err(CalibError::InvalidSettings(
                "detector thresholds must be positive",
            ));
        }
        Ok(())
    }

    /// The statistic and thresholds in words, for messages (the numbers in `{:?}` form, which
    /// writes 1e308 as `1e308`, not as 309 digits).
    pub fn describe(&self) -> String {
        let mag = self
            .mag_std_max
            .map_or(String::new(), |m| format!(", magnetometer ≤ {m:?}"));
        format!(
            "per-axis standard deviation over {:?} s windows: gyro ≤ {:?} rad/s, accelerometer ≤ {:?} m/s²{mag}",
            self.window_s, self.gyro_std_max, self.accel_std_max
        )
    }

    /// The fewest samples a window may hold: over fewer, a smooth motion sampled fast has a
    /// small standard deviation and looks still (a turntable's 0.05 s windows at 100 Hz made
    /// its whole recording one static segment).
    pub const MIN_WINDOW_SAMPLES: usize = 10;

    /// The window length in samples at the recording's median sampling interval, or
    /// [`CalibError::WindowTooShort`] below [`Self::MIN_WINDOW_SAMPLES`].
    pub(crate) fn window_len(&self, samples: &[ImuSample]) -> Result<usize, CalibError> {
        let interval_s = median_dt(samples);
        let len = (self.window_s / interval_s).round();
        if len < Self::MIN_WINDOW_SAMPLES as f64 {
            return Err(CalibError::WindowTooShort {
                window_s: self.window_s,
                samples: len as usize,
                interval_s,
                needed: Self::MIN_WINDOW_SAMPLES,
            });
        }
        Ok(len as usize)
    }

    /// Finds the static segments of a recording. `sensor` words the error when there is none.
    pub fn segments(
        &self,
        samples: &[ImuSample],
        sensor: Sensor,
    ) -> Result<Vec<Segment>, CalibError> {
        self.validate()?;
        check_timestamps(samples)?;
        let none = || CalibError::NoStaticSegment {
            sensor,
            min_duration_s: self.min_duration_s,
            detector: self.describe(),
        };
        if samples.len() < Self::MIN_WINDOW_SAMPLES {
            return Err(none()); // shorter than any window
        }
        let w = self.window_len(samples)?;
        let min_len = ((self.min_duration_s / median_dt(samples)).round() as usize).max(1);
        let still = self.still_rows(samples, w);
        let guard = w / 2;
        let segs: Vec<Segment> = runs(&still)
            .into_iter()
            .map(|s| Segment {
                start: s.start + guard,
                end: s.end.saturating_sub(guard),
            })
            .filter(|s| !s.is_empty() && s.len() >= min_len)
            .collect();
        if segs.is_empty() {
            return Err(none());
        }
        Ok(segs)
    }

    /// Whether each row is static: covered by a window of `w` rows in which every axis of every
    /// sensor is at or below its threshold.
    fn still_rows(&self, samples: &[ImuSample], w: usize) -> Vec<bool> {
        let mut still = vec![false; samples.len()];
        if samples.len() >= w {
            let g = WindowStd::new(samples.iter().map(|s| s.gyro), w);
            let a = WindowStd::new(samples.iter().map(|s| s.accel), w);
            let m = self
                .mag_std_max
                .map(|lim| (lim, WindowStd::new(forward_filled_mag(samples), w)));
            for i in 0..=samples.len() - w {
                let ok = g.max_std(i) <= self.gyro_std_max
                    && a.max_std(i) <= self.accel_std_max
                    && m.as_ref().is_none_or(|(lim, ms)| ms.max_std(i) <= *lim);
                if ok {
                    still[i..i + w].iter_mut().for_each(|s| *s = true);
                }
            }
        }
        still
    }

    /// The rows that break a static run on their own: not static, while the rows just before
    /// and just after them are (the window ending before the row and the one starting after it
    /// are still, every window holding it is not). The sensor cannot move and come back within
    /// one sample, so such a row is a glitch; [`Self::segments`] leaves it out with the half
    /// window on each side, which cuts its segment in two (or drops it, when both parts are
    /// shorter than [`Self::min_duration_s`]). Each is named by the reading that departs most
    /// from the mean of its two neighbours, relative to the sensor's threshold. Empty for a
    /// recording shorter than [`Self::MIN_WINDOW_SAMPLES`]; the errors are those of
    /// [`Self::segments`].
    pub fn spikes(&self, samples: &[ImuSample]) -> Result<Vec<Spike>, CalibError> {
        self.validate()?;
        check_timestamps(samples)?;
        if samples.len() < Self::MIN_WINDOW_SAMPLES {
            return Ok(Vec::new());
        }
        let still = self.still_rows(samples, self.window_len(samples)?);
        Ok((1..samples.len().saturating_sub(1))
            .filter(|&i| !still[i] && still[i - 1] && still[i + 1])
            .filter_map(|i| self.spike(samples, i))
            .collect())
    }

    /// Row `i` as a [`Spike`]: its reading farthest from the mean of rows `i − 1` and `i + 1`,
    /// in units of the sensor's threshold.
    fn spike(&self, samples: &[ImuSample], i: usize) -> Option<Spike> {
        let (before, row, after) = (&samples[i - 1], &samples[i], &samples[i + 1]);
        let mag = match (before.mag, row.mag, after.mag, self.mag_std_max) {
            (Some(b), Some(r), Some(a), Some(lim)) => Some((Sensor::Mag, b, r, a, lim)),
            _ => None,
        };
        let readings = [
            (
                Sensor::Gyro,
                before.gyro,
                row.gyro,
                after.gyro,
                self.gyro_std_max,
            ),
            (
                Sensor::Accel,
                before.accel,
                row.accel,
                after.accel,
                self.accel_std_max,
            ),
        ];
        readings
            .into_iter()
            .chain(mag)
            .flat_map(|(sensor, b, r, a, lim)| {
                (0..3).map(move |axis| {
                    let departure = (r[axis] - (b[axis] + a[axis]) / 2.0).abs() / lim;
                    (departure, sensor, axis, r[axis])
                })
            })
            .max_by(|x, y| x.0.total_cmp(&y.0))
            .map(|(_, sensor, axis, value)| Spike {
                index: i,
                sensor,
                axis,
                value,
            })
    }
}

/// A row that breaks a static run on its own (see [`StaticDetector::spikes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spike {
    /// 0-based index of the row in the samples.
    pub index: usize,
    /// The sensor of the reading that departs most from the rows either side.
    pub sensor: Sensor,
    /// Its axis (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// The reading, raw units (rad/s, m/s², field units).
    pub value: f64,
}

/// Maximal runs of `true`.
fn runs(flags: &[bool]) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &f) in flags.iter().chain([false].iter()).enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push(Segment { start: s, end: i });
                start = None;
            }
            _ => {}
        }
    }
    out
}

fn check_timestamps(samples: &[ImuSample]) -> Result<(), CalibError> {
    for (i, s) in samples.iter().enumerate() {
        let bad = !s.t.is_finite() || (i > 0 && !(s.t > samples[i - 1].t));
        if bad {
            return Err(CalibError::BadTimestamps { index: i });
        }
    }
    Ok(())
}

/// Median sampling interval, s (1 s for fewer than two samples).
fn median_dt(samples: &[ImuSample]) -> f64 {
    let mut d: Vec<f64> = samples.windows(2).map(|w| w[1].t - w[0].t).collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// The magnetometer value of every row, rows without a reading repeating the last reading
/// (leading rows take the first reading), so a slower magnetometer adds no false variation.
fn forward_filled_mag(samples: &[ImuSample]) -> impl Iterator<Item = Vec3<f64>> + '_ {
    let first = samples.iter().find_map(|s| s.mag).unwrap_or([0.0; 3]);
    samples.iter().scan(first, |last, s| {
        *last = s.mag.unwrap_or(*last);
        Some(*last)
    })
}

/// Per-axis sums and sums of squares (after subtracting the first sample, to limit
/// cancellation) of one stretch of rows.
type Sums = [f64; 6];

/// Standard deviations of every `w`-row window in O(1) each, from running sums that restart at
/// every block of `w` rows: within each block, sums from its first row (`prefix`) and to its last
/// row (`suffix`). A window is one block's `prefix` or one block's `suffix` plus the next block's
/// `prefix`, so its sums contain its own rows only: a wild sample (a glitch of 1e10 or 1e300)
/// affects only the windows that contain it, and no cancellation builds up along the record.
struct WindowStd {
    w: usize,
    prefix: Vec<Sums>,
    suffix: Vec<Sums>,
}

impl WindowStd {
    fn new(values: impl Iterator<Item = Vec3<f64>>, w: usize) -> Self {
        let mut values = values.peekable();
        let origin = values.peek().copied().unwrap_or([0.0; 3]);
        let terms: Vec<Sums> = values
            .map(|v| {
                let d: [f64; 3] = core::array::from_fn(|k| v[k] - origin[k]);
                [d[0], d[1], d[2], d[0] * d[0], d[1] * d[1], d[2] * d[2]]
            })
            .collect();
        let add = |a: &Sums, b: &Sums| -> Sums { core::array::from_fn(|k| a[k] + b[k]) };
        let mut prefix = terms.clone();
        for j in 1..terms.len() {
            if j % w != 0 {
                prefix[j] = add(&prefix[j - 1], &terms[j]);
            }
        }
        let mut suffix = terms.clone();
        for j in (0..terms.len().saturating_sub(1)).rev() {
            if (j + 1) % w != 0 {
                suffix[j] = add(&suffix[j + 1], &terms[j]);
            }
        }
        Self { w, prefix, suffix }
    }

    /// The largest per-axis sample standard deviation of rows `i..i + w`; one that is not a
    /// number (from an overflow) counts as infinite, never as still.
    fn max_std(&self, i: usize) -> f64 {
        let last = i + self.w - 1;
        let sums = if i % self.w == 0 {
            self.prefix[last]
        } else {
            core::array::from_fn(|k| self.suffix[i][k] + self.prefix[last][k])
        };
        let n = self.w as f64;
        (0..3)
            .map(|k| {
                let var = (sums[k + 3] - sums[k] * sums[k] / n) / (n - 1.0);
                if var.is_nan() {
                    f64::INFINITY
                } else {
                    var.max(0.0).sqrt()
                }
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The detector's description, printed by `dlkf calib`, keeps huge values short (a window
    /// of 1e308 s was written with 309 digits).
    #[test]
    fn the_description_writes_every_number_briefly() {
        assert_eq!(
            StaticDetector::default().describe(),
            "per-axis standard deviation over 0.5 s windows: gyro ≤ 0.02 rad/s, accelerometer ≤ 0.1 m/s²"
        );
        let huge = StaticDetector {
            window_s: 1e308,
            mag_std_max: Some(1e300),
            ..StaticDetector::default()
        };
        let text = huge.describe();
        assert!(
            text.contains("over 1e308 s") && text.ends_with("magnetometer ≤ 1e300"),
            "{text}"
        );
    }

    /// 3 s still, 2 s at a constant 0.5 rad/s about the vertical (invisible to the gyro and
    /// accelerometer statistics), 3 s still; magnetometer on even rows only, noise-free.
    fn record() -> Vec<ImuSample> {
        (0..800)
            .map(|k| {
                let t = k as f64 / 100.0;
                let turning = (300..500).contains(&k);
                let angle = 0.5 * (t - 3.0).clamp(0.0, 2.0);
                ImuSample {
                    t,
                    gyro: [0.0, 0.0, if turning { 0.5 } else { 0.0 }],
                    accel: [0.0, 0.0, -9.8],
                    mag: (k % 2 == 0).then(|| [30.0 * angle.cos(), 30.0 * angle.sin(), 40.0]),
                }
            })
            .collect()
    }

    /// Without the magnetometer statistic the constant turn is taken as static (documented);
    /// with it, two segments inside the still parts remain, trimmed by half a window (25 rows)
    /// and never reaching into the turn.
    #[test]
    fn magnetometer_statistic_rejects_a_constant_turn() {
        let samples = record();
        let plain = StaticDetector::default()
            .segments(&samples, Sensor::Gyro)
            .unwrap();
        assert_eq!(
            plain,
            vec![Segment {
                start: 25,
                end: 775
            }]
        );
        let with_mag = StaticDetector {
            mag_std_max: Some(0.5),
            ..StaticDetector::default()
        };
        let segs = with_mag.segments(&samples, Sensor::Gyro).unwrap();
        assert_eq!(segs.len(), 2, "{segs:?}");
        assert!(
            segs[0].start == 25 && segs[0].end <= 300 && segs[0].end > 250,
            "{segs:?}"
        );
        assert!(
            segs[1].start >= 500 && segs[1].start < 550 && segs[1].end == 775,
            "{segs:?}"
        );
    }

    /// A smooth roll (a sine of 20° at 0.5 Hz) is motion with the default 0.5 s windows, but
    /// over 0.05 s windows (5 rows) it would look still: such a window is refused.
    #[test]
    fn a_window_of_too_few_samples_is_refused() {
        let samples: Vec<ImuSample> = (0..800)
            .map(|k| {
                let t = k as f64 / 100.0;
                let w = core::f64::consts::PI; // rad/s
                let roll = 20f64.to_radians() * (w * t).sin();
                let rate = 20f64.to_radians() * w * (w * t).cos();
                ImuSample {
                    t,
                    gyro: [rate, 0.0, 0.0],
                    accel: [0.0, 9.8 * roll.sin(), -9.8 * roll.cos()],
                    mag: None,
                }
            })
            .collect();
        let detector = |window_s| StaticDetector {
            window_s,
            ..StaticDetector::default()
        };
        assert!(matches!(
            detector(0.5).segments(&samples, Sensor::Gyro),
            Err(CalibError::NoStaticSegment { .. })
        ));
        let err = detector(0.05).segments(&samples, Sensor::Gyro).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the static detector's window of 0.05 s holds 5 samples at this recording's rate of \
             100.0 Hz, expected at least 10 (a longer window)"
        );
        assert!(detector(0.1).segments(&samples, Sensor::Gyro).is_err());
        // a recording shorter than any window has no static segment (not a window error)
        assert!(matches!(
            detector(0.5).segments(&samples[..5], Sensor::Gyro),
            Err(CalibError::NoStaticSegment { .. })
        ));
    }

    /// A single glitch (1e300 or 1e10 on one row) removes only the windows that contain it from
    /// the static segments: the rest of the record is unaffected.
    #[test]
    fn a_wild_sample_affects_only_its_own_windows() {
        let clean = StaticDetector::default()
            .segments(&record(), Sensor::Gyro)
            .unwrap();
        for (glitch, on_gyro) in [(1e300, true), (1e10, false)] {
            let mut samples = record();
            if on_gyro {
                samples[100].gyro[0] = glitch;
            } else {
                samples[100].accel[1] = glitch;
            }
            let segs = StaticDetector::default()
                .segments(&samples, Sensor::Gyro)
                .unwrap();
            // the 50-row windows containing row 100 are gone and the guard trims 25 rows more;
            // the part before the glitch is shorter than the minimum duration
            let expected = vec![Segment {
                start: 126,
                end: 775,
            }];
            assert_eq!(segs, expected, "glitch {glitch:e}");
            assert_ne!(segs, clean);
        }
    }

    /// The glitch rows of `a_wild_sample_affects_only_its_own_windows` are spikes named by
    /// their reading; the clean record (a constant turn between still parts) has none, and
    /// neither has a move: its edges are not single rows.
    #[test]
    fn a_single_wild_row_is_a_spike() {
        assert_eq!(StaticDetector::default().spikes(&record()), Ok(vec![]));
        let with_mag = StaticDetector {
            mag_std_max: Some(0.5),
            ..StaticDetector::default()
        };
        assert_eq!(with_mag.spikes(&record()), Ok(vec![]));
        let mut samples = record();
        samples[100].gyro[0] = 1e6;
        samples[600].accel[1] = 1e10;
        let expected = |index, sensor, axis, value| Spike {
            index,
            sensor,
            axis,
            value,
        };
        assert_eq!(
            StaticDetector::default().spikes(&samples),
            Ok(vec![
                expected(100, Sensor::Gyro, 0, 1e6),
                expected(600, Sensor::Accel, 1, 1e10)
            ])
        );
        // two wild rows side by side are not a single-row spike
        samples[101].gyro[0] = 1e6;
        let spikes = StaticDetector::default().spikes(&samples).unwrap();
        assert_eq!(spikes.len(), 1, "{spikes:?}");
    }

    /// Timestamps that do not increase are a typed error naming the row.
    #[test]
    fn bad_timestamps_are_reported() {
        let mut samples = record();
        samples[10].t = samples[9].t;
        let err = StaticDetector::default().segments(&samples, Sensor::Gyro);
        assert_eq!(err, Err(CalibError::BadTimestamps { index: 10 }));
    }
}
