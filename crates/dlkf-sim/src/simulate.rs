//! Inverse strapdown: exact sensor readings from the motion, then the sensor errors; the CSV
//! writer.

use crate::error_models::ErrorGenerator;
use crate::magnetic::MagneticSpec;
use crate::motion::CompiledMotion;
use crate::scenario::{Scenario, ScenarioError};
use crate::sensors::SensorModel;
use dlkf::Quaternion;
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::io::{self, Write};

/// The CSV header written by [`write_csv`].
pub const CSV_HEADER: &str = "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg";

/// ChaCha8 streams: gyro axes 0–2, accelerometer 3–5, magnetometer 6–8, timestamp jitter 9.
const GYRO_STREAM: u64 = 0;
const ACCEL_STREAM: u64 = 3;
const MAG_STREAM: u64 = 6;
const JITTER_STREAM: u64 = 9;

/// One row of simulated data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Timestamp, s: the instant at which every reading of the row and the truth were taken
    /// (k/fs plus any timestamp jitter).
    pub t: f64,
    /// Gyro reading, rad/s, body axes: the mean rate over the interval since the previous row,
    /// `vee(log(C_{k−1}ᵀ C_k))/ts` (plus errors).
    pub gyro: [f64; 3],
    /// Accelerometer reading (specific force `C_nᵇ(a − g)`), m/s², body axes (+g on the up axis at
    /// rest); `None` on rows between the readings of a slower accelerometer.
    pub accel: Option<[f64; 3]>,
    /// Magnetometer reading, µT, body axes; `None` on rows without a reading.
    pub mag: Option<[f64; 3]>,
    /// True orientation body → NED at the instant `t` (Hamilton, w first, w ≥ 0).
    pub truth: Quaternion<f64>,
}

impl Sample {
    /// The true ZYX Euler angles `[roll, pitch, yaw]`, degrees.
    pub fn truth_euler_deg(&self) -> [f64; 3] {
        self.truth.to_euler().to_degrees()
    }
}

/// The part of a simulated row that [`NonFiniteSample`] names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SamplePart {
    /// [`Sample::t`].
    Timestamp,
    /// [`Sample::gyro`].
    Gyro,
    /// [`Sample::accel`].
    Accelerometer,
    /// [`Sample::mag`].
    Magnetometer,
    /// [`Sample::truth`].
    Truth,
}

impl std::fmt::Display for SamplePart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Timestamp => "timestamp",
            Self::Gyro => "gyro reading",
            Self::Accelerometer => "accelerometer reading",
            Self::Magnetometer => "magnetometer reading",
            Self::Truth => "true orientation",
        })
    }
}

/// A simulated row with a NaN or infinite value: the scenario asks for more than `f64` holds
/// (a motion's amplitudes or rates far beyond what any sensor can see). A [`Simulation`] ends
/// after yielding it.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the {part} of row {} (t = {t} s) is not finite", .index + 1)]
pub struct NonFiniteSample {
    /// 0-based index of the row (the iterator's position; the message counts rows from 1).
    pub index: usize,
    /// The row's timestamp, s (itself possibly not finite).
    pub t: f64,
    /// The first part of the row, in [`Sample`]'s order, that is not finite.
    pub part: SamplePart,
}

impl Sample {
    /// `Err` naming the first part of this row that is NaN or infinite (`index`: its row).
    fn checked(self, index: usize) -> Result<Self, NonFiniteSample> {
        let q = &self.truth;
        let parts: [(&[f64], SamplePart); 5] = [
            (&[self.t], SamplePart::Timestamp),
            (&self.gyro, SamplePart::Gyro),
            (
                self.accel.as_ref().map_or(&[], |a| a),
                SamplePart::Accelerometer,
            ),
            (
                self.mag.as_ref().map_or(&[], |m| m),
                SamplePart::Magnetometer,
            ),
            (&[q.w, q.x, q.y, q.z], SamplePart::Truth),
        ];
        match parts.iter().find(|(v, _)| !v.iter().all(|x| x.is_finite())) {
            Some((_, part)) => Err(NonFiniteSample {
                index,
                t: self.t,
                part: *part,
            }),
            None => Ok(self),
        }
    }
}

/// A running simulation: an iterator over the rows of a scenario, each checked to be finite
/// ([`NonFiniteSample`] otherwise, after which the iterator ends).
#[derive(Debug, Clone)]
pub struct Simulation {
    motion: CompiledMotion,
    magnetic: MagneticSpec,
    gravity: Vector3<f64>,
    ts: f64,
    rows: usize,
    index: usize,
    /// Attitude and time of the previous row's sampling instant.
    previous: (UnitQuaternion<f64>, f64),
    gyro: (SensorModel, [ErrorGenerator; 3]),
    accel: (SensorModel, [ErrorGenerator; 3], usize),
    mag: Option<(SensorModel, [ErrorGenerator; 3], usize)>,
    jitter: Option<(f64, ChaCha8Rng)>,
}

impl Scenario {
    /// Starts simulating this scenario with random seed `seed` (same seed ⇒ same numbers).
    pub fn simulate(&self, seed: u64) -> Result<Simulation, ScenarioError> {
        let motion = self.checked_motion()?;
        let rows = self.rows_for(&motion)?;
        let fs = self.sample_rate_hz;
        let model = |m: SensorModel, stream| {
            let g = m.generators(seed, stream);
            (m, g)
        };
        let mag = if self.mag.enabled {
            let d = self.mag_decimation()?;
            let (m, g) = model(self.mag.model(fs / d as f64)?, MAG_STREAM);
            Some((m, g, d))
        } else {
            None
        };
        let jitter = self.timestamp_jitter_s.filter(|j| *j > 0.0).map(|j| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(JITTER_STREAM);
            (j, rng)
        });
        Ok(Simulation {
            previous: (motion.attitude(-1.0 / fs), -1.0 / fs),
            motion,
            magnetic: self.magnetic.clone(),
            gravity: Vector3::new(0.0, 0.0, self.gravity_m_s2),
            ts: 1.0 / fs,
            rows,
            index: 0,
            gyro: model(self.gyro.model(fs)?, GYRO_STREAM),
            accel: {
                let d = self.accel_decimation()?;
                let (m, g) = model(self.accel.model(fs / d as f64)?, ACCEL_STREAM);
                (m, g, d)
            },
            mag,
            jitter,
        })
    }
}

impl Simulation {
    /// The number of rows in the whole record.
    pub fn total_rows(&self) -> usize {
        self.rows
    }

    /// The sample interval ts = 1/fs, s.
    pub fn sample_interval(&self) -> f64 {
        self.ts
    }

    fn row(&mut self, k: usize) -> Sample {
        // With timestamp jitter every sensor samples at the jittered instant t_k = k·ts + e_k,
        // and the truth is taken there too.
        let jitter = self.jitter.as_mut().map_or(0.0, |(sigma, rng)| {
            let e: f64 = rng.sample(StandardNormal);
            (*sigma * e).clamp(-0.45 * self.ts, 0.45 * self.ts)
        });
        let t = k as f64 * self.ts + jitter;
        let kin = self.motion.kinematics(t);
        let q = kin.attitude;
        // Interval rate: the rotation from the previous sampling instant's attitude to this one,
        // over the actual interval.
        let (q_prev, t_prev) = self.previous;
        let rate = (q_prev.inverse() * q).scaled_axis() / (t - t_prev);
        self.previous = (q, t);
        let specific_force = q.inverse() * (kin.acceleration - self.gravity);
        let gyro = self.gyro.0.measure(&rate, &mut self.gyro.1);
        let (model, generators, d) = &mut self.accel;
        let accel = (k % *d == 0).then(|| model.measure(&specific_force, generators));
        let magnetic = &self.magnetic;
        let mag = self
            .mag
            .as_mut()
            .and_then(|(m, g, d)| (k % *d == 0).then(|| m.measure(&magnetic.body_field(t, &q), g)));
        let truth = Quaternion::new(q.w, q.i, q.j, q.k).canonical();
        Sample {
            t,
            gyro,
            accel,
            mag,
            truth,
        }
    }
}

impl Iterator for Simulation {
    type Item = Result<Sample, NonFiniteSample>;

    fn next(&mut self) -> Option<Self::Item> {
        (self.index < self.rows).then(|| {
            let k = self.index;
            let s = self.row(k).checked(k);
            // a non-finite row ends the record: the motion after it is no more finite
            self.index = if s.is_ok() { k + 1 } else { self.rows };
            s
        })
    }

    /// At most the rows left ([`Simulation::total_rows`] in all); at least one while any are
    /// left, since a non-finite row ends the record.
    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.rows - self.index;
        (left.min(1), Some(left))
    }
}

/// Writes the CSV header line ([`CSV_HEADER`]).
pub fn write_csv_header<W: Write + ?Sized>(out: &mut W) -> io::Result<()> {
    writeln!(out, "{CSV_HEADER}")
}

/// Writes one CSV row: numbers in Rust's shortest round-trip form, empty accelerometer or
/// magnetometer fields on rows without a reading of that sensor.
pub fn write_csv_row<W: Write + ?Sized>(out: &mut W, s: &Sample) -> io::Result<()> {
    let mut line = String::with_capacity(320);
    let mut push = |v: Option<f64>| {
        if let Some(v) = v {
            line.push_str(&v.to_string());
        }
        line.push(',');
    };
    push(Some(s.t));
    s.gyro.iter().for_each(|v| push(Some(*v)));
    (0..3).for_each(|i| push(s.accel.map(|a| a[i])));
    (0..3).for_each(|i| push(s.mag.map(|m| m[i])));
    let q = s.truth;
    [q.w, q.x, q.y, q.z]
        .iter()
        .chain(&s.truth_euler_deg())
        .for_each(|v| push(Some(*v)));
    line.pop();
    writeln!(out, "{line}")
}

/// Writes a header and every sample of a [`Simulation`] as CSV. A [`NonFiniteSample`] stops it
/// with an error of kind `Other` that carries it (`io::Error::get_ref`).
pub fn write_csv<W: Write + ?Sized, I: IntoIterator<Item = Result<Sample, NonFiniteSample>>>(
    out: &mut W,
    samples: I,
) -> io::Result<()> {
    write_csv_header(out)?;
    samples
        .into_iter()
        .try_for_each(|s| write_csv_row(out, &s.map_err(io::Error::other)?))
}
