//! Sensor models: scale factor, misalignment, hard/soft iron, per-axis stochastic errors,
//! quantisation and saturation, with parameters in datasheet units (see `docs/simulation.md`).

use crate::error_models::{ErrorGenerator, ErrorModel, ErrorModelError, ErrorTerm, Table1Model};
use dlkf::STANDARD_GRAVITY;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Errors in a sensor description.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorError {
    /// An error term is invalid.
    #[error("{sensor} axis {axis}: {source}")]
    Term {
        /// "gyro", "accel" or "mag".
        sensor: &'static str,
        /// 0, 1 or 2.
        axis: usize,
        /// The problem.
        source: ErrorModelError,
    },
    /// Another parameter is invalid.
    #[error("{sensor}: {message}")]
    Invalid {
        /// "gyro", "accel" or "mag".
        sensor: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// One error term as written in a scenario file: per-sample values (as [`ErrorTerm`]) or
/// datasheet units, converted at the sensor's sample rate fs. Units "signal" = rad/s (gyro),
/// m/s² (accelerometer), µT (magnetometer).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TermSpec {
    /// White noise, per-sample standard deviation (signal unit).
    White {
        /// σ per sample, signal unit.
        sigma: f64,
    },
    /// White noise from a density in signal unit/√Hz: σ = density·√fs.
    WhiteDensity {
        /// Density, signal unit/√Hz.
        density: f64,
    },
    /// Gyro white noise from an angle random walk in °/√h: σ = ARW·(π/180)/60·√fs rad/s.
    ArwDegPerSqrtH {
        /// ARW, °/√h.
        value: f64,
    },
    /// Accelerometer white noise from a density in µg/√Hz: σ = value·10⁻⁶·g₀·√fs m/s².
    DensityUgPerSqrtHz {
        /// Density, µg/√Hz.
        value: f64,
    },
    /// AR(1) with coefficient φ and innovation variance per sample (signal unit²).
    Ar1 {
        /// φ ∈ (−1, 1).
        phi: f64,
        /// σ_e², signal unit².
        innovation_variance: f64,
    },
    /// Gauss–Markov: φ = exp(−1/(T_c fs)), σ_e² = σ²(1 − φ²).
    GaussMarkov {
        /// Correlation time T_c, s.
        correlation_time_s: f64,
        /// Stationary standard deviation, signal unit.
        sigma: f64,
    },
    /// Random walk with per-sample step γ (signal unit).
    RandomWalk {
        /// γ, signal unit.
        gamma: f64,
    },
    /// Random walk from its coefficient K in signal unit/√s: γ = K/√fs.
    RandomWalkDensity {
        /// K, signal unit/√s.
        value: f64,
    },
    /// Gyro rate random walk in °/h/√h: K = value·(π/180)/3600/60 rad/s/√s, γ = K/√fs.
    RrwDegPerHPerSqrtH {
        /// RRW, °/h/√h.
        value: f64,
    },
    /// Bias instability (flicker) B in signal unit (ADEV floor 0.664 B).
    Flicker {
        /// B, signal unit.
        bias_instability: f64,
    },
    /// Gyro bias instability in °/h: B = value·(π/180)/3600 rad/s.
    BiasInstabilityDegPerH {
        /// B, °/h.
        value: f64,
    },
    /// Accelerometer bias instability in µg: B = value·10⁻⁶·g₀ m/s².
    BiasInstabilityUg {
        /// B, µg.
        value: f64,
    },
    /// Linear drift per sample (signal unit per sample).
    Drift {
        /// Slope per sample, signal unit.
        slope: f64,
    },
    /// Linear drift in signal unit per second: slope = rate/fs.
    DriftRate {
        /// Rate, signal unit/s.
        rate: f64,
    },
    /// A fixed bias, signal unit.
    Constant {
        /// Bias, signal unit.
        bias: f64,
    },
    /// A constant gyro bias in °/h, converted to rad/s.
    ConstantDegPerH {
        /// Bias, °/h.
        value: f64,
    },
    /// A constant accelerometer bias in mg, converted to m/s².
    ConstantMg {
        /// Bias, mg.
        value: f64,
    },
    /// A turn-on bias drawn per run from N(0, σ²), signal unit.
    TurnOnBias {
        /// σ, signal unit.
        sigma: f64,
    },
    /// The paper's Table 1 gyro models (per-sample values at 100 Hz, used as given).
    Table1 {
        /// `model1`, `model2` or `model3`.
        model: Table1Model,
    },
}

impl TermSpec {
    /// The per-sample error terms at sample rate `fs` (Hz).
    pub fn to_terms(&self, fs: f64) -> Vec<ErrorTerm> {
        let deg_h = std::f64::consts::PI / 180.0 / 3600.0;
        let one = match *self {
            Self::White { sigma } => ErrorTerm::White { sigma },
            Self::WhiteDensity { density } => ErrorTerm::white_from_density(density, fs),
            Self::ArwDegPerSqrtH { value } => ErrorTerm::white_from_arw_deg_per_sqrt_h(value, fs),
            Self::DensityUgPerSqrtHz { value } => {
                ErrorTerm::white_from_density_ug_per_sqrt_hz(value, fs)
            }
            Self::Ar1 {
                phi,
                innovation_variance,
            } => ErrorTerm::Ar1 {
                phi,
                innovation_variance,
            },
            Self::GaussMarkov {
                correlation_time_s,
                sigma,
            } => ErrorTerm::gauss_markov(correlation_time_s, sigma, fs),
            Self::RandomWalk { gamma } => ErrorTerm::RandomWalk { gamma },
            Self::RandomWalkDensity { value } => ErrorTerm::random_walk_from_density(value, fs),
            Self::RrwDegPerHPerSqrtH { value } => {
                ErrorTerm::random_walk_from_rrw_deg_per_h_sqrt_h(value, fs)
            }
            Self::Flicker { bias_instability } => ErrorTerm::Flicker { bias_instability },
            Self::BiasInstabilityDegPerH { value } => ErrorTerm::flicker_from_deg_per_h(value),
            Self::BiasInstabilityUg { value } => ErrorTerm::flicker_from_ug(value),
            Self::Drift { slope } => ErrorTerm::Drift { slope },
            Self::DriftRate { rate } => ErrorTerm::drift_from_rate_per_s(rate, fs),
            Self::Constant { bias } => ErrorTerm::Constant { bias },
            Self::ConstantDegPerH { value } => ErrorTerm::Constant {
                bias: value * deg_h,
            },
            Self::ConstantMg { value } => ErrorTerm::Constant {
                bias: value * 1e-3 * STANDARD_GRAVITY,
            },
            Self::TurnOnBias { sigma } => ErrorTerm::TurnOnBias { sigma },
            Self::Table1 { model } => return ErrorModel::table1(model).terms,
        };
        vec![one]
    }
}

/// The errors shared by all three sensors.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorSpec {
    /// Scale-factor error per axis, dimensionless (0.01 = reads 1 % high). Default 0.
    #[serde(default)]
    pub scale_factor: [f64; 3],
    /// Misalignment / cross-axis coupling, rad (small angles): reading i picks up
    /// `misalignment_rad[i][j]` × the true value on axis j. Diagonal must be 0. Default 0.
    #[serde(default)]
    pub misalignment_rad: [[f64; 3]; 3],
    /// Error terms applied independently to each axis. Default none.
    #[serde(default)]
    pub noise: Vec<TermSpec>,
    /// Per-axis error terms [x, y, z]; when given they replace `noise`.
    #[serde(default)]
    pub axis_noise: Option<[Vec<TermSpec>; 3]>,
}

impl ErrorSpec {
    fn matrix(&self) -> Matrix3<f64> {
        let m = &self.misalignment_rad;
        let s = &self.scale_factor;
        Matrix3::from_fn(|i, j| if i == j { 1.0 + s[i] } else { m[i][j] })
    }

    fn models(&self, fs: f64) -> [ErrorModel; 3] {
        std::array::from_fn(|axis| {
            let specs = self.axis_noise.as_ref().map_or(&self.noise, |a| &a[axis]);
            ErrorModel::new(specs.iter().flat_map(|s| s.to_terms(fs)).collect())
        })
    }
}

/// Gyroscope (output rad/s).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroSpec {
    /// Full-scale range, °/s (readings are clipped to ±range). Default: none. Paper: 450.
    #[serde(default)]
    pub range_deg_s: Option<f64>,
    /// Quantisation step (one LSB), °/s. Default: none.
    #[serde(default)]
    pub quantum_deg_s: Option<f64>,
    /// Scale factor, misalignment and noise (rad/s).
    #[serde(default)]
    pub errors: ErrorSpec,
}

/// Accelerometer (output m/s², specific force).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelSpec {
    /// Sample rate, Hz; must divide the scenario's sample rate, which is the gyro's (readings on
    /// every (fs/rate)-th row, starting with row 0; other rows empty). Default: the scenario rate.
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Full-scale range, g (×9.80665 m/s²). Default: none. Paper: 5.
    #[serde(default)]
    pub range_g: Option<f64>,
    /// Quantisation step (one LSB), mg. Default: none.
    #[serde(default)]
    pub quantum_mg: Option<f64>,
    /// Scale factor, misalignment and noise (m/s²).
    #[serde(default)]
    pub errors: ErrorSpec,
}

/// Magnetometer (output µT).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagSpec {
    /// `false` leaves the magnetometer columns empty. Default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Sample rate, Hz; must divide the scenario's sample rate (readings on every
    /// (fs/rate)-th row, starting with row 0; other rows empty). Default: the scenario rate.
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Full-scale range, µT. Default: none. Paper: 80 (= 0.8 G).
    #[serde(default)]
    pub range_ut: Option<f64>,
    /// Quantisation step (one LSB), µT. Default: none.
    #[serde(default)]
    pub quantum_ut: Option<f64>,
    /// Hard-iron offset, µT, body axes (added after the soft-iron matrix). Default 0.
    #[serde(default)]
    pub hard_iron_ut: [f64; 3],
    /// Soft-iron matrix (row-major, dimensionless) applied to the body-frame field. Default I.
    #[serde(default = "identity")]
    pub soft_iron: [[f64; 3]; 3],
    /// Scale factor, misalignment and noise (µT).
    #[serde(default)]
    pub errors: ErrorSpec,
}

fn yes() -> bool {
    true
}

fn identity() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

impl Default for MagSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            rate_hz: None,
            range_ut: None,
            quantum_ut: None,
            hard_iron_ut: [0.0; 3],
            soft_iron: identity(),
            errors: ErrorSpec::default(),
        }
    }
}

impl GyroSpec {
    /// The model at sample rate `fs` (Hz).
    pub fn model(&self, fs: f64) -> Result<SensorModel, SensorError> {
        let rad = std::f64::consts::PI / 180.0;
        SensorModel::build(
            "gyro",
            &self.errors,
            Matrix3::identity(),
            [0.0; 3],
            self.range_deg_s.map(|r| r * rad),
            self.quantum_deg_s.map(|q| q * rad),
            fs,
        )
    }
}

impl AccelSpec {
    /// The model at sample rate `fs` (Hz).
    pub fn model(&self, fs: f64) -> Result<SensorModel, SensorError> {
        SensorModel::build(
            "accel",
            &self.errors,
            Matrix3::identity(),
            [0.0; 3],
            self.range_g.map(|r| r * STANDARD_GRAVITY),
            self.quantum_mg.map(|q| q * 1e-3 * STANDARD_GRAVITY),
            fs,
        )
    }
}

impl MagSpec {
    /// The model at the magnetometer's own sample rate `fs` (Hz).
    pub fn model(&self, fs: f64) -> Result<SensorModel, SensorError> {
        let s = &self.soft_iron;
        SensorModel::build(
            "mag",
            &self.errors,
            Matrix3::from_fn(|i, j| s[i][j]),
            self.hard_iron_ut,
            self.range_ut,
            self.quantum_ut,
            fs,
        )
    }
}

/// A sensor ready to corrupt true values:
/// `y = quantise(M · (S · x) + h + n)` then clipped to ±range, with M = I + diag(scale) +
/// misalignment, S the soft-iron matrix (I for gyro/accel), h the hard-iron offset and n the
/// per-axis stochastic error.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// The combined matrix M·S.
    pub matrix: Matrix3<f64>,
    /// The offset h, output unit.
    pub offset: Vector3<f64>,
    /// Per-axis error models, output unit per sample.
    pub noise: [ErrorModel; 3],
    /// Clip limit, output unit.
    pub range: Option<f64>,
    /// Quantisation step, output unit.
    pub quantum: Option<f64>,
}

impl SensorModel {
    fn build(
        sensor: &'static str,
        errors: &ErrorSpec,
        inner: Matrix3<f64>,
        offset: [f64; 3],
        range: Option<f64>,
        quantum: Option<f64>,
        fs: f64,
    ) -> Result<Self, SensorError> {
        let invalid = |message: &str| SensorError::Invalid {
            sensor,
            message: message.to_owned(),
        };
        let model = Self {
            matrix: errors.matrix() * inner,
            offset: Vector3::from(offset),
            noise: errors.models(fs),
            range,
            quantum,
        };
        if !model
            .matrix
            .iter()
            .chain(model.offset.iter())
            .all(|v| v.is_finite())
        {
            return Err(invalid("matrix and offset entries must be finite"));
        }
        if (0..3).any(|i| errors.misalignment_rad[i][i] != 0.0) {
            return Err(invalid(
                "the diagonal of `misalignment_rad` must be 0 (use `scale_factor`)",
            ));
        }
        if [range, quantum]
            .iter()
            .flatten()
            .any(|v| !(v.is_finite() && *v > 0.0))
        {
            return Err(invalid(
                "range and quantisation step must be finite and > 0",
            ));
        }
        for (axis, m) in model.noise.iter().enumerate() {
            m.validate().map_err(|source| SensorError::Term {
                sensor,
                axis,
                source,
            })?;
        }
        Ok(model)
    }

    /// The generators of the three axes, on ChaCha8 streams `first_stream + axis`.
    pub fn generators(&self, seed: u64, first_stream: u64) -> [ErrorGenerator; 3] {
        std::array::from_fn(|i| self.noise[i].generator(seed, first_stream + i as u64))
    }

    /// The reading for the true value `x` (output unit), advancing the generators by one sample.
    pub fn measure(&self, x: &Vector3<f64>, generators: &mut [ErrorGenerator; 3]) -> [f64; 3] {
        let y = self.matrix * x + self.offset;
        std::array::from_fn(|i| self.finish(y[i] + generators[i].next_sample()))
    }

    /// Quantisation `Δ·round(y/Δ)`, then saturation to `±range`.
    pub fn finish(&self, y: f64) -> f64 {
        let q = self.quantum.map_or(y, |d| d * (y / d).round());
        self.range.map_or(q, |r| q.clamp(-r, r))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_then_saturation() {
        let spec = GyroSpec {
            range_deg_s: Some(450.0),
            quantum_deg_s: Some(0.5),
            errors: ErrorSpec::default(),
        };
        let m = spec.model(100.0).expect("valid");
        let rad = std::f64::consts::PI / 180.0;
        // 1.26 °/s → nearest multiple of 0.5 °/s is 1.5 °/s (within the LSB: error ≤ Δ/2).
        assert!((m.finish(1.26 * rad) - 1.5 * rad).abs() < 1e-15);
        assert!((m.finish(-1.24 * rad) + 1.0 * rad).abs() < 1e-15);
        // Saturation at exactly ±450 °/s = ±7.853981… rad/s.
        assert_eq!(m.finish(1000.0), 450.0 * rad);
        assert_eq!(m.finish(-8.0), -450.0 * rad);
        let a = AccelSpec {
            range_g: Some(5.0),
            ..AccelSpec::default()
        }
        .model(100.0)
        .expect("valid");
        assert_eq!(a.finish(60.0), 5.0 * STANDARD_GRAVITY);
        assert_eq!(a.finish(-49.0), -49.0);
        let g = MagSpec {
            range_ut: Some(80.0),
            ..MagSpec::default()
        }
        .model(100.0)
        .expect("valid");
        assert_eq!(g.finish(-95.0), -80.0);
    }

    #[test]
    fn quantisation_error_is_uniform_with_variance_delta_squared_over_12() {
        let m = MagSpec {
            quantum_ut: Some(0.3),
            ..MagSpec::default()
        }
        .model(100.0)
        .expect("valid");
        let n = 100_000;
        let errs: Vec<f64> = (0..n)
            .map(|i| {
                let y = (i as f64) * 0.001_234_567 - 50.0;
                m.finish(y) - y
            })
            .collect();
        assert!(errs.iter().all(|e| e.abs() <= 0.15 + 1e-12));
        let var = errs.iter().map(|e| e * e).sum::<f64>() / n as f64;
        assert!((var / (0.09 / 12.0) - 1.0).abs() < 0.02, "{var}");
    }

    #[test]
    fn matrix_offset_and_noise() {
        let spec = MagSpec {
            hard_iron_ut: [1.0, 2.0, 3.0],
            soft_iron: [[1.1, 0.0, 0.0], [0.0, 0.9, 0.0], [0.0, 0.0, 1.0]],
            errors: ErrorSpec {
                scale_factor: [0.0, 0.0, 0.5],
                misalignment_rad: [[0.0, 0.01, 0.0], [0.0; 3], [0.0; 3]],
                noise: vec![TermSpec::Constant { bias: 0.25 }],
                axis_noise: None,
            },
            ..MagSpec::default()
        };
        let m = spec.model(50.0).expect("valid");
        let mut g = m.generators(1, 0);
        let y = m.measure(&Vector3::new(10.0, 20.0, 30.0), &mut g);
        assert!(
            (y[0] - (11.0 + 0.01 * 18.0 + 1.0 + 0.25)).abs() < 1e-12,
            "{y:?}"
        );
        assert!((y[1] - (18.0 + 2.0 + 0.25)).abs() < 1e-12);
        assert!((y[2] - (45.0 + 3.0 + 0.25)).abs() < 1e-12);
    }

    #[test]
    fn datasheet_term_specs_convert() {
        let t = TermSpec::ArwDegPerSqrtH { value: 0.742 }.to_terms(100.0);
        assert_eq!(
            t,
            vec![ErrorTerm::white_from_arw_deg_per_sqrt_h(0.742, 100.0)]
        );
        assert_eq!(
            TermSpec::Table1 {
                model: Table1Model::Model3
            }
            .to_terms(100.0)
            .len(),
            3
        );
        assert_eq!(
            TermSpec::ConstantMg { value: 10.0 }.to_terms(100.0),
            vec![ErrorTerm::Constant {
                bias: 0.01 * STANDARD_GRAVITY
            }]
        );
    }

    #[test]
    fn invalid_specs_are_rejected() {
        let bad_noise = GyroSpec {
            errors: ErrorSpec {
                noise: vec![TermSpec::White { sigma: -1.0 }],
                ..ErrorSpec::default()
            },
            ..GyroSpec::default()
        };
        assert!(matches!(
            bad_noise.model(100.0),
            Err(SensorError::Term { axis: 0, .. })
        ));
        let bad_range = AccelSpec {
            range_g: Some(0.0),
            ..AccelSpec::default()
        };
        assert!(bad_range.model(100.0).is_err());
        let bad_diag = MagSpec {
            errors: ErrorSpec {
                misalignment_rad: [[0.1, 0.0, 0.0], [0.0; 3], [0.0; 3]],
                ..ErrorSpec::default()
            },
            ..MagSpec::default()
        };
        assert!(bad_diag.model(100.0).is_err());
    }
}
