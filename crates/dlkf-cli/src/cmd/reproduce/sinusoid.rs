//! §4, Figures 3–5: the sinusoidal pitch trajectory with the gyro corrupted by Table 1 Models
//! 1, 2 and 3, filtered with both presets.

use super::common::{
    default_worse, deg, errors, rerun_commands, rmse, run_dual, table, Cell, Preset, Record,
};
use super::{Ctx, Report};
use crate::figure::{Axis, Colour, Figure, Panel, Series};
use anyhow::Result;
use dlkf_sim::error_models::{ErrorModel, ErrorTerm, Table1Model};
use dlkf_sim::sensors::TermSpec;
use dlkf_sim::Scenario;
use serde_json::json;

const MODELS: [(Table1Model, &str, &str); 3] = [
    (Table1Model::Model1, "model1", "Model 1 (white noise)"),
    (Table1Model::Model2, "model2", "Model 2 (one GM)"),
    (Table1Model::Model3, "model3", "Model 3 (three GM)"),
];

/// One model × preset result: mean absolute and RMS pitch error, degrees.
struct Outcome {
    mae: f64,
    rmse: f64,
    /// Pitch error over time, degrees.
    error: Vec<f64>,
}

fn outcome(preset: Preset, record: &Record) -> Result<(Outcome, Vec<f64>)> {
    let run = run_dual(preset.settings(), record)?;
    let error: Vec<f64> = errors(&run, record)
        .iter()
        .map(|e| e.pitch.to_degrees())
        .collect();
    let finite: Vec<f64> = error.iter().copied().filter(|e| e.is_finite()).collect();
    let mae = finite.iter().map(|e| e.abs()).sum::<f64>() / finite.len().max(1) as f64;
    let pitch = run.pitch.iter().map(|p| p.to_degrees()).collect();
    Ok((
        Outcome {
            mae,
            rmse: rmse(&run, record)?.pitch,
            error,
        },
        pitch,
    ))
}

/// Runs the experiment and writes its section.
pub fn section(ctx: &Ctx, report: &mut Report) -> Result<()> {
    let base = Scenario::builtin("paper-sinusoidal-pitch")?;
    let mut rows = Vec::new();
    let mut json = serde_json::Map::new();
    let mut results = Vec::new();
    let mut commands = String::new();
    let mut time = Vec::new();
    let mut truth_pitch = Vec::new();
    let mut estimated = Vec::new();
    let mut first: Option<Record> = None;
    let mut shared = true;
    for (model, key, label) in MODELS {
        let mut scenario = base.clone();
        scenario.name = format!("paper-sinusoidal-pitch-{key}");
        scenario.gyro.errors.noise = vec![TermSpec::Table1 { model }];
        let file = ctx.files.scenario(&scenario)?;
        let record = Record::simulate(&scenario, ctx.seed)?;
        if time.is_empty() {
            time = record.t.clone();
            truth_pitch = record
                .truth
                .iter()
                .map(|q| q.to_euler().pitch.to_degrees())
                .collect();
        }
        let mut per_preset = serde_json::Map::new();
        for preset in Preset::BOTH {
            let (o, pitch) = outcome(preset, &record)?;
            if model == Table1Model::Model1 && preset == Preset::Paper {
                estimated = pitch;
            }
            rows.push(vec![
                label.to_string(),
                preset.label().to_string(),
                deg(o.mae, 4),
                deg(o.rmse, 4),
            ]);
            per_preset.insert(
                preset.key().into(),
                json!({"pitch_mae_deg": o.mae, "pitch_rmse_deg": o.rmse}),
            );
            results.push((key, preset, o));
        }
        json.insert(key.into(), per_preset.into());
        commands.push_str(&rerun_commands(
            &file,
            ctx.seed,
            key,
            &format!("{key}-paper"),
            "settings/paper.toml",
            "pitch RMSE: rmse_deg.pitch",
        ));
        match &first {
            None => first = Some(record),
            Some(f) => shared &= same_accel_and_mag(f, &record),
        }
    }
    let verdict = verdict(&results, shared) + &default_worse(&worse_cells(&results));
    report
        .summary
        .insert("sinusoidal_pitch".into(), json.into());
    report.push(&format!(
        "## 1. §4, Figures 3–5: sinusoidal pitch with the gyro noise of Table 1 Models 1–3\n\n\
         Scenario `paper-sinusoidal-pitch` (pitch = 90°·sin(0.2 t), roll = yaw = 0, 100 Hz, \
         157.08 s = 5 periods, {n} samples; accelerometer 200 µg/√Hz, magnetometer 0.5 µT) with \
         the gyro noise replaced by Table 1 Model 1, 2 or 3 (`scenarios/paper-sinusoidal-pitch-model*.toml`), \
         seed {seed}. Each record is filtered with both presets; the pitch error is the ZYX pitch \
         of the estimate minus the true one over all samples (roll and yaw are undefined at ±90°).\n\n{table}\n\
         {verdict}\n\nRerun (paper preset; use `settings/default.toml` for the other preset):\n\n```sh\n{commands}```\n\n\
         `dlkf eval` does not print the mean absolute pitch error: it is the mean over all rows \
         with an estimate of |pitch of the estimate − pitch of the truth| (ZYX Euler pitch from \
         the quaternions, the per-row error whose RMSE is eval's `rmse_deg.pitch`), i.e. the mean \
         of |`pitch_deg` of `model1-paper.csv` − `pitch_deg` of `model1.csv`| row by row, to the \
         files' rounding.\n",
        n = time.len(),
        seed = ctx.seed,
        table = table(&["gyro noise", "settings", "mean abs. pitch error", "pitch RMSE"], &rows),
    ));
    figures(ctx, report, &time, &truth_pitch, &estimated, &results)
}

/// `true` when the two records have bit-identical accelerometer and magnetometer columns.
fn same_accel_and_mag(a: &Record, b: &Record) -> bool {
    let bits = |v: &Option<dlkf::Vec3<f64>>| v.map(|v| v.map(f64::to_bits));
    let column = |r: &Record| r.accel.iter().chain(&r.mag).map(bits).collect::<Vec<_>>();
    column(a) == column(b)
}

/// `f` of the outcome of model `key` with `preset`; NaN when there is none.
fn value(
    results: &[(&str, Preset, Outcome)],
    key: &str,
    preset: Preset,
    f: fn(&Outcome) -> f64,
) -> f64 {
    results
        .iter()
        .find(|r| r.0 == key && r.1 == preset)
        .map_or(f64::NAN, |r| f(&r.2))
}

/// A column of the table: its header and its value in an [`Outcome`].
type OutcomeColumn = (&'static str, fn(&Outcome) -> f64);

/// The table's two error columns.
const COLUMNS: [OutcomeColumn; 2] = [
    ("mean abs. pitch error", |o| o.mae),
    ("pitch RMSE", |o| o.rmse),
];

/// Both columns of the table (mean absolute and RMS pitch error) for every model, paper preset
/// against default.
fn worse_cells(results: &[(&str, Preset, Outcome)]) -> Vec<Cell> {
    MODELS
        .iter()
        .flat_map(|(_, key, label)| {
            COLUMNS.map(|(name, f)| {
                (
                    format!("{label}, {name}"),
                    value(results, key, Preset::Paper, f),
                    value(results, key, Preset::Default, f),
                )
            })
        })
        .collect()
}

/// The gyro noise power at frequencies well below the sample rate, per sample in (rad/s)²:
/// `σ²` of a white term, `σ_e²/(1 − φ)²` of an AR(1) term (its spectral density at zero);
/// `None` for a model with any other term.
fn low_frequency_power(model: &ErrorModel) -> Option<f64> {
    model
        .terms
        .iter()
        .map(|t| match *t {
            ErrorTerm::White { sigma } => Some(sigma * sigma),
            ErrorTerm::Ar1 {
                phi,
                innovation_variance,
            } => Some(innovation_variance / ((1.0 - phi) * (1.0 - phi))),
            _ => None,
        })
        .sum()
}

/// How the three records differ, stated from the run: `shared` tells whether their
/// accelerometer and magnetometer columns came out bit-identical.
fn how_records_differ(shared: bool) -> String {
    let aux = if shared {
        "The three records share the seed and the scenario except for the gyro noise: their \
         accelerometer and magnetometer columns are bit-identical (compared here bit for bit), so \
         only the gyro noise differs."
    } else {
        "The three records share the seed, but their accelerometer or magnetometer columns \
         differ (compared here bit for bit)."
    };
    let power = |m| low_frequency_power(&ErrorModel::table1(m)).unwrap_or(f64::NAN);
    let ratio = power(Table1Model::Model2) / power(Table1Model::Model1);
    format!(
        "{aux} Model 2's Gauss–Markov term is driven by the same sequence of normal draws as \
         Model 1's white noise, offset by one sample (the simulator's first draw starts the AR(1) \
         state), so Model 2's gyro noise is Model 1's passed through the AR(1) recursion: the two \
         pitch-error curves nearly coincide (Figure 4) and Model 2's excess over Model 1 is \
         systematic, not run-to-run scatter. Its source is Model 2's larger low-frequency noise \
         power, {ratio:.3} times Model 1's (σ_e²/(1 − φ)² against σ² with Table 1's values), which \
         is what the integrated attitude sees. Model 3 draws three values per sample, so its gyro \
         noise is a different realisation: its difference from Model 1 combines its slow \
         bias-like components with run-to-run scatter (rerun with another `--seed` to see the \
         scatter).\n"
    )
}

/// The paper's claim, checked: white noise best, Gauss–Markov close to it.
fn verdict(results: &[(&str, Preset, Outcome)], shared: bool) -> String {
    let mut out = String::new();
    for preset in Preset::BOTH {
        let mae = |k: &str| value(results, k, preset, |o| o.mae);
        let (m1, m2, m3) = (mae("model1"), mae("model2"), mae("model3"));
        let best = m1 <= m2 && m1 <= m3;
        out.push_str(&format!(
            "- {}: Model 1 (white noise) {} the smallest mean absolute error ({} vs {} and {}); \
             Model 2 differs from it by {:+.1} %, Model 3 by {:+.1} %.\n",
            preset.label(),
            if best { "gives" } else { "does **not** give" },
            deg(m1, 4),
            deg(m2, 4),
            deg(m3, 4),
            100.0 * (m2 / m1 - 1.0),
            100.0 * (m3 / m1 - 1.0),
        ));
    }
    format!(
        "The paper's claim is that white noise gives the best estimate and the Gauss–Markov model \
         is close to it:\n\n{out}\n{}",
        how_records_differ(shared)
    )
}

fn figures(
    ctx: &Ctx,
    report: &mut Report,
    t: &[f64],
    truth: &[f64],
    estimate: &[f64],
    results: &[(&str, Preset, Outcome)],
) -> Result<()> {
    let fig3 = Figure::new("§4 Figure 3: assumed trajectory, pitch = 90°·sin(0.2 t)").panel(
        Panel::new(Axis::new("time (s)"), Axis::new("pitch (°)"))
            .series(Series::line("true pitch", t, truth).colour(Colour::BLACK))
            .series(Series::dashed(
                "estimate (Model 1, paper preset)",
                t,
                estimate,
            )),
    );
    report.figure(
        ctx,
        fig3,
        "fig3-trajectory.png",
        "Figure 3: the simulated sinusoidal pitch trajectory and the estimate",
    )?;
    let mut fig4 = Figure::new("§4 Figure 4: pitch error over time, Table 1 Models 1–3");
    let mut fig5 = Figure::new("§4 Figure 5: absolute pitch error, Table 1 Models 1–3");
    for preset in Preset::BOTH {
        let mut p4 =
            Panel::new(Axis::new("time (s)"), Axis::new("pitch error (°)")).title(preset.label());
        let mut p5 =
            Panel::new(Axis::new("time (s)"), Axis::new("|pitch error| (°)")).title(preset.label());
        // Model 3 first, then Model 2 wide and Model 1 thin on top: Models 1 and 2 nearly
        // coincide, and in the palette's order Model 2 would hide Model 1
        for (model, _, o) in results.iter().filter(|r| r.1 == preset).rev() {
            let abs: Vec<f64> = o.error.iter().map(|e| e.abs()).collect();
            p4 = p4.series(error_series(model, t, &o.error));
            p5 = p5.series(error_series(model, t, &abs));
        }
        fig4 = fig4.panel(p4);
        fig5 = fig5.panel(p5);
    }
    report.figure(
        ctx,
        fig4,
        "fig4-pitch-error.png",
        "Figure 4: pitch error over time for the three gyro noise models (Model 1 thin, on top of \
         the wider Model 2, whose curve it nearly covers)",
    )?;
    report.figure(
        ctx,
        fig5,
        "fig5-abs-pitch-error.png",
        "Figure 5: absolute pitch error for the three gyro noise models (drawn as in Figure 4)",
    )
}

/// One model's pitch-error curve for Figures 4 and 5: Model 2 drawn wide, so that Model 1's
/// thin curve, drawn over it, stays visible where the two coincide.
fn error_series(model: &str, t: &[f64], y: &[f64]) -> Series {
    let (i, (_, key, label)) = MODELS
        .iter()
        .enumerate()
        .find(|(_, m)| m.1 == model)
        .map_or((0, MODELS[0]), |(i, m)| (i, *m));
    let (name, width) = match key {
        "model1" => (format!("{label}, thin"), 1),
        "model2" => (format!("{label}, wide, under Model 1"), 3),
        _ => (label.to_string(), 1),
    };
    Series::line(&name, t, y)
        .colour(Colour::palette(i))
        .width(width)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Model 2's low-frequency power against Model 1's, from Table 1: σ_e²/(1 − φ)² over σ².
    #[test]
    fn low_frequency_power_of_table1_models() {
        let power = |m| low_frequency_power(&ErrorModel::table1(m));
        let m1 = power(Table1Model::Model1).unwrap();
        let m2 = power(Table1Model::Model2).unwrap();
        assert!((m1 - 4.654064e-6).abs() < 1e-15, "{m1}");
        let expected = 4.653360e-6 / ((1.0 - 5.342647e-2) * (1.0 - 5.342647e-2));
        assert!((m2 / expected - 1.0).abs() < 1e-9, "{m2}");
        let flicker = ErrorModel::new(vec![ErrorTerm::Flicker {
            bias_instability: 1e-4,
        }]);
        assert_eq!(low_frequency_power(&flicker), None);
    }
}
