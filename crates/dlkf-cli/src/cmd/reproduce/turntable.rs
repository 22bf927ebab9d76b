//! §6.3.1, Table 3 and Figures 9–10: the turntable's static steps and dynamic motion.

use super::common::{
    angle_figure, cells, default_worse, deg, rerun_commands, rmse_json, run_variants, table,
    Column, Preset, Record, Variant,
};
use super::{Ctx, Report};
use anyhow::Result;
use dlkf_sim::Scenario;

/// The RMSE columns of the table, in order.
const COLUMNS: [Column; 3] = [
    ("pitch RMSE", |e| e.pitch),
    ("roll RMSE", |e| e.roll),
    ("yaw RMSE", |e| e.yaw),
];

/// The paper's Table 3: (test, scenario, pitch, roll, yaw RMSE in degrees, figure).
const TABLE3: [(&str, &str, [f64; 3], &str); 2] = [
    ("static", "turntable-static", [0.045, 0.064, 0.352], "9"),
    ("dynamic", "turntable-dynamic", [0.301, 0.386, 0.845], "10"),
];

/// Runs the experiment and writes its section.
pub fn section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let variants: Vec<Variant> = Preset::BOTH.map(Variant::preset).into();
    let mut rows = Vec::new();
    let mut json = serde_json::Map::new();
    let mut notes = String::new();
    let mut figures = Vec::new();
    let mut worse = Vec::new();
    for (test, name, paper, fig) in TABLE3 {
        let scenario = Scenario::builtin(name)?;
        let file = ctx.files.scenario(&scenario)?;
        let record = Record::simulate(&scenario, ctx.seed)?;
        let results = run_variants(&variants, &record)?;
        rows.push(vec![
            test.to_string(),
            "paper, Table 3".into(),
            format!("{}", paper[0]),
            format!("{}", paper[1]),
            format!("{}", paper[2]),
        ]);
        let mut per = serde_json::Map::new();
        for ((preset, v), (_, e)) in Preset::BOTH.iter().zip(&variants).zip(&results) {
            rows.push(vec![
                test.to_string(),
                format!("dlkf, {}", v.label),
                deg(e.pitch, 3),
                deg(e.roll, 3),
                deg(e.yaw, 3),
            ]);
            let got = [e.pitch, e.roll, e.yaw];
            for (axis, (g, p)) in ["pitch", "roll", "yaw"].iter().zip(got.iter().zip(paper)) {
                if g > &p {
                    notes.push_str(&format!(
                        "- {test}, {}: {axis} RMSE {}° is above the paper's {p}°.\n",
                        v.label,
                        deg(*g, 3)
                    ));
                }
            }
            per.insert(preset.key().into(), rmse_json(e));
        }
        json.insert(test.into(), per.into());
        worse.extend(cells(test, &COLUMNS, &results[0].1, &results[1].1));
        let runs: Vec<(&str, &super::common::Run)> = variants
            .iter()
            .zip(&results)
            .map(|(v, r)| (v.label.as_str(), &r.0))
            .collect();
        let figure = angle_figure(
            &format!("§6.3.1 Figure {fig}: turntable, {test} test"),
            &record,
            &runs,
            true,
        );
        figures.push((figure, format!("fig{fig}-turntable-{test}.png"), file, test));
    }
    report.summary.insert("turntable".into(), json.into());
    let only_default =
        !notes.is_empty() && notes.lines().all(|l| l.contains("Settings::default()"));
    let notes = if notes.is_empty() {
        "Every dlkf RMSE is at or below the paper's.".to_string()
    } else if only_default {
        format!(
            "Where dlkf does not reach the paper's figure:\n\n{notes}\nOnly `Settings::default()` \
             misses a figure; `Settings::paper()`, the paper's filter, reaches all of them. The \
             scenarios were not tuned to match."
        )
    } else {
        format!(
            "Where dlkf does not reach the paper's figure:\n\n{notes}\nThe paper's turntable \
             motion (\"pre-set motions\"), its sensor noise beyond the gyro and its reference \
             accuracy are not published; the scenarios are reconstructions (method-notes §7), so \
             differences of this size say more about the scenario than about the filter. The \
             scenarios were not tuned to match."
        )
    };
    let notes = notes + &default_worse(&worse);
    let commands: String = figures
        .iter()
        .map(|(_, _, file, test)| {
            rerun_commands(
                file,
                ctx.seed,
                test,
                &format!("{test}-est"),
                "settings/paper.toml",
                "rmse_deg: pitch, roll, yaw",
            )
        })
        .collect();
    report.push(&format!(
        "## 4. §6.3.1, Table 3, Figures 9–10: turntable tests\n\n\
         Scenarios `turntable-static` (pitch, then roll, stepped −80°…80° in 10° steps, then \
         heading 0°…90°; 5 s holds, 10 °/s moves) and `turntable-dynamic` (sinusoids on all three \
         axes, 120 s), seed {seed}, with the noise of a low-cost MEMS IMU: gyro Table 1 Model 3 \
         (0.74 °/√h white part plus slow bias-like terms), accelerometer 200 µg/√Hz, magnetometer \
         0.5 µT, ranges ±450 °/s, ±5 g, ±80 µT. RMSE over all samples of the ZYX Euler angle \
         differences.\n\n{table}\n{notes}\n\nRerun (use `settings/default.toml` for the other preset):\n\n```sh\n{commands}```\n",
        seed = ctx.seed,
        table = table(&["test", "source", "pitch RMSE", "roll RMSE", "yaw RMSE"], &rows),
    ));
    for (figure, name, _, test) in figures {
        report.figure(
            ctx,
            figure,
            &name,
            &format!("Turntable {test} test: estimated and reference pitch, roll and yaw"),
        )?;
    }
    Ok(())
}
