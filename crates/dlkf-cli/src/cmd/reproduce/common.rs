//! What every experiment shares: an in-memory record with ground truth, running a filter over it
//! exactly as `dlkf filter` does, scoring it exactly as `dlkf eval` does, the two settings
//! presets, and the settings and scenario files written next to the report so that any line of a
//! table can be rerun with `dlkf sim`, `dlkf filter` and `dlkf eval`.

use anyhow::{ensure, Context, Result};
use dlkf::{
    Dlkf, NavigationFrame, OrientationFilter, Quaternion, Settings, Vec3, Zhu, ZhuSettings,
};
use dlkf_io::{
    evaluate, sample_errors, FilterSettings, ImuSample, Orientations, Rmse, SampleErrors,
    ZhuOptions,
};
use dlkf_sim::Scenario;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// A record in memory: sensor samples, ground truth and an optional evaluation mask.
pub struct Record {
    /// Timestamps, s.
    pub t: Vec<f64>,
    /// Gyro, rad/s, body axes.
    pub gyro: Vec<Vec3<f64>>,
    /// Accelerometer (specific force as reported), m/s², body axes; `None` on rows without a
    /// reading.
    pub accel: Vec<Option<Vec3<f64>>>,
    /// Magnetometer, µT, body axes; `None` on rows without a reading.
    pub mag: Vec<Option<Vec3<f64>>>,
    /// Ground truth body → navigation; NaN where unknown.
    pub truth: Vec<Quaternion<f64>>,
    /// Evaluation mask (1 = evaluated), as `dlkf eval --mask` reads it.
    pub mask: Option<Vec<f64>>,
}

impl Record {
    /// Simulates a scenario with `seed`, the same rows `dlkf sim --scenario … --seed …` writes.
    pub fn simulate(scenario: &Scenario, seed: u64) -> Result<Self> {
        let sim = scenario
            .simulate(seed)
            .with_context(|| format!("scenario `{}`", scenario.name))?;
        let mut r = Self::with_capacity(sim.total_rows());
        for s in sim {
            let s = s.with_context(|| format!("scenario `{}`", scenario.name))?;
            r.t.push(s.t);
            r.gyro.push(s.gyro);
            r.accel.push(s.accel);
            r.mag.push(s.mag);
            r.truth.push(s.truth);
        }
        Ok(r)
    }

    /// Row `k` as the sample `dlkf filter` would read.
    pub fn sample(&self, k: usize) -> ImuSample {
        ImuSample {
            t: self.t[k],
            gyro: self.gyro[k],
            accel: self.accel[k],
            mag: self.mag[k],
        }
    }

    /// Feeds row `k` to `filter` exactly as `dlkf filter` does ([`dlkf_io::step`]).
    pub fn step(&self, filter: &mut dyn OrientationFilter<f64>, k: usize) -> dlkf_io::Used {
        dlkf_io::step(filter, &self.sample(k), k.checked_sub(1).map(|p| self.t[p]))
    }

    /// An empty record with room for `n` rows.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            t: Vec::with_capacity(n),
            gyro: Vec::with_capacity(n),
            accel: Vec::with_capacity(n),
            mag: Vec::with_capacity(n),
            truth: Vec::with_capacity(n),
            mask: None,
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// The truth as `dlkf eval` reads it from the truth file.
    fn truth_orientations(&self) -> Orientations {
        Orientations {
            file: "truth".into(),
            t: Some(self.t.clone()),
            q: self.truth.clone(),
            mask: self.mask.clone(),
            lines: None,
            first_non_unit: None,
        }
    }
}

/// The outputs of one filter run, one entry per row (NaN before initialisation).
pub struct Run {
    /// `Estimate::best_quaternion()` (canonical), as `dlkf filter` writes it.
    pub q: Vec<Quaternion<f64>>,
    /// Roll, rad.
    pub roll: Vec<f64>,
    /// Pitch, rad.
    pub pitch: Vec<f64>,
}

/// Runs `filter` over `record` the way `dlkf filter` does: the first row only initialises
/// (accelerometer, then magnetometer), every later row is one full update with `dt` from the
/// timestamps. `switch(k)` may switch the magnetic stage before row `k`.
pub fn run_with(
    filter: &mut dyn OrientationFilter<f64>,
    record: &Record,
    switch: &dyn Fn(usize) -> Option<bool>,
) -> Run {
    let n = record.len();
    let mut run = Run {
        q: Vec::with_capacity(n),
        roll: Vec::with_capacity(n),
        pitch: Vec::with_capacity(n),
    };
    let nan = Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    for k in 0..n {
        if let Some(on) = switch(k) {
            filter.set_magnetic_stage(on);
        }
        record.step(filter, k);
        match filter.estimate() {
            Some(e) => {
                run.q.push(e.best_quaternion().canonical());
                run.roll.push(e.roll());
                run.pitch.push(e.pitch());
            }
            None => {
                run.q.push(nan);
                run.roll.push(f64::NAN);
                run.pitch.push(f64::NAN);
            }
        }
    }
    run
}

/// Runs `filter` over `record` without switching the magnetic stage.
pub fn run(filter: &mut dyn OrientationFilter<f64>, record: &Record) -> Run {
    run_with(filter, record, &|_| None)
}

/// A new Method A filter.
pub fn dual(settings: Settings<f64>) -> Result<Dlkf<f64>> {
    Dlkf::new(settings).map_err(|e| anyhow::anyhow!("Method A settings: {e}"))
}

/// A new Method B filter.
pub fn zhu(settings: ZhuSettings<f64>) -> Result<Zhu<f64>> {
    Zhu::new(settings).map_err(|e| anyhow::anyhow!("Method B settings: {e}"))
}

/// Runs Method A with `settings` over `record`.
pub fn run_dual(settings: Settings<f64>, record: &Record) -> Result<Run> {
    Ok(run(&mut dual(settings)?, record))
}

/// The RMSEs of `run` against the record's truth, computed by `dlkf eval`'s code.
pub fn rmse(run: &Run, record: &Record) -> Result<Rmse> {
    let est = Orientations {
        file: "estimate".into(),
        t: Some(record.t.clone()),
        q: run.q.clone(),
        mask: None,
        lines: None,
        first_non_unit: None,
    };
    Ok(evaluate(&est, &record.truth_orientations())?.0)
}

/// Per-row errors (rad) of `run` against the truth (NaN before initialisation or without truth).
pub fn errors(run: &Run, record: &Record) -> Vec<SampleErrors> {
    run.q
        .iter()
        .zip(&record.truth)
        .map(|(e, t)| sample_errors(e, t))
        .collect()
}

/// The two settings presets of the core crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// `Settings::paper()`: the paper's filter.
    Paper,
    /// `Settings::default()`: the paper plus the extensions.
    Default,
}

impl Preset {
    /// Both presets, paper first.
    pub const BOTH: [Preset; 2] = [Preset::Paper, Preset::Default];

    /// The preset's settings in NED.
    pub fn settings(self) -> Settings<f64> {
        match self {
            Self::Paper => Settings::paper(),
            Self::Default => Settings::default(),
        }
    }

    /// Short key for file names and JSON.
    pub fn key(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Default => "default",
        }
    }

    /// The Rust expression, for the report.
    pub fn label(self) -> &'static str {
        match self {
            Self::Paper => "`Settings::paper()`",
            Self::Default => "`Settings::default()`",
        }
    }
}

/// The settings in `frame`.
pub fn in_frame(mut s: Settings<f64>, frame: NavigationFrame) -> Settings<f64> {
    s.frame = frame;
    s
}

/// Where the output files go and how they are named in the report. Every file is staged (a
/// temporary file next to its destination) and moved into place only by [`Files::commit`], when
/// the whole report is ready; if the command fails first, none of them replaces an earlier
/// report's file, and the directories it created are removed again.
pub struct Files {
    out: PathBuf,
    /// Directories this run created (removed on failure when still empty), deepest last.
    created: Vec<PathBuf>,
    /// The outputs written to their temporary files, to be moved into place.
    staged: RefCell<Vec<dlkf_io::TempPath>>,
}

impl Files {
    /// Creates `out` (with its missing parents), `out/settings` and `out/scenarios`.
    pub fn new(out: &Path) -> Result<Self> {
        // the missing ancestors of `out`, outermost first, then `out` and its two folders
        let mut created: Vec<PathBuf> = out
            .ancestors()
            .skip(1)
            .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
            .map(Path::to_path_buf)
            .collect();
        created.reverse();
        created.extend([
            out.to_path_buf(),
            out.join("settings"),
            out.join("scenarios"),
        ]);
        created.retain(|d| !d.is_dir());
        for d in &created {
            std::fs::create_dir_all(d)
                .with_context(|| format!("{}: cannot create directory", d.display()))?;
        }
        Ok(Self {
            out: out.to_path_buf(),
            created,
            staged: RefCell::new(Vec::new()),
        })
    }

    /// The path of `rel` in the output directory.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.out.join(rel)
    }

    /// Stages `text` as `out/rel`.
    pub fn write(&self, rel: &str, text: &str) -> Result<()> {
        self.stage(dlkf_io::staged_file(&self.path(rel), text.as_bytes())?);
        Ok(())
    }

    /// Stages an output written to its temporary file (a figure:
    /// [`crate::figure::Figure::render`]).
    pub fn stage(&self, output: dlkf_io::TempPath) {
        self.staged.borrow_mut().push(output);
    }

    /// Moves every staged file into place (and keeps the directories).
    pub fn commit(mut self) -> Result<()> {
        self.created.clear();
        for staged in self.staged.take() {
            staged.persist()?;
        }
        Ok(())
    }

    /// Stages a settings file (Method A settings, and the Method B options) that
    /// `dlkf filter --settings` reads back into exactly these values; returns its path relative
    /// to the report.
    pub fn settings(&self, name: &str, settings: Settings<f64>, zhu: ZhuOptions) -> Result<String> {
        let rel = format!("settings/{name}.toml");
        let fs = FilterSettings { settings, zhu };
        let text = format!(
            "# Written by `dlkf reproduce`; read with `dlkf filter --settings THIS_FILE`.\n{}",
            dlkf_io::settings_toml(&fs)
        );
        let back = FilterSettings::parse(&text, &rel)?;
        ensure!(
            back == fs,
            "{rel}: the written settings file does not read back into the same settings"
        );
        self.write(&rel, &text)?;
        Ok(rel)
    }

    /// Stages a scenario file that `dlkf sim --scenario` reads back into exactly this scenario;
    /// returns its path relative to the report.
    pub fn scenario(&self, scenario: &Scenario) -> Result<String> {
        let rel = format!("scenarios/{}.toml", scenario.name);
        let text = toml::to_string(scenario)
            .with_context(|| format!("{rel}: cannot serialise the scenario"))?;
        let back = Scenario::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{rel}: {e}"))?;
        ensure!(
            back == *scenario,
            "{rel}: the written scenario does not read back into the same scenario"
        );
        self.write(&rel, &text)?;
        Ok(rel)
    }
}

impl Drop for Files {
    /// After a failure: the staged files are dropped (their temporary files removed), then the
    /// directories this run created, if nothing else is in them.
    fn drop(&mut self) {
        self.staged.get_mut().clear();
        for d in self.created.iter().rev() {
            let _ = std::fs::remove_dir(d); // fails, as it should, when not empty
        }
    }
}

/// Degrees with a fixed number of decimals, or "–" for NaN.
pub fn deg(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "–".into()
    }
}

/// A Markdown table from a header and rows.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s
}

/// The RMSEs in degrees as JSON.
pub fn rmse_json(r: &Rmse) -> serde_json::Value {
    serde_json::json!({
        "samples": r.samples,
        "roll_deg": r.roll, "pitch_deg": r.pitch, "yaw_deg": r.yaw,
        "total_deg": r.total, "heading_deg": r.heading, "inclination_deg": r.inclination,
    })
}

/// Every `step`-th element, for plotting long records.
pub fn thin<T: Copy>(v: &[T], max_points: usize) -> Vec<T> {
    let step = v.len().div_ceil(max_points.max(1)).max(1);
    v.iter().step_by(step).copied().collect()
}

/// One filter configuration of an experiment: its label, settings and settings file.
pub struct Variant {
    /// Label for tables and legends.
    pub label: String,
    /// The settings.
    pub settings: Settings<f64>,
    /// The settings file, relative to the report.
    pub file: String,
}

impl Variant {
    /// A preset, with the settings file written by [`super::run`].
    pub fn preset(p: Preset) -> Self {
        Self {
            label: p.label().to_string(),
            settings: p.settings(),
            file: format!("settings/{}.toml", p.key()),
        }
    }
}

/// The run and its RMSEs for each variant.
pub fn run_variants(variants: &[Variant], record: &Record) -> Result<Vec<(Run, Rmse)>> {
    variants
        .iter()
        .map(|v| {
            let r = run_dual(v.settings, record)?;
            let e = rmse(&r, record)?;
            Ok((r, e))
        })
        .collect()
}

/// Picks one angle (rad) out of a set of Euler angles.
type AngleOf = fn(&dlkf::EulerAngles<f64>) -> f64;

/// A figure with one panel per angle (`names`: roll, pitch, yaw), the truth in black and each
/// run in a palette colour.
pub fn angle_figure(
    title: &str,
    record: &Record,
    runs: &[(&str, &Run)],
    with_yaw: bool,
) -> crate::figure::Figure {
    use crate::figure::{Axis, Colour, Figure, Legend, Panel, Series};
    let truth: Vec<dlkf::EulerAngles<f64>> = record.truth.iter().map(|q| q.to_euler()).collect();
    let mut fig = Figure::new(title);
    let angles: [(&str, AngleOf); 3] = [
        ("pitch (°)", |e| e.pitch),
        ("roll (°)", |e| e.roll),
        ("yaw (°)", |e| e.yaw),
    ];
    for (axis, get) in angles.iter().take(if with_yaw { 3 } else { 2 }) {
        let t: Vec<f64> = truth.iter().map(|e| get(e).to_degrees()).collect();
        let mut panel = Panel::new(Axis::new("time (s)"), Axis::new(axis))
            .legend(Legend::UpperLeft)
            .series(
                Series::line("reference", &record.t, &t)
                    .colour(Colour::BLACK)
                    .width(3),
            );
        for (i, (name, r)) in runs.iter().enumerate() {
            let y: Vec<f64> =
                r.q.iter()
                    .map(|q| get(&q.to_euler()).to_degrees())
                    .collect();
            panel = panel.series(
                Series::line(&name.replace('`', ""), &record.t, &y)
                    .colour(Colour::palette(i))
                    .width(1),
            );
        }
        fig = fig.panel(panel);
    }
    fig
}

/// How the default preset compares with the paper preset on the simulated paper scenarios.
pub const DEFAULT_VS_PAPER: &str = "### Default and paper preset on the simulations\n\n\
`Settings::default()` is chosen once for real recordings (section 7); these simulations' sensors \
have exactly the noise the paper preset assumes. The default uses the paper's gyro noise density, \
and its accelerometer low-pass stands aside (`accel_consistency`) whenever the samples agree with \
the predicted gravity within their noise, so on smooth motions it runs as the paper's filter does. \
Under each table below, every cell (every column shown, compared to four decimals) where the \
default is worse than the paper preset is listed with the difference. These are one seed; \
`crates/dlkf-sim/tests/default_vs_paper.rs` checks every built-in scenario over four seeds (roll, \
pitch and heading RMSE of the default within 10 % + 0.002° of the paper preset's, mean over the \
seeds).\n\n";

/// One cell of a table compared between the presets: what it is, the paper preset's value and
/// the default's (degrees).
pub type Cell = (String, f64, f64);

/// A column of an RMSE table: its name and its value in an [`Rmse`].
pub type Column = (&'static str, fn(&Rmse) -> f64);

/// The cells of one table row pair (`what`, paper preset `paper`, default `default`), one per
/// column.
pub fn cells(what: &str, columns: &[Column], paper: &Rmse, default: &Rmse) -> Vec<Cell> {
    columns
        .iter()
        .map(|(name, get)| (format!("{what} {name}"), get(paper), get(default)))
        .collect()
}

/// A note listing every cell where `Settings::default()` is worse than `Settings::paper()` on a
/// simulated paper scenario, by how much (to five decimals), compared to four decimals (so a
/// difference that shows in the fourth decimal is listed); it says so when there is none.
pub fn default_worse(items: &[Cell]) -> String {
    let worse: Vec<String> = items
        .iter()
        .filter(|(_, p, d)| deg(*d, 4) != deg(*p, 4) && d > p)
        .map(|(what, p, d)| {
            format!(
                "{what} {}° against {}° ({:+.5}°)",
                deg(*d, 4),
                deg(*p, 4),
                d - p
            )
        })
        .collect();
    if worse.is_empty() {
        return format!(
            "\n`Settings::default()` is nowhere worse than `Settings::paper()` in this table (all \
             {} compared cells, to four decimals).\n",
            items.len()
        );
    }
    format!(
        "\n**`Settings::default()` is worse than `Settings::paper()` in {} of the {} compared \
         cells** (default against paper preset, to four decimals): {}. See \"Default and paper \
         preset on the simulations\" at the top of the report.\n",
        worse.len(),
        items.len(),
        worse.join("; ")
    )
}

/// The `dlkf eval` command that prints the figures of a table line to the report's precision:
/// `--json`, with the fields named in a comment (`eval`'s table rounds to 2 decimals).
pub fn eval_command(estimate: &str, truth: &str, fields: &str) -> String {
    format!("dlkf eval --estimate {estimate} --truth {truth} --json   # {fields}\n")
}

/// The commands that rerun one table line: simulate scenario `file` with `seed` into
/// `{name}.csv`, filter it with `settings` into `{estimate}.csv` and evaluate it
/// ([`eval_command`], naming `fields`).
pub fn rerun_commands(
    file: &str,
    seed: u64,
    name: &str,
    estimate: &str,
    settings: &str,
    fields: &str,
) -> String {
    format!(
        "dlkf sim --scenario {file} --seed {seed} -o {name}.csv\n\
         dlkf filter -i {name}.csv -o {estimate}.csv --settings {settings}\n{}",
        eval_command(&format!("{estimate}.csv"), &format!("{name}.csv"), fields)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every worse cell is listed, even one that shows only in the fourth decimal; equal cells,
    /// better cells and differences below the fourth decimal are not.
    #[test]
    fn default_worse_lists_every_worse_cell() {
        let cells: Vec<Cell> = vec![
            ("a yaw RMSE".into(), 0.0738, 0.0819),
            ("a roll RMSE".into(), 0.0210, 0.0221),
            ("b pitch RMSE".into(), 0.01500, 0.01501),
            ("b roll RMSE".into(), 0.0300, 0.0200),
            ("c pitch RMSE".into(), 0.5, 0.5),
        ];
        let note = default_worse(&cells);
        assert!(note.contains("in 2 of the 5 compared cells"), "{note}");
        assert!(
            note.contains("a yaw RMSE 0.0819° against 0.0738° (+0.00810°)"),
            "{note}"
        );
        assert!(
            note.contains("a roll RMSE 0.0221° against 0.0210° (+0.00110°)"),
            "{note}"
        );
        assert!(
            !note.contains("b pitch") && !note.contains("b roll"),
            "{note}"
        );
        let none = default_worse(&cells[2..]);
        assert!(none.contains("nowhere worse"), "{none}");
        assert!(none.contains("all 3 compared cells"), "{none}");
    }

    /// One cell per column, named by the row and the column.
    #[test]
    fn cells_cover_every_column() {
        let r = |v: f64| Rmse {
            samples: 1,
            unestimated: 0,
            roll: v,
            pitch: 2.0 * v,
            yaw: f64::NAN,
            total: f64::NAN,
            heading: f64::NAN,
            inclination: f64::NAN,
        };
        let columns: [Column; 2] = [("roll RMSE", |e| e.roll), ("pitch RMSE", |e| e.pitch)];
        let c = cells("walk", &columns, &r(1.0), &r(3.0));
        assert_eq!(
            c,
            vec![
                ("walk roll RMSE".to_string(), 1.0, 3.0),
                ("walk pitch RMSE".to_string(), 2.0, 6.0)
            ]
        );
    }
}
