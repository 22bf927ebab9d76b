//! §6.2, Table 2 (Method A vs Method B under magnetic disturbances, with timing) and the
//! switchable second stage (roll and pitch bit-identical with the magnetic stage on and off),
//! both on the 31,120-sample `magnetic-disturbance` record.

use super::common::{
    cells, default_worse, deg, dual, errors, eval_command, rmse, run, run_with, table, zhu, Column,
    Preset, Record, Run,
};
use super::{Ctx, Report};
use crate::figure::{Axis, Colour, Figure, Panel, Series};
use anyhow::Result;
use dlkf::{OrientationFilter, Settings, ZhuSettings};
use dlkf_io::{Rmse, ZhuOptions};
use dlkf_sim::magnetic::Disturbance;
use dlkf_sim::Scenario;
use serde_json::json;
use std::hint::black_box;
use std::time::Instant;

const PAPER_A_DEG: f64 = 0.25;
const PAPER_B_DEG: f64 = 0.36;
const PAPER_A_S: f64 = 8.72;
const PAPER_B_S: f64 = 11.45;

/// The mean of the roll and pitch RMSEs, degrees (the paper's "mean attitude error").
fn attitude(r: &Rmse) -> f64 {
    0.5 * (r.roll + r.pitch)
}

/// The RMSE columns of Table 2, in order.
const COLUMNS: [Column; 4] = [
    ("roll RMSE", |e| e.roll),
    ("pitch RMSE", |e| e.pitch),
    ("attitude", attitude),
    ("yaw RMSE", |e| e.yaw),
];

fn record(ctx: &Ctx) -> Result<(Scenario, String, Record)> {
    let scenario = Scenario::builtin("magnetic-disturbance")?;
    let file = ctx.files.scenario(&scenario)?;
    let record = Record::simulate(&scenario, ctx.seed)?;
    Ok((scenario, file, record))
}

/// The disturbance windows of the scenario, as text.
fn windows(scenario: &Scenario) -> String {
    let w: Vec<String> = scenario
        .magnetic
        .disturbances
        .iter()
        .map(|d| {
            let (kind, s, e) = match d {
                Disturbance::External { start_s, end_s, .. } => ("external field", start_s, end_s),
                Disturbance::Body { start_s, end_s, .. } => ("body-fixed field", start_s, end_s),
                Disturbance::Rotation { start_s, end_s, .. } => {
                    ("norm-preserving rotation", start_s, end_s)
                }
            };
            format!("{s:.0}–{e:.0} s {kind}")
        })
        .collect();
    w.join(", ")
}

/// Mean wall time of `runs` passes of a fresh filter over `record`, s, both methods interleaved.
fn timing(
    record: &Record,
    runs: usize,
    a: Settings<f64>,
    b: ZhuSettings<f64>,
) -> Result<(f64, f64)> {
    let pass = |f: &mut dyn OrientationFilter<f64>| {
        let start = Instant::now();
        for k in 0..record.len() {
            black_box(record.step(f, k));
        }
        black_box(f.estimate());
        start.elapsed().as_secs_f64()
    };
    let (mut ta, mut tb) = (0.0, 0.0);
    for _ in 0..runs {
        ta += pass(&mut dual(a)?);
        tb += pass(&mut zhu(b)?);
    }
    Ok((ta / runs as f64, tb / runs as f64))
}

/// Runs Table 2 and writes its section.
pub fn section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let (scenario, file, record) = record(ctx)?;
    let zhu_default = ZhuSettings::<f64>::default();
    let lambda = zhu_default.forgetting_factor;
    let mut rows = Vec::new();
    let mut json = serde_json::Map::new();
    let mut runs: Vec<(String, Run)> = Vec::new();
    let mut a_rmse = Vec::new();
    for preset in Preset::BOTH {
        let r = run(&mut dual(preset.settings())?, &record);
        let e = rmse(&r, &record)?;
        rows.push(row(
            &format!("A (dual), {}", preset.label()),
            &e,
            &format!("settings/{}.toml", preset.key()),
            "dual",
        ));
        json.insert(format!("method_a_{}", preset.key()), attitude_json(&e));
        runs.push((format!("Method A, {}", preset.label()), r));
        a_rmse.push(e);
    }
    let mut b_rmse = None;
    for l in [lambda, 1.0, 0.99] {
        let settings = ZhuSettings {
            forgetting_factor: l,
            ..zhu_default
        };
        let r = run(&mut zhu(settings)?, &record);
        let e = rmse(&r, &record)?;
        let name = format!("zhu-lambda-{l}");
        let opts = ZhuOptions {
            forgetting_factor: l,
            ..ZhuOptions::default()
        };
        let sfile = ctx.files.settings(&name, Settings::paper(), opts)?;
        rows.push(row(
            &format!(
                "B (Zhu), λ = {l}{}",
                if l == lambda { " (default)" } else { "" }
            ),
            &e,
            &sfile,
            "zhu",
        ));
        json.insert(format!("method_b_lambda_{l}"), attitude_json(&e));
        if l == lambda {
            json.insert("method_b".into(), attitude_json(&e));
            b_rmse = Some(e);
            runs.push((format!("Method B, λ = {l}"), r));
        }
    }
    let b = b_rmse.map_or(f64::NAN, |e| attitude(&e));
    let a = attitude(&a_rmse[0]);
    let reduction = 100.0 * (b - a) / b;
    let n_runs = if ctx.quick { 3 } else { 10 };
    ctx.status("§6.2 timing");
    let (ta, tb) = timing(&record, n_runs, Settings::paper(), zhu_default)?;
    let time_reduction = 100.0 * (tb - ta) / tb;
    json.insert("forgetting_factor".into(), lambda.into());
    json.insert("samples".into(), record.len().into());
    json.insert("attitude_reduction_percent".into(), reduction.into());
    json.insert(
        "timing".into(),
        json!({"runs": n_runs, "method_a_s": ta, "method_b_s": tb, "time_reduction_percent": time_reduction}),
    );
    report
        .summary
        .insert("magnetic_disturbance".into(), json.into());
    report.push(&format!(
        "## 3. §6.2, Table 2: Method A vs Method B under magnetic disturbances\n\n\
         Scenario `{file}` (seed {seed}): {n} samples at 100 Hz (the paper's 31,120), hand-held-like \
         motion on all three axes, gyro noise Table 1 Model 3, with the disturbances {windows}. \
         Method A is `dlkf::Dlkf`; Method B is `dlkf::Zhu` (Zhu et al. 2007 as reconstructed in \
         method-notes §2: one 6-state filter on [m; g] whose process noise couples the two \
         vectors) with `ZhuSettings::default()`: base `Settings::paper()`, **forgetting factor \
         λ = {lambda}**; λ = 1 and 0.99 are shown because the value Zhu et al. used is not known. \
         Attitude error = mean of the roll and pitch RMSEs over all samples.\n\n{table}\n\
         **Attitude RMSE reduction of Method A (paper preset) against Method B (λ = {lambda}): \
         {reduction:.1} %** (paper: 30.6 %, from 0.36° to 0.25°). {compare}\n\n\
         **Time of {n_runs} runs of each** over the record in memory, measured in this process \
         (interleaved A, B, A, B, …; std::time::Instant around the update loop, release build, \
         on a shared machine): Method A {ta_ms:.1} ms per run, Method B {tb_ms:.1} ms per run, \
         **{time_reduction:.1} % less for A** (paper, MATLAB: {PAPER_A_S} s vs {PAPER_B_S} s, 23.8 % less). \
         The ratio, not the absolute time, is the comparable figure: a pair of 3×3 filters \
         against one 6×6 filter, whose covariance algebra costs about 4 times the flops \
         (method-notes §2). In compiled code with fixed-size matrices the run time follows the \
         flops, so the saving is larger than in the paper's MATLAB, where the interpreter's \
         per-operation overhead is the same for small and large matrices. This timing reproduces \
         the paper's experiment; it is not a speed claim for dlkf (for those use `dlkf bench`, \
         criterion).\n\n\
         Rerun one line:\n\n```sh\ndlkf sim --scenario {file} --seed {seed} -o dist.csv\n\
         dlkf filter -i dist.csv -o a.csv --settings settings/paper.toml --method dual\n\
         dlkf filter -i dist.csv -o b.csv --settings settings/paper.toml --method zhu   # λ from the [zhu] table\n\
         {eval_a}{eval_b}```\n",
        eval_a = eval_command("a.csv", "dist.csv", "rmse_deg: roll, pitch, yaw; attitude = (roll + pitch) / 2"),
        eval_b = eval_command("b.csv", "dist.csv", "the same for Method B"),
        seed = ctx.seed,
        n = record.len(),
        windows = windows(&scenario),
        table = table(&["method", "roll RMSE", "pitch RMSE", "attitude", "yaw RMSE", "rerun"], &rows),
        compare = compare(a, b) + &default_worse(&cells("Method A", &COLUMNS, &a_rmse[0], &a_rmse[1])),
        ta_ms = ta * 1e3,
        tb_ms = tb * 1e3,
    ));
    figure(ctx, report, &record, &runs)
}

fn compare(a: f64, b: f64) -> String {
    format!(
        "Paper: A {PAPER_A_DEG}°, B {PAPER_B_DEG}°; here A {}°, B {}°. The absolute values depend on \
         the unpublished record, accelerometer noise and λ, so only the ordering and the size of \
         the reduction are comparable.",
        deg(a, 3),
        deg(b, 3)
    )
}

fn row(name: &str, e: &Rmse, settings: &str, method: &str) -> Vec<String> {
    vec![
        name.to_string(),
        deg(e.roll, 3),
        deg(e.pitch, 3),
        deg(attitude(e), 3),
        deg(e.yaw, 2),
        format!("`--settings {settings} --method {method}`"),
    ]
}

fn attitude_json(e: &Rmse) -> serde_json::Value {
    json!({"roll_deg": e.roll, "pitch_deg": e.pitch, "attitude_deg": attitude(e), "yaw_deg": e.yaw})
}

fn figure(ctx: &Ctx, report: &mut Report, record: &Record, runs: &[(String, Run)]) -> Result<()> {
    let mut roll = Panel::new(Axis::new("time (s)"), Axis::new("roll error (°)"));
    let mut pitch = Panel::new(Axis::new("time (s)"), Axis::new("pitch error (°)"));
    let mut yaw = Panel::new(Axis::new("time (s)"), Axis::new("yaw error (°)"));
    for (i, (name, r)) in runs.iter().enumerate() {
        let e = errors(r, record);
        let c = Colour::palette(i);
        let get = |f: fn(&dlkf_io::SampleErrors) -> f64| {
            e.iter().map(|x| f(x).to_degrees()).collect::<Vec<_>>()
        };
        let name = &name.replace('`', "");
        roll = roll.series(
            Series::line(name, &record.t, &get(|x| x.roll))
                .colour(c)
                .width(1),
        );
        pitch = pitch.series(
            Series::line(name, &record.t, &get(|x| x.pitch))
                .colour(c)
                .width(1),
        );
        yaw = yaw.series(
            Series::line(name, &record.t, &get(|x| x.yaw))
                .colour(c)
                .width(1),
        );
    }
    let fig = Figure::new("§6.2 Table 2: attitude and heading errors under magnetic disturbances")
        .panel(roll)
        .panel(pitch)
        .panel(yaw);
    report.figure(
        ctx,
        fig,
        "table2-disturbance-errors.png",
        "Table 2 record: roll, pitch and yaw errors of Methods A and B",
    )
}

/// The first row where two angle series differ in any bit (NaN = NaN when both bit patterns agree).
fn first_difference(a: &[f64], b: &[f64]) -> Option<usize> {
    a.iter()
        .zip(b)
        .position(|(x, y)| x.to_bits() != y.to_bits())
}

fn max_difference_deg(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max)
        .to_degrees()
}

/// Runs the on/off comparison and writes its section.
pub fn switch_section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let (_, file, record) = record(ctx)?;
    let toggle_every = 5_000;
    let toggle = |k: usize| (k > 0 && k % toggle_every == 0).then_some((k / toggle_every) % 2 == 0);
    let mut rows = Vec::new();
    let mut json = serde_json::Map::new();
    let mut all_equal = true;
    for preset in Preset::BOTH {
        let on = run(&mut dual(preset.settings())?, &record);
        let off = run(
            &mut dual(Settings {
                magnetic_stage: false,
                ..preset.settings()
            })?,
            &record,
        );
        let toggled = run_with(&mut dual(preset.settings())?, &record, &toggle);
        let mut equal = true;
        for (name, other) in [
            ("off from the start", &off),
            ("switched every 50 s", &toggled),
        ] {
            let diff = first_difference(&on.roll, &other.roll)
                .or(first_difference(&on.pitch, &other.pitch));
            equal &= diff.is_none();
            rows.push(vec![
                format!("A, {}", preset.label()),
                name.to_string(),
                diff.map_or("**yes**, all samples".into(), |k| {
                    format!("**no**, first at row {k}")
                }),
                deg(
                    max_difference_deg(&on.roll, &other.roll)
                        .max(max_difference_deg(&on.pitch, &other.pitch)),
                    6,
                ),
            ]);
        }
        all_equal &= equal;
        json.insert(
            preset.key().into(),
            json!({"bitwise_equal": equal, "samples": record.len()}),
        );
    }
    let b_on = run(&mut zhu(ZhuSettings::default())?, &record);
    let b_off = run(
        &mut zhu(ZhuSettings {
            base: Settings {
                magnetic_stage: false,
                ..Settings::paper()
            },
            ..ZhuSettings::default()
        })?,
        &record,
    );
    let b_diff =
        first_difference(&b_on.roll, &b_off.roll).or(first_difference(&b_on.pitch, &b_off.pitch));
    let b_max = max_difference_deg(&b_on.roll, &b_off.roll)
        .max(max_difference_deg(&b_on.pitch, &b_off.pitch));
    rows.push(vec![
        "B (Zhu), λ = 0.999".into(),
        "off from the start".into(),
        b_diff.map_or("yes, all samples".into(), |k| {
            format!("no, first at row {k}")
        }),
        deg(b_max, 6),
    ]);
    json.insert(
        "method_b".into(),
        json!({"bitwise_equal": b_diff.is_none(), "max_difference_deg": b_max}),
    );
    json.insert("method_a_bitwise_equal".into(), all_equal.into());
    report
        .summary
        .insert("magnetic_stage_switch".into(), json.into());
    report.push(&format!(
        "## 6. The switchable second stage: roll and pitch with the magnetic stage on and off\n\n\
         The record of section 3 (`{file}`, seed {seed}, {n} samples, five magnetic disturbances) \
         filtered with the magnetic stage on, off from the start (`magnetic_stage = false`), and \
         switched off and on at run time every 50 s (`set_magnetic_stage`). Roll and pitch of \
         every sample are compared **bit for bit** (`f64::to_bits`) with the run with the stage \
         on.\n\n{table}\n{verdict}\n\nRerun: `dlkf filter` with and without `--no-mag` and compare \
         the roll_deg and pitch_deg columns (`cmp` on `cut -d, -f6,7` of both outputs).\n\n",
        seed = ctx.seed,
        n = record.len(),
        table = table(&["method", "magnetic stage", "roll and pitch bit-identical to stage on", "max difference (°)"], &rows),
        verdict = if all_equal {
            "**Method A: roll and pitch are identical to the last bit** with the magnetic stage on, \
             off, or switched at run time, for both presets: the magnetometer cannot reach the \
             attitude. Method B, whose single filter couples the two vectors, does not have this \
             property."
        } else {
            "**Method A: roll and pitch are NOT bit-identical** in every run above; this is a \
             defect (the design promises that the magnetometer never changes the attitude)."
        },
    ));
    Ok(())
}
