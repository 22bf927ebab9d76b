//! Noise characterisation for inertial sensors.
//!
//! * [`allan_deviation`]: overlapping Allan deviation with chi-square intervals.
//! * [`wavelet_variance`]: Haar (MODWT) wavelet variance at scales `τ_j = 2^j` samples with
//!   the "eta3" chi-square intervals.
//! * [`Term`], [`Model`]: theoretical wavelet variance of white noise, quantisation noise, random
//!   walk, drift and AR1 (discrete Gauss–Markov) processes and their sums.
//! * [`allan_readout`]: IEEE Std 952 coefficients (angle random walk, bias instability, rate
//!   random walk, quantisation, rate ramp) read off the Allan curve.
//! * [`gmwm::fit`]: generalized method of wavelet moments for composite models, with parameter
//!   intervals and a goodness-of-fit statistic.
//!
//! All estimators are O(N) per scale and take a progress callback `&mut dyn FnMut(f64)`
//! receiving the completed fraction. Parameters are per sample; [`units`] converts them to
//! densities and correlation times given the sample rate. See `docs/noise.md` for the method.

#![deny(missing_docs)]

mod allan;
mod error;
pub mod gmwm;
mod interval;
mod model;
mod prefix;
mod process;
mod readout;
pub mod units;
mod wavelet;

pub use allan::{allan_deviation, AllanDeviation, AllanSettings};
pub use error::{NoiseError, Result};
pub use model::{Model, ModelSpec};
pub use process::{GaussMarkov, Term, TermKind};
pub use readout::{
    allan_readout, AllanReadout, Coefficient, ReadoutSettings, BIAS_INSTABILITY_FACTOR,
};
pub use wavelet::{wavelet_variance, WaveletSettings, WaveletVariance};
