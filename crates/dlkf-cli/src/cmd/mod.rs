//! One module per subcommand, each with `Args` and `run`.

pub mod bench;
pub mod calib;
pub mod eval;
pub mod filter;
pub mod imu_input;
pub mod noise;
pub mod plot;
pub mod reproduce;
pub mod settings;
pub mod sim;
pub mod usage;
