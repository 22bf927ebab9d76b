//! `dlkf eval`: RMSE of orientation estimates against ground truth, per file and mean.

use dlkf_io::{evaluate, Join, Orientations, Rmse};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `dlkf eval`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Pairs: give --estimate and --truth once per file, in the same order \
(the n-th --estimate goes with the n-th --truth). Both files need columns qw,qx,qy,qz (body to \
navigation, same frame); rows are joined by row order when the row counts (and the `t` columns, when \
both have one) are equal, otherwise by the `t` column (timestamps equal within 1 µs). Rows whose truth is NaN or empty are skipped, \
and with --mask so are rows where the truth file's mask column is not 1. Reported (degrees): \
roll, pitch and yaw RMSE (ZYX Euler differences, wrapped to ±180°) and the BROAD total, heading \
and inclination errors; the mean over files is the plain mean of the per-file RMSEs."
)]
pub struct Args {
    /// Estimate CSV (e.g. the output of `dlkf filter`); repeat for several files.
    #[arg(long, required = true, action = clap::ArgAction::Append)]
    pub estimate: Vec<PathBuf>,
    /// Ground-truth CSV with qw,qx,qy,qz; repeat once per --estimate, in the same order.
    #[arg(long, required = true, action = clap::ArgAction::Append)]
    pub truth: Vec<PathBuf>,
    /// Evaluate only rows where this column of the truth file is 1 (e.g. `movement` for BROAD).
    #[arg(long, value_name = "COLUMN")]
    pub mask: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// RMSEs in degrees, as printed in the JSON output.
#[derive(Serialize)]
struct RmseDeg {
    roll: f64,
    pitch: f64,
    yaw: f64,
    total: f64,
    heading: f64,
    inclination: f64,
}

impl From<&Rmse> for RmseDeg {
    fn from(r: &Rmse) -> Self {
        Self {
            roll: r.roll,
            pitch: r.pitch,
            yaw: r.yaw,
            total: r.total,
            heading: r.heading,
            inclination: r.inclination,
        }
    }
}

#[derive(Serialize)]
struct FileResult {
    estimate: String,
    truth: String,
    join: &'static str,
    samples: u64,
    /// Rows with a truth but no estimate, left out (`Rmse::unestimated`).
    unestimated: u64,
    rmse_deg: RmseDeg,
}

#[derive(Serialize)]
struct Summary {
    files: usize,
    samples: u64,
    rmse_deg: RmseDeg,
    per_file: Vec<FileResult>,
}

/// Runs `dlkf eval`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.estimate.len() != args.truth.len() {
        return Err(super::usage::usage(format!(
            "expected one --truth per --estimate, found {} --estimate and {} --truth",
            args.estimate.len(),
            args.truth.len()
        )));
    }
    let stdin = args.estimate.iter().chain(&args.truth);
    if stdin.filter(|p| p.as_os_str() == "-").count() > 1 {
        return Err(super::usage::usage(
            "`-` (standard input) names more than one file, expected it for at most one",
        ));
    }
    let mut per_file = Vec::new();
    let mut rmses = Vec::new();
    for (est_path, truth_path) in args.estimate.iter().zip(&args.truth) {
        let est = Orientations::read(est_path, None)?;
        let truth = Orientations::read(truth_path, args.mask.as_deref())?;
        let (rmse, join) = evaluate(&est, &truth)?;
        if rmse.unestimated > 0 {
            eprintln!(
                "dlkf: warning: {}: {} of the {} rows with a truth have no estimate (an empty or NaN quaternion) and are left out of its RMSE",
                est.file,
                rmse.unestimated,
                rmse.unestimated + rmse.samples
            );
        }
        per_file.push(FileResult {
            estimate: est.file.clone(),
            truth: truth.file.clone(),
            join: match join {
                Join::RowOrder => "row_order",
                Join::Time => "time",
            },
            samples: rmse.samples,
            unestimated: rmse.unestimated,
            rmse_deg: (&rmse).into(),
        });
        rmses.push(rmse);
    }
    let mean = Rmse::mean(&rmses).expect("at least one pair (clap requires it)");
    let summary = Summary {
        files: rmses.len(),
        samples: mean.samples,
        rmse_deg: (&mean).into(),
        per_file,
    };
    if args.json {
        out!("{}", serde_json::to_string(&summary)?);
    } else {
        out!("{}", table(&summary).trim_end_matches('\n'));
    }
    Ok(())
}

/// The human-readable table: one row per file and the mean.
fn table(s: &Summary) -> String {
    let name = |p: &str| {
        std::path::Path::new(p)
            .file_name()
            .map_or(p.to_string(), |n| n.to_string_lossy().into_owned())
    };
    let width = s
        .per_file
        .iter()
        .map(|f| name(&f.estimate).chars().count())
        .max()
        .unwrap_or(0)
        .max(12);
    let mut out = format!(
        "{:<width$} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}\n",
        "estimate", "samples", "roll", "pitch", "yaw", "total", "heading", "incl."
    );
    let row = |label: &str, n: u64, r: &RmseDeg| {
        format!(
            "{label:<width$} {n:>8} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2}\n",
            r.roll, r.pitch, r.yaw, r.total, r.heading, r.inclination
        )
    };
    for f in &s.per_file {
        let mut label = name(&f.estimate);
        if f.join == "time" {
            label.push_str(" (t)");
        }
        out.push_str(&row(&label, f.samples, &f.rmse_deg));
    }
    if s.files > 1 {
        out.push_str(&row(
            &format!("mean of {}", s.files),
            s.samples,
            &s.rmse_deg,
        ));
    }
    out.push_str("RMSE in degrees");
    if s.per_file.iter().any(|f| f.join == "time") {
        out.push_str("; (t): rows joined on time");
    }
    out.push_str(".\n");
    out
}
