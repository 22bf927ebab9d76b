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
    remove_temporary_files_on_interrupt();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // `dlkf` alone: the help, as a reminder of the commands, and a usage-error status
            let _ = e.print();
            return ExitCode::from(2);
        }
        Err(e) if e.use_stderr() => {
            eprintln!("dlkf: error: {} (see --help)", one_line(&e.to_string()));
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help, --version: clap's text as it is
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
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

/// On Ctrl-C (SIGINT), SIGTERM or SIGHUP: removes the temporary files of unfinished outputs, then
/// dies of the signal as it would have without the handler (so a shell loop stops too). No output
/// file is ever half-written; this also leaves no temporary file behind.
#[cfg(unix)]
fn remove_temporary_files_on_interrupt() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return; // without the handler, an interrupt may leave a temporary file (documented)
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            dlkf_io::remove_temporary_files();
            let _ = signal_hook::low_level::emulate_default_handler(signal);
            std::process::exit(128 + signal);
        }
    });
}

/// Elsewhere, an interrupt may leave a temporary file behind (never a half-written output).
#[cfg(not(unix))]
fn remove_temporary_files_on_interrupt() {}

/// A command-line error of clap as one line, like every other error of dlkf: its message and tips
/// without the `error:` prefix and the usage that follows.
fn one_line(clap_message: &str) -> String {
    let parts: Vec<&str> = clap_message
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.is_empty())
        .collect();
    let text = parts.join(" ").replace(" tip: ", "; tip: ");
    text.trim_start_matches("error: ").to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn clap_errors_become_one_line() {
        let clap = "error: unexpected argument '-9' found\n\n  tip: to pass '-9' as a value, use '-- -9'\n\nUsage: dlkf calib [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            super::one_line(clap),
            "unexpected argument '-9' found; tip: to pass '-9' as a value, use '-- -9'"
        );
    }
}
