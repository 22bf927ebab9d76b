//! §6.3.2–§6.3.3, Figures 12, 15, 17: the self-balancing vehicle, walking and stair climbing,
//! with the adaptive accelerometer covariance on and off.

use super::common::{
    angle_figure, cells, default_worse, deg, rerun_commands, rmse_json, run_variants, table,
    Column, Preset, Record, Run, Variant,
};
use super::{Ctx, Report};
use anyhow::Result;
use dlkf::{AccelAdaptation, Settings};
use dlkf_io::ZhuOptions;
use dlkf_sim::Scenario;

const SCENARIOS: [(&str, &str, &str); 3] = [
    (
        "self-balancing-vehicle",
        "12",
        "§6.3.2 self-balancing vehicle",
    ),
    ("pedestrian-walk", "15", "§6.3.3 foot-mounted walking"),
    ("pedestrian-stairs", "17", "§6.3.3 stair climbing"),
];

/// The RMSE columns of the table, in order.
const COLUMNS: [Column; 4] = [
    ("pitch RMSE", |e| e.pitch),
    ("roll RMSE", |e| e.roll),
    ("yaw RMSE", |e| e.yaw),
    ("inclination RMSE", |e| e.inclination),
];

/// JSON keys of the four configurations of [`variants`], in order.
const KEYS: [&str; 4] = [
    "paper",
    "paper_no_adaptation",
    "default",
    "default_adaptation",
];

/// The four configurations: each preset with the adaptive accelerometer covariance on and off.
fn variants(ctx: &Ctx) -> Result<Vec<Variant>> {
    let paper_off = Settings {
        accel_adaptation: None,
        ..Settings::paper()
    };
    let default_on = Settings {
        accel_adaptation: Some(AccelAdaptation::default()),
        ..Settings::default()
    };
    Ok(vec![
        Variant::preset(Preset::Paper),
        Variant {
            label: "`Settings::paper()`, adaptation off".into(),
            settings: paper_off,
            file: ctx
                .files
                .settings("paper-no-adaptation", paper_off, ZhuOptions::default())?,
        },
        Variant::preset(Preset::Default),
        Variant {
            label: "`Settings::default()`, adaptation on".into(),
            settings: default_on,
            file: ctx
                .files
                .settings("default-adaptation", default_on, ZhuOptions::default())?,
        },
    ])
}

/// Runs the experiment and writes its section.
pub fn section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let variants = variants(ctx)?;
    let mut rows = Vec::new();
    let mut json = serde_json::Map::new();
    let mut figures = Vec::new();
    let mut commands = String::new();
    let mut worse = Vec::new();
    for (name, fig, title) in SCENARIOS {
        let scenario = Scenario::builtin(name)?;
        let file = ctx.files.scenario(&scenario)?;
        let record = Record::simulate(&scenario, ctx.seed)?;
        let results = run_variants(&variants, &record)?;
        let mut per = serde_json::Map::new();
        for ((key, v), (_, e)) in KEYS.iter().zip(&variants).zip(&results) {
            rows.push(vec![
                name.to_string(),
                v.label.clone(),
                deg(e.pitch, 3),
                deg(e.roll, 3),
                deg(e.yaw, 2),
                deg(e.inclination, 3),
                format!("`--settings {}`", v.file),
            ]);
            per.insert(key.to_string(), rmse_json(e));
        }
        json.insert(name.into(), per.into());
        worse.extend(cells(name, &COLUMNS, &results[0].1, &results[2].1));
        let shown: Vec<(&str, &Run)> = [0, 2]
            .iter()
            .map(|&i| (variants[i].label.as_str(), &results[i].0))
            .collect();
        figures.push((
            angle_figure(&format!("{title} (Figure {fig})"), &record, &shown, false),
            format!("fig{fig}-{name}.png"),
            title,
        ));
        commands.push_str(&rerun_commands(
            &file,
            ctx.seed,
            name,
            &format!("{name}-est"),
            "settings/paper-no-adaptation.toml",
            "rmse_deg: pitch, roll, yaw, inclination",
        ));
    }
    report
        .summary
        .insert("vehicle_walking_stairs".into(), json.into());
    report.push(&format!(
        "## 5. §6.3.2–§6.3.3, Figures 12, 15, 17: self-balancing vehicle, walking, stair climbing\n\n\
         Scenarios `self-balancing-vehicle` (rest, start near 11 s, 8 m drive, stop near 23 s; \
         lean up to 4°, roll within 0.6°; sensor 0.3 m above the axle), `pedestrian-walk` (foot \
         mounted, 20 strides, a turn, 20 strides back; about 5 g and 450 °/s peaks, clipped by the \
         ±5 g / ±450 °/s ranges) and `pedestrian-stairs` (3 floors: 6 flights, 6 corners), seed \
         {seed}, sensors as in section 4. The paper shows only figures for these tests (no RMSE: \
         it had no reference); here the truth is known. Each preset is run with the adaptive \
         accelerometer covariance (method-notes §3) on and off: the paper preset has it on, the \
         default preset off (it low-passes the accelerometer instead). Inclination = the tilt \
         part of the BROAD error (heading removed).\n\n{table}\n{worse}\n\
         Rerun one line (here: paper preset with the adaptation off):\n\n```sh\n{commands}```\n",
        seed = ctx.seed,
        table = table(&["scenario", "settings", "pitch RMSE", "roll RMSE", "yaw RMSE", "inclination RMSE", "rerun"], &rows),
        worse = default_worse(&worse),
    ));
    for (figure, name, title) in figures {
        report.figure(
            ctx,
            figure,
            &name,
            &format!("{title}: estimated and reference pitch and roll (paper and default presets)"),
        )?;
    }
    Ok(())
}
