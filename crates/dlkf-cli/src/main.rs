//! `dlkf`: orientation from low-cost MEMS sensors with the dual-linear Kalman filter.

/// `println!` that ignores a closed standard output (`dlkf eval … | head` must not panic).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod cmd;
mod figure;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Orientation (roll, pitch, heading) from gyroscope, accelerometer and magnetometer logs with the
/// dual-linear Kalman filter (Zhang et al., Sensors 2016).
#[derive(Parser)]
#[command(name = "dlkf", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands. Parsed once per run, so the size difference between variants is irrelevant.
#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)]
enum Command {
    /// Reproduce the paper's experiments and write a report with tables and figures.
    Reproduce(cmd::reproduce::Args),
    /// Filter a CSV log of gyro/accelerometer(/magnetometer) samples into orientation estimates.
    Filter(cmd::filter::Args),
    /// Evaluate estimates against ground truth (roll/pitch/yaw and BROAD metrics).
    Eval(cmd::eval::Args),
    /// Plot an estimate against its reference (angles and errors over time).
    Plot(cmd::plot::Args),
    /// Print or check filter settings files.
    Settings(cmd::settings::Args),
    /// Simulate sensor readings with ground truth from a scenario.
    Sim(cmd::sim::Args),
    /// Characterise sensor noise: Allan deviation, wavelet variance, GMWM.
    Noise(cmd::noise::Args),
    /// Estimate sensor calibrations (magnetometer, accelerometer, gyroscope).
    Calib(cmd::calib::Args),
    /// Measure the time per filter update on this machine.
    Bench(cmd::bench::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Filter(a) => cmd::filter::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Plot(a) => cmd::plot::run(a),
        Command::Settings(a) => cmd::settings::run(a),
        Command::Sim(a) => cmd::sim::run(a),
        Command::Noise(a) => cmd::noise::run(a),
        Command::Calib(a) => cmd::calib::run(a),
        Command::Bench(a) => cmd::bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dlkf: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
