//! `dlkf reproduce`: the paper's experiments end to end, written as `DIR/report.md` with PNG
//! figures beside it and `DIR/summary.json` with the key numbers.
//!
//! One file per experiment in `reproduce/`; `docs/reproduce.md` describes each and how to rerun
//! any line of a table with `dlkf sim`, `dlkf filter` and `dlkf eval` (the settings and scenario
//! files used are written to `DIR/settings/` and `DIR/scenarios/`).

mod broad;
mod common;
mod disturbance;
mod field;
mod noise_id;
mod sinusoid;
mod turntable;

use anyhow::{Context, Result};
use common::Files;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `dlkf reproduce`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Writes DIR/report.md (tables and how each number was produced), PNG figures \
beside it, DIR/summary.json (the key numbers), and the settings and scenario files used \
(DIR/settings/, DIR/scenarios/) so that any line can be rerun with `dlkf sim`, `dlkf filter` and \
`dlkf eval`. Real data: the BROAD trials of --data, else ../shared/data/broad relative to the \
repository root when present (not with --quick), else the trials shipped in crates/dlkf-cli/data/broad."
)]
pub struct Args {
    /// Output directory (created if needed; files in it are replaced).
    #[arg(long, default_value = "reproduce-out")]
    pub out: PathBuf,
    /// The shortened version for CI: shorter noise record, 3 timing runs, shipped BROAD trials only.
    #[arg(long)]
    pub quick: bool,
    /// Directory of BROAD trials (`NN_<name>.csv.gz`) instead of the automatic choice.
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Random seed of every simulation (the seed `dlkf sim --seed` takes).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// What every experiment needs.
pub struct Ctx {
    /// Output directory.
    pub out: PathBuf,
    /// Shortened run.
    pub quick: bool,
    /// Simulation seed.
    pub seed: u64,
    /// Rerun files.
    pub files: Files,
    /// Progress display.
    pub bar: ProgressBar,
}

impl Ctx {
    /// Shows what is running now.
    pub fn status(&self, what: &str) {
        self.bar.set_message(what.to_string());
    }
}

/// The report being assembled: Markdown, figures (relative paths) and the JSON summary.
#[derive(Default)]
pub struct Report {
    /// Markdown text.
    pub md: String,
    /// PNG files referenced by the report, relative to it.
    pub figures: Vec<String>,
    /// Key numbers.
    pub summary: serde_json::Map<String, serde_json::Value>,
}

impl Report {
    /// Appends Markdown.
    pub fn push(&mut self, text: &str) {
        self.md.push_str(text);
    }

    /// Saves `figure` as `DIR/name` and references it in the report with `caption`.
    pub fn figure(
        &mut self,
        ctx: &Ctx,
        figure: crate::figure::Figure,
        name: &str,
        caption: &str,
    ) -> Result<()> {
        ctx.files.stage(figure.render(&ctx.files.path(name))?);
        self.md
            .push_str(&format!("\n![{caption}]({name})\n\n*{caption}*\n\n"));
        self.figures.push(name.to_string());
        Ok(())
    }
}

/// Runs `dlkf reproduce`.
pub fn run(args: Args) -> Result<()> {
    let started = Instant::now();
    let data = broad::locate(args.data.as_deref(), args.quick)?;
    let bar = ProgressBar::new(7).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let ctx = Ctx {
        files: Files::new(&args.out)?,
        out: args.out.clone(),
        quick: args.quick,
        seed: args.seed,
        bar,
    };
    for p in common::Preset::BOTH {
        ctx.files
            .settings(p.key(), p.settings(), dlkf_io::ZhuOptions::default())?;
    }
    let mut report = Report::default();
    type Section = fn(&Ctx, &mut Report) -> Result<()>;
    let sections: [(&str, Section); 6] = [
        ("§4 sinusoidal pitch", sinusoid::section),
        ("§6.1 noise identification", noise_id::section),
        ("§6.2 Method A vs B", disturbance::section),
        ("§6.3.1 turntable", turntable::section),
        ("§6.3.2–3 vehicle, walking, stairs", field::section),
        ("switchable second stage", disturbance::switch_section),
    ];
    for (name, section) in sections {
        ctx.status(name);
        section(&ctx, &mut report).with_context(|| format!("experiment {name}"))?;
        ctx.bar.inc(1);
    }
    ctx.status("BROAD real data");
    broad::section(&ctx, &mut report, &data)?;
    ctx.bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let written = ctx.out.join("report.md");
    write_outputs(ctx, report, elapsed)?;
    eprintln!(
        "dlkf reproduce: wrote {} in {elapsed:.1} s",
        written.display()
    );
    Ok(())
}

/// The report's title and preamble.
fn preamble(ctx: &Ctx, elapsed: f64) -> String {
    let version = env!("CARGO_PKG_VERSION");
    let kind = if ctx.quick {
        "**This is the quick version** (`--quick`, for CI): a 2^17-sample noise record instead of \
         448,915 samples, 3 timing runs instead of 10, and only the BROAD trials shipped in the \
         repository. Run `dlkf reproduce` without `--quick` for the full version."
    } else {
        "This is the full version."
    };
    format!(
        "# dlkf reproduces Zhang et al. (Sensors 2016, 16(2):264)\n\n\
         Written by `dlkf reproduce{}` (dlkf {version}) in {elapsed:.0} s. {kind}\n\n\
         Every simulated record comes from a scenario of `dlkf sim` with seed {seed}; the exact \
         scenario files are in `scenarios/`, the exact settings in `settings/`, so every line of \
         every table can be rerun with `dlkf sim`, `dlkf filter` and `dlkf eval` (the commands are \
         given under each table; `docs/reproduce.md` explains them). Simulated data use the NED \
         frame, BROAD data ENU. Angles in degrees. The filter is run exactly as `dlkf filter` runs \
         it and scored by the code of `dlkf eval`.\n\n{}",
        if ctx.quick { " --quick" } else { "" },
        common::DEFAULT_VS_PAPER,
        seed = ctx.seed,
    )
}

/// Stages the report and its summary, then moves every file of the run into place.
fn write_outputs(ctx: Ctx, mut report: Report, elapsed: f64) -> Result<()> {
    let md = preamble(&ctx, elapsed) + &report.md;
    ctx.files.write("report.md", &md)?;
    let s = &mut report.summary;
    s.insert("quick".into(), ctx.quick.into());
    s.insert("seed".into(), ctx.seed.into());
    s.insert("elapsed_s".into(), elapsed.into());
    s.insert("figures".into(), report.figures.clone().into());
    let json = serde_json::to_string_pretty(&report.summary)?;
    ctx.files.write("summary.json", &json)?;
    ctx.files.commit()
}
