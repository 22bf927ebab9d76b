//! Additive stochastic sensor errors, one scalar axis at a time (method-notes §6.2).
//!
//! Every [`ErrorTerm`] is written in **per-sample** units: the unit of the signal it corrupts
//! (rad/s for a gyro, m/s² for an accelerometer, µT for a magnetometer), at the record's own
//! sample rate. The `from_*` constructors convert from the units datasheets use; each documents
//! its formula. An [`ErrorModel`] is the sum of independent terms, generated deterministically
//! from a seed with ChaCha8, either as a whole series ([`ErrorModel::series`]) or sample by sample
//! ([`ErrorModel::generator`]); both give the same numbers.

use dlkf::STANDARD_GRAVITY;
use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use std::f64::consts::{LN_10, PI};

/// Degrees to radians.
const DEG: f64 = PI / 180.0;

/// Shortest correlation time of the flicker approximation, samples.
const FLICKER_SHORTEST_SAMPLES: f64 = 1.0;
/// Number of decades of correlation time the flicker approximation spans (1 … 10⁷ samples).
const FLICKER_DECADES: u32 = 7;
/// Gauss–Markov components per decade in the flicker approximation.
const FLICKER_PER_DECADE: u32 = 3;

/// Errors in the parameters of an error term.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorModelError {
    /// A parameter is NaN or infinite.
    #[error("error term {index}: parameter `{name}` is not finite")]
    NonFinite {
        /// Position of the term in [`ErrorModel::terms`].
        index: usize,
        /// Name of the parameter.
        name: &'static str,
    },
    /// A standard deviation, variance or bias instability is negative.
    #[error("error term {index}: parameter `{name}` must be ≥ 0")]
    Negative {
        /// Position of the term in [`ErrorModel::terms`].
        index: usize,
        /// Name of the parameter.
        name: &'static str,
    },
    /// An AR(1) coefficient outside (−1, 1): the process would not be stationary.
    #[error("error term {index}: AR(1) coefficient phi = {phi} must lie in (-1, 1)")]
    NotStationary {
        /// Position of the term in [`ErrorModel::terms`].
        index: usize,
        /// The offending coefficient.
        phi: f64,
    },
    /// A sample rate or correlation time that is not strictly positive.
    #[error("`{name}` = {value} must be > 0")]
    NotPositive {
        /// Name of the parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// One additive error process for one axis, in per-sample units (see the module docs).
///
/// TOML/serde form: a table with `type` = the snake-case variant name and the fields below, e.g.
/// `{ type = "ar1", phi = 0.999, innovation_variance = 1e-11 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ErrorTerm {
    /// White Gaussian noise `n_k = σ ε_k`. `sigma`: standard deviation per sample (signal unit).
    White {
        /// Standard deviation per sample, signal unit.
        sigma: f64,
    },
    /// First-order Gauss–Markov / AR(1) process `x_k = φ x_{k−1} + e_k`, `e_k ~ N(0, σ_e²)`,
    /// started from its stationary distribution `N(0, σ_e²/(1−φ²))`. This is the paper's Table 1
    /// parameterisation ("β" there is `phi`, method-notes §5.4).
    Ar1 {
        /// AR(1) coefficient φ, dimensionless, in (−1, 1).
        phi: f64,
        /// Innovation variance σ_e², signal unit squared per sample.
        innovation_variance: f64,
    },
    /// Random walk (rate random walk for a gyro) `b_k = b_{k−1} + γ ε_k`, `b_{−1} = 0`.
    RandomWalk {
        /// Standard deviation of one step γ, signal unit.
        gamma: f64,
    },
    /// Bias instability (flicker, 1/f noise) with bias-instability coefficient `B` in the signal
    /// unit: one-sided PSD `S(f) = B²/(π f)`, so the Allan deviation has a flat floor of
    /// `√(2 ln 2/π) B = 0.664 B` (IEEE Std 952).
    ///
    /// Generated as a sum of 22 independent Gauss–Markov processes with correlation times spread
    /// evenly in log from 1 to 10⁷ samples (3 per decade, equal variance `Δ B²/π` each, Δ = ln 10/3),
    /// which is 1/f between those correlation times and can be generated sample by sample. The Allan
    /// deviation is flat within a few percent for cluster times from about 10 to 10⁶ samples.
    Flicker {
        /// Bias instability coefficient B, signal unit (not the ADEV floor, which is 0.664 B).
        bias_instability: f64,
    },
    /// Deterministic linear drift `slope · k` (k = sample index from 0).
    Drift {
        /// Change per sample, signal unit per sample.
        slope: f64,
    },
    /// A fixed bias, the same in every run.
    Constant {
        /// Bias, signal unit.
        bias: f64,
    },
    /// A turn-on bias: a constant drawn once per run (per seed) from `N(0, σ²)`.
    TurnOnBias {
        /// Standard deviation of the run-to-run bias, signal unit.
        sigma: f64,
    },
}

impl ErrorTerm {
    /// White noise from a noise density `d` in signal unit/√Hz (e.g. rad/s/√Hz, m/s²/√Hz, µT/√Hz):
    /// `σ = d √fs`. This is the convention in which the Allan deviation at τ = 1 s equals `d`
    /// (method-notes §5.5: N = σ √ts).
    pub fn white_from_density(density: f64, sample_rate_hz: f64) -> Self {
        Self::White {
            sigma: density * sample_rate_hz.sqrt(),
        }
    }

    /// Gyro white noise from an angle random walk in °/√h, output in rad/s:
    /// `N [rad/√s] = ARW · (π/180) / 60`, `σ = N √fs`.
    pub fn white_from_arw_deg_per_sqrt_h(arw: f64, sample_rate_hz: f64) -> Self {
        Self::white_from_density(arw * DEG / 60.0, sample_rate_hz)
    }

    /// Accelerometer white noise from a noise density in µg/√Hz, output in m/s²:
    /// `d [m/s²/√Hz] = density · 10⁻⁶ · g₀`, `σ = d √fs`.
    pub fn white_from_density_ug_per_sqrt_hz(density: f64, sample_rate_hz: f64) -> Self {
        Self::white_from_density(density * 1e-6 * STANDARD_GRAVITY, sample_rate_hz)
    }

    /// A Gauss–Markov process with correlation time `T_c` (s) and stationary standard deviation
    /// `σ_GM` (signal unit): `φ = exp(−ts/T_c)`, `σ_e² = σ_GM² (1 − φ²)` with `ts = 1/fs`.
    pub fn gauss_markov(correlation_time_s: f64, sigma: f64, sample_rate_hz: f64) -> Self {
        let phi = (-1.0 / (correlation_time_s * sample_rate_hz)).exp();
        Self::Ar1 {
            phi,
            // of the rounded φ that the generator runs, so that its stationary variance is σ_GM²
            innovation_variance: sigma * sigma * (1.0 - phi * phi),
        }
    }

    /// A random walk from its coefficient `K` in signal unit/√s (= signal unit/s/√Hz; IEEE Std 952
    /// rate random walk, ADEV `K √(T/3)`): `γ = K √ts = K / √fs`.
    pub fn random_walk_from_density(k: f64, sample_rate_hz: f64) -> Self {
        Self::RandomWalk {
            gamma: k / sample_rate_hz.sqrt(),
        }
    }

    /// Gyro rate random walk from a datasheet value in °/h/√h, output in rad/s:
    /// `K [rad/s/√s] = RRW · (π/180) / 3600 / 60`, `γ = K / √fs`.
    pub fn random_walk_from_rrw_deg_per_h_sqrt_h(rrw: f64, sample_rate_hz: f64) -> Self {
        Self::random_walk_from_density(rrw * DEG / 3600.0 / 60.0, sample_rate_hz)
    }

    /// Gyro bias instability in °/h, output in rad/s: `B = b · (π/180) / 3600`.
    pub fn flicker_from_deg_per_h(bias_instability: f64) -> Self {
        Self::Flicker {
            bias_instability: bias_instability * DEG / 3600.0,
        }
    }

    /// Accelerometer bias instability in µg, output in m/s²: `B = b · 10⁻⁶ · g₀`.
    pub fn flicker_from_ug(bias_instability: f64) -> Self {
        Self::Flicker {
            bias_instability: bias_instability * 1e-6 * STANDARD_GRAVITY,
        }
    }

    /// A linear drift from a rate in signal unit per second: `slope = rate · ts = rate / fs`.
    pub fn drift_from_rate_per_s(rate: f64, sample_rate_hz: f64) -> Self {
        Self::Drift {
            slope: rate / sample_rate_hz,
        }
    }

    /// Checks the parameters; `index` is the term's position, used in the error.
    pub fn validate(&self, index: usize) -> Result<(), ErrorModelError> {
        let check = |name: &'static str, v: f64, nonneg: bool| {
            if !v.is_finite() {
                Err(ErrorModelError::NonFinite { index, name })
            } else if nonneg && v < 0.0 {
                Err(ErrorModelError::Negative { index, name })
            } else {
                Ok(())
            }
        };
        match *self {
            Self::White { sigma } | Self::TurnOnBias { sigma } => check("sigma", sigma, true),
            Self::Ar1 {
                phi,
                innovation_variance,
            } => {
                check("phi", phi, false)?;
                check("innovation_variance", innovation_variance, true)?;
                if phi.abs() >= 1.0 {
                    return Err(ErrorModelError::NotStationary { index, phi });
                }
                Ok(())
            }
            Self::RandomWalk { gamma } => check("gamma", gamma, true),
            Self::Flicker { bias_instability } => check("bias_instability", bias_instability, true),
            Self::Drift { slope } => check("slope", slope, false),
            Self::Constant { bias } => check("bias", bias, false),
        }
    }

    /// The stationary variance (signal unit²) of a stationary term: `σ²` for white noise,
    /// `σ_e²/(1−φ²)` for AR(1); `None` for the others (random walk, flicker, drift, biases).
    pub fn stationary_variance(&self) -> Option<f64> {
        match *self {
            Self::White { sigma } => Some(sigma * sigma),
            Self::Ar1 {
                phi,
                innovation_variance,
            } => Some(innovation_variance / (1.0 - phi * phi)),
            _ => None,
        }
    }
}

/// The paper's Table 1 gyro noise models (GMWM fits of a static 100 Hz gyro record, rad/s per
/// sample; method-notes §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Table1Model {
    /// Model 1: white noise, σ² = 4.654064e−6 (rad/s)².
    Model1,
    /// Model 2: one AR(1), φ = 5.342647e−2, σ_e² = 4.653360e−6 (rad/s)².
    Model2,
    /// Model 3: three AR(1): (0.9990636, 9.246705e−12) + (0.9999861, 8.794771e−13) +
    /// (0.03307696, 4.658634e−6).
    Model3,
}

/// A sum of independent error terms for one axis.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorModel {
    /// The terms, added together; empty = error-free.
    pub terms: Vec<ErrorTerm>,
}

impl ErrorModel {
    /// A model with the given terms.
    pub fn new(terms: Vec<ErrorTerm>) -> Self {
        Self { terms }
    }

    /// The paper's Table 1 model (gyro, rad/s per sample at 100 Hz).
    pub fn table1(model: Table1Model) -> Self {
        let ar1 = |phi, innovation_variance| ErrorTerm::Ar1 {
            phi,
            innovation_variance,
        };
        Self::new(match model {
            Table1Model::Model1 => vec![ErrorTerm::White {
                sigma: 4.654064e-6_f64.sqrt(),
            }],
            Table1Model::Model2 => vec![ar1(5.342647e-2, 4.653360e-6)],
            Table1Model::Model3 => vec![
                ar1(9.990636e-1, 9.246705e-12),
                ar1(9.999861e-1, 8.794771e-13),
                ar1(3.307696e-2, 4.658634e-6),
            ],
        })
    }

    /// Checks every term (see [`ErrorTerm::validate`]).
    pub fn validate(&self) -> Result<(), ErrorModelError> {
        self.terms
            .iter()
            .enumerate()
            .try_for_each(|(i, t)| t.validate(i))
    }

    /// `true` when the model has no terms (the generator returns exact zeros).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// `n` samples of the summed error, deterministic in `seed` (ChaCha8 stream 0).
    /// Equal to the first `n` values of [`ErrorModel::generator`]`(seed, 0)`.
    pub fn series(&self, n: usize, seed: u64) -> Vec<f64> {
        self.generator(seed, 0).take(n).collect()
    }

    /// A sample-by-sample generator of the summed error, seeded by `seed` on ChaCha8 stream
    /// `stream` (use different streams for independent axes or sensors under one seed).
    ///
    /// Parameters are not checked here (call [`ErrorModel::validate`]); an AR(1) with |φ| ≥ 1 is
    /// started at 0 instead of its (infinite-variance) stationary distribution.
    pub fn generator(&self, seed: u64, stream: u64) -> ErrorGenerator {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let states = self
            .terms
            .iter()
            .map(|t| TermState::start(t, &mut rng))
            .collect();
        ErrorGenerator {
            rng,
            states,
            index: 0,
        }
    }
}

/// Generates the error of an [`ErrorModel`] one sample at a time; an endless iterator.
#[derive(Debug, Clone)]
pub struct ErrorGenerator {
    rng: ChaCha8Rng,
    states: Vec<TermState>,
    index: u64,
}

impl ErrorGenerator {
    /// The error of the next sample (signal unit).
    pub fn next_sample(&mut self) -> f64 {
        let k = self.index as f64;
        self.index += 1;
        let rng = &mut self.rng;
        self.states.iter_mut().map(|s| s.step(k, rng)).sum()
    }
}

impl Iterator for ErrorGenerator {
    type Item = f64;

    fn next(&mut self) -> Option<f64> {
        Some(self.next_sample())
    }
}

/// One AR(1) recursion `x ← φ x + σ_e ε`.
#[derive(Debug, Clone, Copy)]
struct Ar1State {
    phi: f64,
    innovation_std: f64,
    x: f64,
}

impl Ar1State {
    fn start(phi: f64, innovation_variance: f64, rng: &mut ChaCha8Rng) -> Self {
        let innovation_std = innovation_variance.max(0.0).sqrt();
        let x = if phi.abs() < 1.0 {
            innovation_std / (1.0 - phi * phi).sqrt() * normal(rng)
        } else {
            0.0
        };
        Self {
            phi,
            innovation_std,
            x,
        }
    }

    fn step(&mut self, rng: &mut ChaCha8Rng) -> f64 {
        self.x = self.phi * self.x + self.innovation_std * normal(rng);
        self.x
    }
}

/// The running state of one term.
#[derive(Debug, Clone)]
enum TermState {
    White(f64),
    Ar1(Ar1State),
    RandomWalk { gamma: f64, x: f64 },
    Flicker(Vec<Ar1State>),
    Drift(f64),
    Constant(f64),
}

impl TermState {
    fn start(term: &ErrorTerm, rng: &mut ChaCha8Rng) -> Self {
        match *term {
            ErrorTerm::White { sigma } => Self::White(sigma),
            ErrorTerm::Ar1 {
                phi,
                innovation_variance,
            } => Self::Ar1(Ar1State::start(phi, innovation_variance, rng)),
            ErrorTerm::RandomWalk { gamma } => Self::RandomWalk { gamma, x: 0.0 },
            ErrorTerm::Flicker { bias_instability } => Self::Flicker(
                flicker_components(bias_instability)
                    .map(|(phi, var)| Ar1State::start(phi, var, rng))
                    .collect(),
            ),
            ErrorTerm::Drift { slope } => Self::Drift(slope),
            ErrorTerm::Constant { bias } => Self::Constant(bias),
            ErrorTerm::TurnOnBias { sigma } => Self::Constant(sigma * normal(rng)),
        }
    }

    fn step(&mut self, k: f64, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Self::White(sigma) => *sigma * normal(rng),
            Self::Ar1(s) => s.step(rng),
            Self::RandomWalk { gamma, x } => {
                *x += *gamma * normal(rng);
                *x
            }
            Self::Flicker(parts) => parts.iter_mut().map(|s| s.step(rng)).sum(),
            Self::Drift(slope) => *slope * k,
            Self::Constant(b) => *b,
        }
    }
}

/// The (φ, innovation variance) of the Gauss–Markov components that approximate flicker noise
/// with bias instability `b` (see [`ErrorTerm::Flicker`]). Each has stationary variance
/// `Δ b²/π` with Δ the log spacing, so that the sum of their PSDs is `b²/(π f)`.
pub fn flicker_components(b: f64) -> impl Iterator<Item = (f64, f64)> {
    let n = FLICKER_DECADES * FLICKER_PER_DECADE + 1;
    let delta = LN_10 / f64::from(FLICKER_PER_DECADE);
    let variance = delta * b * b / PI;
    (0..n).map(move |i| {
        let tc = FLICKER_SHORTEST_SAMPLES * (delta * f64::from(i)).exp();
        let phi = (-1.0 / tc).exp();
        (phi, variance * (1.0 - phi * phi))
    })
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

#[cfg(test)]
mod tests;
