//! `dlkf`: orientation from low-cost MEMS sensors with the dual-linear Kalman filter.

/// `println!` that does not panic when standard output fails: the first error is kept and
/// reported when the command ends ([`stdout_status`]), so `dlkf eval … > /dev/full` fails and
/// `dlkf eval … | head` ends quietly.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            crate::stdout_failed(e);
        }
    }};
}

mod cmd;
mod figure;

use clap::{Parser, Subcommand};
use std::io::{ErrorKind, Write as _};
use std::process::ExitCode;
use std::sync::Mutex;

/// The first error of an [`out!`] write.
static STDOUT_ERROR: Mutex<Option<std::io::Error>> = Mutex::new(None);

/// Keeps the first error writing standard output.
fn stdout_failed(e: std::io::Error) {
    if let Ok(mut first) = STDOUT_ERROR.lock() {
        first.get_or_insert(e);
    }
}

/// After a command: the error writing standard output, if any (flushing it first), except a
/// reader that stopped early (a broken pipe, as with `| head`), which is not an error.
fn stdout_status() -> Result<(), std::io::Error> {
    let flushed = std::io::stdout().flush();
    let kept = STDOUT_ERROR.lock().ok().and_then(|mut e| e.take());
    match kept.map_or(flushed, Err) {
        Err(e) if e.kind() == ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Whether a command's error is a reader that stopped early (see [`stdout_status`]).
fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == ErrorKind::BrokenPipe)
    })
}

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
            return match e.print().and_then(|()| std::io::stdout().flush()) {
                Err(e) if e.kind() != ErrorKind::BrokenPipe => {
                    eprintln!("dlkf: error: writing standard output: {e}");
                    ExitCode::FAILURE
                }
                _ => ExitCode::SUCCESS,
            };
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
    let result = result.and_then(|()| {
        stdout_status().map_err(|e| anyhow::Error::new(e).context("writing standard output"))
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) if e.is::<cmd::usage::Usage>() => {
            eprintln!("dlkf: error: {e} (see --help)");
            ExitCode::from(2)
        }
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
