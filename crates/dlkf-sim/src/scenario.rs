//! Scenario files (TOML, format in `docs/simulation.md`) and the built-in scenarios.

use crate::gait::GaitSpec;
use crate::magnetic::{MagneticError, MagneticSpec};
use crate::motion::{CompiledMotion, MotionError, Track};
use crate::sensors::{AccelSpec, GyroSpec, MagSpec, SensorError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Errors reading or checking a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML text does not parse into a scenario.
    #[error("{}{message}", .location.map_or(String::new(), |(l, c)| format!("line {l}, column {c}: ")))]
    Parse {
        /// 1-based line and column of the problem; `None` for the whole text (a top-level
        /// field left out, such as `motion`).
        location: Option<(usize, usize)>,
        /// What was expected.
        message: String,
    },
    /// No built-in scenario has this name.
    #[error("unknown built-in scenario `{0}` (see `dlkf sim --list`)")]
    UnknownBuiltin(String),
    /// A motion parameter is invalid.
    #[error("motion: {0}")]
    Motion(#[from] MotionError),
    /// A sensor parameter is invalid.
    #[error(transparent)]
    Sensor(#[from] SensorError),
    /// A magnetic-field parameter is invalid.
    #[error(transparent)]
    Magnetic(#[from] MagneticError),
    /// Another parameter is invalid.
    #[error("{0}")]
    Invalid(String),
}

/// How the sensor moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// An attitude track (roll, pitch, yaw in degrees, ZYX, body → NED), an optional position
    /// track of the rotation centre (m, NED) and a lever arm (m, body axes) from the centre to
    /// the sensor.
    Tracks {
        /// Roll, pitch, yaw, degrees.
        attitude_deg: Track,
        /// North, east, down position, m. Default: at rest.
        #[serde(default)]
        position_m: Track,
        /// Sensor offset from the rotation centre, m, body axes. Default 0.
        #[serde(default)]
        lever_arm_m: [f64; 3],
    },
    /// A foot-mounted pedestrian.
    Gait {
        /// The walk.
        gait: GaitSpec,
    },
}

impl MotionSpec {
    /// Checks and compiles the motion.
    pub fn compile(&self) -> Result<CompiledMotion, MotionError> {
        let compile = |a: &Track, p: &Track, lever: [f64; 3]| {
            Ok(CompiledMotion {
                attitude: a.compile("attitude_deg")?,
                position: p.compile("position_m")?,
                lever_arm: Vector3::from(lever),
            })
        };
        match self {
            Self::Tracks {
                attitude_deg,
                position_m,
                lever_arm_m,
            } => compile(attitude_deg, position_m, *lever_arm_m),
            Self::Gait { gait } => {
                let (a, p) = gait.tracks()?;
                compile(&a, &p, gait.lever_arm_m)
            }
        }
    }
}

/// A complete simulation description: motion, environment, sensors and record length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// What the scenario reproduces. Default empty.
    #[serde(default)]
    pub description: String,
    /// Row rate (gyro and accelerometer), Hz.
    pub sample_rate_hz: f64,
    /// Record length, s: rows = round(duration_s · sample_rate_hz). Give this or `samples`;
    /// with neither, the duration of a segment or gait motion is used.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Record length in rows (t = 0, 1/fs, …).
    #[serde(default)]
    pub samples: Option<u64>,
    /// Gravity magnitude, m/s² (g^n = [0, 0, +g], NED). Default 9.80665.
    #[serde(default = "standard_gravity")]
    pub gravity_m_s2: f64,
    /// Standard deviation of the timestamp error, s (added to the `t` column only, clipped to
    /// ±0.45/fs so time stays increasing). Default: none.
    #[serde(default)]
    pub timestamp_jitter_s: Option<f64>,
    /// The motion.
    pub motion: MotionSpec,
    /// The magnetic environment. Default: 50 µT, 45° dip, no declination, no disturbances.
    #[serde(default)]
    pub magnetic: MagneticSpec,
    /// The gyroscope. Default: perfect.
    #[serde(default)]
    pub gyro: GyroSpec,
    /// The accelerometer. Default: perfect.
    #[serde(default)]
    pub accel: AccelSpec,
    /// The magnetometer. Default: perfect, at the row rate.
    #[serde(default)]
    pub mag: MagSpec,
}

fn standard_gravity() -> f64 {
    dlkf::STANDARD_GRAVITY
}

/// The built-in scenarios: (name, TOML text).
const BUILTINS: [(&str, &str); 8] = [
    (
        "paper-sinusoidal-pitch",
        include_str!("../scenarios/paper-sinusoidal-pitch.toml"),
    ),
    (
        "turntable-static",
        include_str!("../scenarios/turntable-static.toml"),
    ),
    (
        "turntable-dynamic",
        include_str!("../scenarios/turntable-dynamic.toml"),
    ),
    (
        "magnetic-disturbance",
        include_str!("../scenarios/magnetic-disturbance.toml"),
    ),
    (
        "self-balancing-vehicle",
        include_str!("../scenarios/self-balancing-vehicle.toml"),
    ),
    (
        "pedestrian-walk",
        include_str!("../scenarios/pedestrian-walk.toml"),
    ),
    (
        "pedestrian-stairs",
        include_str!("../scenarios/pedestrian-stairs.toml"),
    ),
    ("static", include_str!("../scenarios/static.toml")),
];

/// The names of the built-in scenarios.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|(n, _)| *n)
}

/// The TOML text of a built-in scenario (to copy and edit).
pub fn builtin_toml(name: &str) -> Option<&'static str> {
    BUILTINS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

impl Scenario {
    /// Parses and validates a scenario from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let scenario: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            location: e
                .span()
                // a top-level field left out: an empty span at the start (or the whole text)
                .filter(|s| !(s.start == 0 && (s.end == 0 || s.end >= text.len())))
                .map(|s| line_column(text, s.start)),
            message: e.message().trim().to_owned(),
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// A built-in scenario by name (see [`builtin_names`]).
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let text =
            builtin_toml(name).ok_or_else(|| ScenarioError::UnknownBuiltin(name.to_owned()))?;
        Self::from_toml_str(text)
    }

    /// The same scenario with perfect sensors: no noise, biases, scale factors, misalignment,
    /// hard/soft iron, quantisation, saturation or timestamp jitter. The motion, the field and its
    /// disturbances and the sensor rates are kept.
    pub fn noise_free(&self) -> Self {
        let mag = MagSpec {
            enabled: self.mag.enabled,
            rate_hz: self.mag.rate_hz,
            ..MagSpec::default()
        };
        Self {
            timestamp_jitter_s: None,
            gyro: GyroSpec::default(),
            accel: AccelSpec {
                rate_hz: self.accel.rate_hz,
                ..AccelSpec::default()
            },
            mag,
            ..self.clone()
        }
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.checked_motion().map(|_| ())
    }

    /// Checks every parameter and returns the compiled motion.
    pub(crate) fn checked_motion(&self) -> Result<CompiledMotion, ScenarioError> {
        let fs = self.sample_rate_hz;
        if !(fs.is_finite() && fs > 0.0) {
            return Err(ScenarioError::Invalid(
                "`sample_rate_hz` must be finite and > 0".into(),
            ));
        }
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 >= 0.0) {
            return Err(ScenarioError::Invalid(
                "`gravity_m_s2` must be finite and ≥ 0".into(),
            ));
        }
        if let Some(j) = self.timestamp_jitter_s {
            if !(j.is_finite() && j >= 0.0) {
                return Err(ScenarioError::Invalid(
                    "`timestamp_jitter_s` must be finite and ≥ 0".into(),
                ));
            }
        }
        let motion = self.motion.compile()?;
        self.rows_for(&motion)?;
        self.mag_decimation()?;
        self.magnetic.validate()?;
        self.gyro.model(fs)?;
        self.accel.model(fs / self.accel_decimation()? as f64)?;
        self.mag.model(self.mag.rate_hz.unwrap_or(fs))?;
        Ok(motion)
    }

    /// The number of rows of the record.
    pub fn rows(&self) -> Result<usize, ScenarioError> {
        self.rows_for(&self.motion.compile()?)
    }

    pub(crate) fn rows_for(&self, motion: &CompiledMotion) -> Result<usize, ScenarioError> {
        let from_duration = |d: f64| -> Result<usize, ScenarioError> {
            let n = (d * self.sample_rate_hz).round();
            if d.is_finite() && d > 0.0 && (1.0..1e12).contains(&n) {
                Ok(n as usize)
            } else {
                Err(ScenarioError::Invalid(format!(
                    "duration {d} s gives no rows (or too many)"
                )))
            }
        };
        match (self.duration_s, self.samples) {
            (Some(_), Some(_)) => Err(ScenarioError::Invalid(
                "give `duration_s` or `samples`, not both".into(),
            )),
            (Some(d), None) => from_duration(d),
            (None, Some(0)) => Err(ScenarioError::Invalid("`samples` must be ≥ 1".into())),
            (None, Some(n)) => {
                usize::try_from(n).map_err(|_| ScenarioError::Invalid("`samples` too large".into()))
            }
            (None, None) => match motion.attitude.duration().max(motion.position.duration()) {
                d if d > 0.0 => from_duration(d),
                _ => Err(ScenarioError::Invalid(
                    "give `duration_s` or `samples` for analytic motion".into(),
                )),
            },
        }
    }

    /// Rows per magnetometer reading (1 = every row).
    pub fn mag_decimation(&self) -> Result<usize, ScenarioError> {
        self.decimation("mag", self.mag.rate_hz)
    }

    /// Rows per accelerometer reading (1 when the accelerometer runs at the scenario rate).
    pub fn accel_decimation(&self) -> Result<usize, ScenarioError> {
        self.decimation("accel", self.accel.rate_hz)
    }

    /// Rows per reading of a sensor sampled at `rate` Hz (an integer divisor of the row rate).
    fn decimation(&self, sensor: &str, rate: Option<f64>) -> Result<usize, ScenarioError> {
        let Some(rate) = rate else {
            return Ok(1);
        };
        let ratio = self.sample_rate_hz / rate;
        let d = ratio.round();
        if rate.is_finite() && rate > 0.0 && d >= 1.0 && (ratio - d).abs() < 1e-9 * ratio {
            Ok(d as usize)
        } else {
            Err(ScenarioError::Invalid(format!(
                "{sensor} `rate_hz` = {rate} must divide `sample_rate_hz` = {} (an integer ratio)",
                self.sample_rate_hz
            )))
        }
    }
}

/// 1-based line and column of byte offset `at` in `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.chars().count(), |i| before[i + 1..].chars().count())
        + 1;
    (line, column)
}
