//! `dlkf sim`: simulate sensor readings with ground truth from a scenario (built-in or TOML file).

use anyhow::{bail, Context, Result};
use dlkf_sim::{
    builtin_names, builtin_toml, write_csv_header, write_csv_row, Scenario, ScenarioError,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Rows at and above which a progress bar is shown.
const PROGRESS_MIN_ROWS: usize = 50_000;
/// Rows between progress-bar updates.
const PROGRESS_STEP: usize = 4096;

/// Arguments of `dlkf sim`.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in scenario name (see --list) or path to a scenario TOML file.
    #[arg(long, required_unless_present = "list")]
    pub scenario: Option<String>,
    /// Random seed (same seed and scenario ⇒ byte-identical output). Default 0.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output CSV file, or `-` for standard output. Default `-`.
    #[arg(long, short, default_value = "-")]
    pub output: String,
    /// List the built-in scenarios and exit.
    #[arg(long, conflicts_with_all = ["scenario", "seed", "output"])]
    pub list: bool,
    /// Print the scenario's TOML (to copy and edit) instead of simulating.
    #[arg(long, conflicts_with_all = ["list", "seed", "output"])]
    pub print: bool,
}

/// Runs `dlkf sim`.
pub fn run(args: Args) -> Result<()> {
    if args.list {
        return list();
    }
    let name = args.scenario.as_deref().unwrap_or_default();
    let (text, origin) = scenario_text(name)?;
    if builtin_toml(name).is_none() {
        // `-` is never the input; with --print there is no output (clap refuses --output)
        dlkf_io::check_not_input(Path::new(&args.output), Path::new(name))?;
    }
    if args.print {
        out!("{}", text.trim_end_matches('\n'));
        return Ok(());
    }
    let scenario = Scenario::from_toml_str(&text).map_err(|e| describe(&origin, e))?;
    let simulation = scenario
        .simulate(args.seed)
        .map_err(|e| describe(&origin, e))?;
    let rows = simulation.total_rows();
    let bar = (args.output != "-" && rows >= PROGRESS_MIN_ROWS).then(|| progress_bar(rows));
    // the scenario's fault, not the output's: kept here and reported as such
    let bad_sample = std::cell::RefCell::new(None);
    let write = |out: &mut dyn Write| -> std::io::Result<()> {
        write_csv_header(out)?;
        for (k, sample) in simulation.enumerate() {
            let sample = sample.map_err(|e| {
                *bad_sample.borrow_mut() = Some(format!(
                    "{origin}: {e}, expected finite readings (are the motion's amplitudes or \
                     rates beyond what a sensor can see?)"
                ));
                std::io::Error::other(e)
            })?;
            write_csv_row(out, &sample)?;
            if let Some(bar) = bar.as_ref().filter(|_| k % PROGRESS_STEP == 0) {
                bar.set_position(k as u64);
            }
        }
        out.flush()
    };
    let written = if args.output == "-" {
        let stdout = std::io::stdout();
        match write(&mut BufWriter::new(stdout.lock())) {
            // The reader stopped early (e.g. `| head`): not an error.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            other => other.context("writing to standard output"),
        }
    } else {
        write_atomically(Path::new(&args.output), write)
    };
    if let Some(message) = bad_sample.take() {
        bail!(message);
    }
    written?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    Ok(())
}

fn list() -> Result<()> {
    for name in builtin_names() {
        let description = Scenario::builtin(name)
            .map(|s| s.description)
            .unwrap_or_default();
        out!("{name:<24} {description}");
    }
    Ok(())
}

/// The TOML text of a built-in scenario or a file, and a label for error messages.
fn scenario_text(name: &str) -> Result<(String, String)> {
    if let Some(text) = builtin_toml(name) {
        return Ok((text.to_owned(), format!("built-in scenario `{name}`")));
    }
    let path = PathBuf::from(name);
    if !path.exists() {
        bail!(
            "scenario `{name}`: not a built-in scenario (see `dlkf sim --list`) and no such file"
        );
    }
    let text =
        dlkf_io::read_text_file(&path).with_context(|| format!("reading {}", path.display()))?;
    Ok((text, path.display().to_string()))
}

/// One line: `origin: line N: column M: message` for parse errors with a place (as for every
/// other input file), `origin: message` otherwise.
fn describe(origin: &str, e: ScenarioError) -> anyhow::Error {
    match e {
        ScenarioError::Parse {
            location: Some((line, column)),
            message,
        } => {
            anyhow::anyhow!("{origin}: line {line}: column {column}: {message}")
        }
        other => anyhow::anyhow!("{origin}: {other}"),
    }
}

fn progress_bar(rows: usize) -> ProgressBar {
    let bar = ProgressBar::new(rows as u64);
    if let Ok(style) = ProgressStyle::with_template("simulating {bar:40} {pos}/{len} rows ({eta})")
    {
        bar.set_style(style);
    }
    bar
}

/// Streams into an [`dlkf_io::AtomicFile`]: the destination appears only when complete, and on
/// failure it is left untouched.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let mut out = dlkf_io::AtomicFile::create_csv(path)?;
    write(&mut out).with_context(|| format!("{}: cannot write output", path.display()))?;
    Ok(out.commit()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(scenario: &str, seed: u64, output: &Path) -> Args {
        Args {
            scenario: Some(scenario.to_owned()),
            seed,
            output: output.display().to_string(),
            list: false,
            print: false,
        }
    }

    #[test]
    fn writes_reproducible_csv_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        run(args("self-balancing-vehicle", 9, &a)).expect("simulates");
        run(args("self-balancing-vehicle", 9, &b)).expect("simulates");
        let bytes = std::fs::read(&a).expect("written");
        assert_eq!(bytes, std::fs::read(&b).expect("written"));
        assert_eq!(bytes.iter().filter(|c| **c == b'\n').count(), 3001);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn reads_scenario_files_and_reports_line_and_column() {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("s.toml");
        let text = builtin_toml("turntable-dynamic")
            .expect("built-in")
            .replace("duration_s = 120.0", "duration_s = 0.5");
        std::fs::write(&file, &text).expect("write");
        let out = dir.path().join("out.csv");
        run(args(&file.display().to_string(), 1, &out)).expect("simulates");
        assert_eq!(
            std::fs::read_to_string(&out)
                .expect("written")
                .lines()
                .count(),
            51
        );
        std::fs::write(
            &file,
            text.replace("duration_s = 0.5", "duration_s = \"long\""),
        )
        .expect("write");
        let err = run(args(&file.display().to_string(), 1, &out))
            .expect_err("bad type")
            .to_string();
        assert!(
            err.starts_with(&format!("{}: line 7: column ", file.display())),
            "{err}"
        );
        let err = run(args("no-such-scenario", 1, &out))
            .expect_err("unknown")
            .to_string();
        assert!(err.contains("not a built-in scenario"), "{err}");
    }
}
