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
        for warning in warnings(&est, &truth, &rmse) {
            eprintln!("dlkf: warning: {}: {warning}", est.file);
        }
        for o in [&est, &truth] {
            if let Some((line, norm)) = o.first_non_unit {
                eprintln!(
                    "dlkf: warning: {}: line {line}: quaternion of norm {}, expected a unit quaternion (it is used normalised; are qw,qx,qy,qz the right columns?)",
                    o.file,
                    dlkf_io::Shortest(norm)
                );
            }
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

/// What makes the RMSEs of `est` against `truth` mislead: rows of the truth with no estimate
/// (left out), a tilt-only estimate (whose yaw says nothing), errors of more than 90° of
/// inclination (different frames).
fn warnings(est: &Orientations, truth: &Orientations, rmse: &Rmse) -> Vec<String> {
    let mut out = Vec::new();
    if rmse.unestimated > 0 {
        out.push(format!(
            "{} of the {} rows with a truth have no estimate (an empty or NaN quaternion, or no row at their time) and are left out of its RMSE",
            rmse.unestimated,
            rmse.unestimated + rmse.samples
        ));
    }
    // a truth of constant yaw 0° (NED) says nothing against an ENU tilt-only estimate (90°)
    let (est_frames, truth_frames) = (tilt_only(est), tilt_only(truth));
    if (0..2).any(|k| est_frames[k] && !truth_frames[k]) {
        out.push("the estimate's yaw is 0° (NED) or 90° (ENU) on every row, as in a tilt-only estimate (`dlkf filter --no-mag`): its yaw, total and heading errors are the truth's heading; roll, pitch and inclination are meaningful".into());
    }
    if rmse.inclination > 90.0 {
        out.push(format!(
            "an inclination RMSE of {:.1}°: are the estimate and the truth in the same navigation frame (NED or ENU: `dlkf filter --frame`) and body axes?",
            rmse.inclination
        ));
    }
    out
}

/// For NED and ENU: whether every finite row of `o` (at least two) is a tilt-only quaternion of
/// that frame: the body x axis turned to north (NED yaw 0: its east component
/// `C₂₁ = 2(xy + wz)` is zero and its north component `C₁₁ = 1 − 2(y² + z²)` not negative) or to
/// east (ENU yaw 90°: `C₁₁` zero, `C₂₁` not negative), within [`TILT_ONLY_TOLERANCE`]. Tested on
/// the matrix, not on the yaw angle, which near ±90° pitch amplifies the output's rounding.
fn tilt_only(o: &Orientations) -> [bool; 2] {
    let mut rows =
        o.q.iter()
            .filter(|q| [q.w, q.x, q.y, q.z].iter().all(|v| v.is_finite()))
            .map(|q| {
                let q = q.normalized();
                let north = 1.0 - 2.0 * (q.y * q.y + q.z * q.z);
                let east = 2.0 * (q.x * q.y + q.w * q.z);
                let zero_yaw = |along: f64, across: f64| {
                    across.abs() < TILT_ONLY_TOLERANCE && along > -TILT_ONLY_TOLERANCE
                };
                [zero_yaw(north, east), zero_yaw(east, north)]
            });
    let Some(first) = rows.next() else {
        return [false; 2];
    };
    let (mut ned, mut enu, mut count) = (first[0], first[1], 1);
    for [n, e] in rows {
        (ned, enu, count) = (ned && n, enu && e, count + 1);
    }
    [ned && count >= 2, enu && count >= 2]
}

/// How far from zero a tilt-only quaternion's matrix entry may be: `dlkf filter` writes 9
/// decimals, which leave up to about 1e-9.
const TILT_ONLY_TOLERANCE: f64 = 1e-7;

/// The human-readable table: one row per file and the mean.
fn table(s: &Summary) -> String {
    let name = |p: &str| {
        std::path::Path::new(p)
            .file_name()
            .map_or(p.to_string(), |n| n.to_string_lossy().into_owned())
    };
    let labels: Vec<String> = s
        .per_file
        .iter()
        .map(|f| match f.join {
            "time" => format!("{} (t)", name(&f.estimate)),
            _ => name(&f.estimate),
        })
        .collect();
    let width = labels
        .iter()
        .map(|l| l.chars().count())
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
    for (f, label) in s.per_file.iter().zip(&labels) {
        out.push_str(&row(label, f.samples, &f.rmse_deg));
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
