#![forbid(unsafe_code)]
#![warn(missing_docs)]
//! Simulator for dlkf: motion profiles, inverse strapdown (exact sensor readings from a known
//! orientation trajectory), MEMS sensor error models, magnetic disturbances and the paper's test
//! scenarios (Zhang et al., Sensors 2016, §4 and §6; method-notes §6). The scenario file format
//! is documented in `docs/simulation.md`.
//!
//! ```
//! use dlkf_sim::Scenario;
//! let scenario = Scenario::builtin("paper-sinusoidal-pitch").unwrap().noise_free();
//! let first = scenario.simulate(7).unwrap().next().unwrap().unwrap();
//! // At rest-level attitude the accelerometer reads −g on the (down-pointing) z axis.
//! assert!((first.accel.expect("every row")[2] + 9.80665).abs() < 1e-3);
//! ```

pub mod error_models;
mod gait;
pub mod magnetic;
pub mod motion;
mod scenario;
pub mod sensors;
mod simulate;

pub use gait::{GaitSpec, Leg};
pub use scenario::{builtin_names, builtin_toml, MotionSpec, Scenario, ScenarioError};
pub use simulate::{
    write_csv, write_csv_header, write_csv_row, NonFiniteSample, Sample, SamplePart, Simulation,
    CSV_HEADER,
};
