//! `dlkf noise`: noise characterisation of a static record (issue 5).
//!
//! Per analysed column: removes the mean, computes the Haar wavelet variance and the overlapping
//! Allan deviation, reads the IEEE Std 952 coefficients off the Allan curve, fits each GMWM model
//! and prints a Table-1-like table (estimate and two-sided 95% interval). Optionally plots the
//! empirical and fitted wavelet variance and the Allan deviation (log–log, with interval bands),
//! writes JSON, and writes filter settings (TOML) for `dlkf filter --settings`.
//!
//! Units are those of the CSV columns, except that `--gyro-unit deg/s` and `--accel-unit g`
//! convert the standard gyro and accelerometer columns to rad/s and m/s² first; the degree
//! conversions assume gyro columns in rad/s.

use anyhow::{bail, Context, Result};
use dlkf_io::table::CsvReader;
use dlkf_io::{AccelUnit, GyroUnit, InputError, InputErrorKind};
use dlkf_noise::gmwm::{self, GmwmFit, GmwmSettings};
use dlkf_noise::units::{self, PhysicalTerm};
use dlkf_noise::{
    allan_deviation, allan_readout, wavelet_variance, AllanDeviation, AllanReadout, AllanSettings,
    ModelSpec, ReadoutSettings, Term, WaveletSettings, WaveletVariance,
};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

use crate::figure::{Axis, Figure, Panel, Series};

/// The gyro's and the accelerometer's standard columns, which `--gyro-unit` and `--accel-unit`
/// convert (and `--settings-out` reads).
const GYRO_COLUMNS: [&str; 3] = ["gx", "gy", "gz"];
const ACCEL_COLUMNS: [&str; 3] = ["ax", "ay", "az"];
/// Columns analysed by default (those present in the file).
const DEFAULT_COLUMNS: [&str; 9] = ["gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"];
/// Default models: the paper's Models 1–3 (white noise, one GM, three GMs).
const DEFAULT_MODELS: [&str; 3] = ["wn", "gm", "gm+gm+gm"];

/// Arguments of `dlkf noise`.
#[derive(clap::Args)]
pub struct Args {
    /// Static record: CSV with a header line (gzip accepted; `-` reads standard input).
    #[arg(long)]
    pub input: PathBuf,
    /// Columns to analyse, comma separated [default: those of gx,gy,gz,ax,ay,az,mx,my,mz present].
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// Unit of the gyro columns gx, gy, gz: rad/s or deg/s (converted to rad/s).
    #[arg(long, default_value = "rad/s")]
    pub gyro_unit: GyroUnit,
    /// Unit of the accelerometer columns ax, ay, az: m/s2 or g (converted to m/s²).
    #[arg(long, default_value = "m/s2")]
    pub accel_unit: AccelUnit,
    /// Sample rate, Hz [default: 1/median(Δt) of the `t` column].
    #[arg(long, value_parser = super::usage::positive)]
    pub rate: Option<f64>,
    /// GMWM model, terms wn, qn, rw, dr, gm/ar1 joined by `+`, e.g. "wn+gm+gm+gm"; repeat the
    /// option to compare models [default: the paper's "wn", "gm", "gm+gm+gm"].
    #[arg(long)]
    pub model: Vec<String>,
    /// Write a log–log plot of the wavelet variance and Allan deviation (PNG or SVG by extension).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write filter settings (TOML, the format `dlkf filter --settings` reads): gyro noise
    /// density, accelerometer and magnetometer noise std from the white-noise part.
    #[arg(long)]
    pub settings_out: Option<PathBuf>,
    /// Print the results as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Seed of the GMWM multi-start (results are deterministic given the seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// The columns read from the input.
struct Record {
    /// Column names, in the order analysed.
    names: Vec<String>,
    /// One vector of samples per column.
    data: Vec<Vec<f64>>,
    /// The `t` column (s), if present.
    times: Option<Vec<f64>>,
}

/// Everything computed for one column.
struct ColumnResult {
    name: String,
    mean: f64,
    wv: WaveletVariance,
    adev: AllanDeviation,
    readout: AllanReadout,
    fits: Vec<(ModelSpec, GmwmFit)>,
}

/// Runs `dlkf noise`.
pub fn run(args: Args) -> Result<()> {
    for (flag, output) in [
        ("--plot", &args.plot),
        ("--settings-out", &args.settings_out),
    ] {
        if let Some(output) = output {
            super::usage::file_only(flag, output)?;
            dlkf_io::check_not_input(output, &args.input)?;
        }
    }
    if args.plot.is_some() && args.plot == args.settings_out {
        return Err(super::usage::usage(
            "--plot and --settings-out name the same file, expected two different files",
        ));
    }
    if let Some(plot) = &args.plot {
        crate::figure::FigureFormat::of(plot)?;
    }
    let models = parse_models(&args.model)?;
    let Record {
        names,
        mut data,
        times,
    } = read_with_spinner(&args.input, args.columns.as_deref(), args.json)?;
    convert_units(&names, &mut data, args.gyro_unit, args.accel_unit);
    check_accel_unit(&names, &data, &args)?;
    check_static(&names, &data, &args)?;
    let (rate, doubt) = sample_rate(
        args.rate,
        times.as_deref(),
        &args.input,
        args.settings_out.is_some(),
    )?;
    if let Some(doubt) = doubt {
        eprintln!("dlkf: warning: {doubt}");
    }
    let smallest = models
        .iter()
        .map(ModelSpec::samples_needed)
        .fold(4, usize::max);
    if data[0].len() < smallest {
        bail!(
            "{}: {} samples, expected at least {smallest} for the requested models (and far more for a useful analysis)",
            args.input.display(),
            data[0].len()
        );
    }
    let bar = progress_bar(args.json, names.len());
    let mut results = Vec::new();
    for (i, (name, x)) in names.iter().zip(data.iter_mut()).enumerate() {
        let mut report = |f: f64| bar.set_position(((i as f64 + f) * 1000.0) as u64);
        let result = analyse(name, x, rate, &models, args.seed, &mut report);
        results.push(result.with_context(|| args.input.display().to_string())?);
    }
    bar.finish_and_clear();
    if args.json {
        out!(
            "{}",
            serde_json::to_string_pretty(&to_json(&results, rate))?
        );
    } else {
        print_tables(&results, rate);
    }
    // both outputs are made before either is moved into place
    let plot = args
        .plot
        .as_deref()
        .map(|path| plot(&results, rate, path))
        .transpose()?;
    let settings = args
        .settings_out
        .as_deref()
        .map(|path| settings_file(&results, rate, path))
        .transpose()?;
    for staged in [plot, settings].into_iter().flatten() {
        staged.persist()?;
    }
    Ok(())
}

/// The standard gyro and accelerometer columns, converted to rad/s and m/s² in place.
fn convert_units(names: &[String], data: &mut [Vec<f64>], gyro: GyroUnit, accel: AccelUnit) {
    for (name, column) in names.iter().zip(data) {
        let factor = if GYRO_COLUMNS.contains(&name.as_str()) {
            gyro.to_rad_per_second()
        } else if ACCEL_COLUMNS.contains(&name.as_str()) {
            accel.to_metre_per_second_squared()
        } else {
            continue;
        };
        column.iter_mut().for_each(|v| *v *= factor);
    }
}

/// A static record's mean specific force is gravity: with `ax, ay, az` analysed, a mean far
/// from it is a unit mistake (dlkf_io::UnitProblem), an error when `--settings-out` would write
/// the accelerometer's noise in the wrong unit and a warning otherwise. With only some of the
/// three, only a mean beyond 3g shows (the missing axes may hold the rest of g), and
/// `--settings-out` warns that the unit was not checked.
fn check_accel_unit(names: &[String], data: &[Vec<f64>], args: &Args) -> Result<()> {
    let mean = |name: &str| {
        let k = names.iter().position(|n| n == name)?;
        Some(data[k].iter().sum::<f64>() / data[k].len() as f64)
    };
    let axes = ACCEL_COLUMNS.map(mean);
    let present = axes.iter().flatten().count();
    if present == 0 {
        return Ok(());
    }
    let mut check = dlkf_io::UnitCheck::new(dlkf::STANDARD_GRAVITY);
    check.add(&dlkf_io::ImuSample {
        t: 0.0,
        gyro: [0.0; 3],
        accel: Some(axes.map(|a| a.unwrap_or(0.0))),
        mag: None,
    });
    let file = args.input.display().to_string();
    let shows = |p: &dlkf_io::UnitProblem| match *p {
        dlkf_io::UnitProblem::AccelMagnitude { mean_norm, gravity } => {
            present == 3 || mean_norm > gravity
        }
        dlkf_io::UnitProblem::Gyro { .. } => false,
    };
    let Some(problem) = check.problem().filter(shows) else {
        if present < 3 && args.settings_out.is_some() {
            eprintln!("dlkf: warning: {file}: the accelerometer's unit was not checked (it needs ax, ay and az): --settings-out writes its noise in m/s² as read (--accel-unit)");
        }
        return Ok(());
    };
    // the mean reading of a static record, whose magnitude is the problem's "mean magnitude"
    let file = format!("{file} (its mean reading)");
    if args.settings_out.is_some() {
        bail!("{file}: {problem}");
    }
    super::imu_input::warn(&file, &problem);
    Ok(())
}

/// The largest standard deviation of a static gyro (rad/s) and accelerometer (m/s²) column: far
/// above the white noise of MEMS sensors (a 0.03 °/s/√Hz gyro sampled at 8 kHz: 0.047 rad/s).
const STATIC_STD_MAX: [f64; 2] = [0.1, 1.0];

/// A noise record must be static: a gyro or accelerometer column whose standard deviation
/// exceeds [`STATIC_STD_MAX`] records motion, whose figures are not the sensor's noise. An
/// error when `--settings-out` would write them as the sensor's noise, a warning otherwise.
fn check_static(names: &[String], data: &[Vec<f64>], args: &Args) -> Result<()> {
    let [gyro_max, accel_max] = STATIC_STD_MAX;
    let moving = names.iter().zip(data).find_map(|(name, x)| {
        let (max, unit) = if GYRO_COLUMNS.contains(&name.as_str()) {
            (gyro_max, "rad/s")
        } else if ACCEL_COLUMNS.contains(&name.as_str()) {
            (accel_max, "m/s²")
        } else {
            return None;
        };
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let std = (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        (std > max).then(|| {
            format!(
                "{}: column `{name}`: standard deviation {std:.3} {unit}, expected at most {max} {unit} for a static record (the sensor held still): the figures would describe the motion, not the noise",
                args.input.display()
            )
        })
    });
    match moving {
        Some(message) if args.settings_out.is_some() => bail!("{message}"),
        Some(message) => eprintln!("dlkf: warning: {message}"),
        None => {}
    }
    Ok(())
}

fn parse_models(given: &[String]) -> Result<Vec<ModelSpec>> {
    let list: Vec<&str> = if given.is_empty() {
        DEFAULT_MODELS.to_vec()
    } else {
        given.iter().map(String::as_str).collect()
    };
    list.iter()
        .map(|m| ModelSpec::parse(m).map_err(|e| super::usage::usage(format!("--model: {e}"))))
        .collect()
}

fn progress_bar(hidden: bool, columns: usize) -> ProgressBar {
    if hidden {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(columns as u64 * 1000);
    if let Ok(style) =
        ProgressStyle::with_template("noise analysis {bar:40} {percent:>3}% {elapsed}")
    {
        bar.set_style(style);
    }
    bar
}

/// [`read_columns`] with a row-count spinner on standard error (hidden for `--json` or when
/// standard error is not a terminal).
fn read_with_spinner(path: &Path, wanted: Option<&[String]>, hidden: bool) -> Result<Record> {
    let spinner = if hidden {
        ProgressBar::hidden()
    } else {
        ProgressBar::new_spinner()
    };
    if let Ok(style) = ProgressStyle::with_template("reading {pos} rows {spinner} {elapsed}") {
        spinner.set_style(style);
    }
    let record = read_columns(path, wanted, &mut |rows| spinner.set_position(rows));
    spinner.finish_and_clear();
    record
}

/// Reads the requested columns (and `t`, if present) as numbers; NaN, infinity, values beyond
/// 1e150 (whose squares would overflow in the variances), empty or non-numeric fields and
/// timestamps that do not increase are errors naming the file, line and column.
/// `rows_read` is called every 65536 rows.
fn read_columns(
    path: &Path,
    wanted: Option<&[String]>,
    rows_read: &mut dyn FnMut(u64),
) -> Result<Record> {
    let mut csv = CsvReader::open(path)?;
    let names: Vec<String> = match wanted {
        Some(w) => w.iter().map(|s| s.trim().to_string()).collect(),
        None => DEFAULT_COLUMNS
            .iter()
            .filter(|c| csv.column(c).is_some())
            .map(|c| c.to_string())
            .collect(),
    };
    if names.is_empty() {
        bail!(
            "{}: none of the columns {} found, expected --columns or a header with them",
            path.display(),
            DEFAULT_COLUMNS.join(",")
        );
    }
    let idx: Vec<usize> = names
        .iter()
        .map(|n| csv.require(n, None))
        .collect::<Result<_, _>>()?;
    let t_idx = csv.column("t");
    let mut data = vec![Vec::new(); names.len()];
    let mut times = t_idx.map(|_| Vec::new());
    csv.for_each_row(|row| {
        for (col, &i) in data.iter_mut().zip(&idx) {
            col.push(finite(row, i)?);
        }
        if let (Some(t), Some(i)) = (times.as_mut(), t_idx) {
            let now = finite(row, i)?;
            if let Some(&previous) = t.last() {
                row.check_later(i, previous, now)?;
            }
            t.push(now);
        }
        if data[0].len() % 65536 == 0 {
            rows_read(data[0].len() as u64);
        }
        Ok(())
    })?;
    Ok(Record { names, data, times })
}

fn finite(row: &dlkf_io::table::Row<'_>, i: usize) -> Result<f64, InputError> {
    let v = row.required(i)?;
    if v.abs() < 1e150 {
        Ok(v)
    } else {
        let found = dlkf_io::error::shorten(row.text(i));
        let kind = if v.is_finite() {
            InputErrorKind::OutOfRange { found }
        } else {
            InputErrorKind::NonFinite { found }
        };
        Err(row.error(i, kind))
    }
}

/// The sample rates a noise record may have, Hz (`--rate 1e-300` wrote densities of 1e147).
const RATE_RANGE_HZ: [f64; 2] = [1e-3, 1e7];

/// The lowest rate an IMU's `t` column plausibly gives, Hz: below it, its timestamps are more
/// likely in milliseconds (1/1000 of the rate: 0.1 Hz for 100 Hz, 1 Hz for 1 kHz).
const LOWEST_IMU_RATE_HZ: f64 = 2.0;

/// A rate for messages: six significant digits, shortest form (`100`, not `100.0000000000199`).
fn hz(rate: f64) -> String {
    let rounded = format!("{rate:.5e}").parse().unwrap_or(rate);
    dlkf_io::Shortest(rounded).to_string()
}

/// The sample rate, and a warning when it is doubtful: `--rate`, which overrides the `t` column
/// (a disagreement of more than 1 % is a warning), else 1/median(Δt) of `t`, below
/// [`LOWEST_IMU_RATE_HZ`] doubtful (an error when `strict`: `--settings-out` would write
/// densities in the wrong unit). Either must lie in [`RATE_RANGE_HZ`].
fn sample_rate(
    given: Option<f64>,
    times: Option<&[f64]>,
    path: &Path,
    strict: bool,
) -> Result<(f64, Option<String>)> {
    let file = path.display();
    let from_t = times.map(|t| rate_of_times(t, path)).transpose()?;
    let (rate, source) = match (given, from_t) {
        (Some(r), _) => (r, "--rate"), // positive and finite (clap's value parser)
        (None, Some(t)) => (t, "the `t` column"),
        (None, None) => bail!("{file}: no `t` column, expected one or --rate HZ"),
    };
    let [low, high] = RATE_RANGE_HZ;
    if !(low..=high).contains(&rate) {
        bail!(
            "{file}: sample rate {} Hz from {source}, expected 0.001 Hz … 10 MHz",
            hz(rate)
        );
    }
    let doubt = match (given, from_t) {
        (Some(r), Some(t)) if (r / t - 1.0).abs() > 0.01 => Some(format!(
            "{file}: --rate {} Hz overrides the `t` column, whose 1/median Δt is {} Hz (a `t` in another unit, or the wrong --rate?)",
            hz(r),
            hz(t)
        )),
        (None, Some(t)) if t < LOWEST_IMU_RATE_HZ => {
            let message = format!(
                "{file}: sample rate {} Hz from the `t` column, expected at least {LOWEST_IMU_RATE_HZ} Hz for an IMU: timestamps in milliseconds? (`t` must be in seconds; --rate HZ overrides it)",
                hz(t)
            );
            if strict {
                bail!("{message}");
            }
            Some(message)
        }
        _ => None,
    };
    Ok((rate, doubt))
}

/// 1/median(Δt) of the `t` column, Hz.
fn rate_of_times(t: &[f64], path: &Path) -> Result<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        bail!(
            "{}: fewer than two samples, expected a long static record",
            path.display()
        );
    }
    dt.sort_by(f64::total_cmp);
    let median = dt[dt.len() / 2];
    if median <= 0.0 {
        bail!(
            "{}: column `t`: median time step {median} s, expected increasing timestamps in seconds",
            path.display()
        );
    }
    Ok(1.0 / median)
}

/// Mean removal, WV, ADEV, read-out and GMWM fits of one column.
fn analyse(
    name: &str,
    x: &mut [f64],
    rate: f64,
    models: &[ModelSpec],
    seed: u64,
    progress: &mut dyn FnMut(f64),
) -> Result<ColumnResult> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    x.iter_mut().for_each(|v| *v -= mean);
    let steps = (models.len() + 2) as f64;
    let ctx = || format!("column `{name}`");
    let wv = wavelet_variance(x, &WaveletSettings::default(), &mut |f| progress(f / steps))
        .with_context(ctx)?;
    let adev = allan_deviation(x, 1.0 / rate, &AllanSettings::default(), &mut |f| {
        progress((1.0 + f) / steps)
    })
    .with_context(ctx)?;
    let readout = allan_readout(&adev, &ReadoutSettings::default()).with_context(ctx)?;
    let settings = GmwmSettings {
        seed,
        ..Default::default()
    };
    let mut fits = Vec::new();
    for (k, spec) in models.iter().enumerate() {
        let fit = gmwm::fit(&wv, spec, &settings, &mut |f| {
            progress((2.0 + k as f64 + f) / steps)
        })
        .with_context(|| format!("column `{name}`, model {}", spec.to_model_string()))?;
        fits.push((spec.clone(), fit));
    }
    Ok(ColumnResult {
        name: name.to_string(),
        mean,
        wv,
        adev,
        readout,
        fits,
    })
}

fn fmt_ci(lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (Some(l), Some(h)) => format!("({l:.6e}; {h:.6e})"),
        _ => "(not identifiable)".to_string(),
    }
}

fn is_gyro(name: &str) -> bool {
    name.starts_with('g')
}

/// Text form of the physical equivalent of a term.
fn physical_text(term: &Term, rate: f64, gyro: bool) -> String {
    let deg = |s: String| if gyro { s } else { String::new() };
    match units::physical(term, rate) {
        Some(PhysicalTerm::White { density }) => format!(
            "density {density:.4e} u/√Hz{}",
            deg(format!(
                " = {:.4} °/√h",
                units::rad_per_sqrt_s_to_deg_per_sqrt_h(density)
            ))
        ),
        Some(PhysicalTerm::GaussMarkov {
            correlation_time_s,
            std,
        }) => format!(
            "GM: correlation time {correlation_time_s:.4e} s, σ_GM {std:.4e} u{}",
            deg(format!(" = {:.4} °/h", units::rad_per_s_to_deg_per_h(std)))
        ),
        Some(PhysicalTerm::RandomWalk { k }) => format!(
            "K {k:.4e} u/√s{}",
            deg(format!(
                " = {:.4} °/h/√h",
                units::rad_per_s_sqrt_s_to_deg_per_h_sqrt_h(k)
            ))
        ),
        Some(PhysicalTerm::Quantization { q }) => format!("Q {q:.4e} u·s"),
        Some(PhysicalTerm::Drift { r }) => format!("R {r:.4e} u/s"),
        None => String::new(),
    }
}

fn print_readout(r: &AllanReadout, gyro: bool) {
    let line = |label: &str,
                c: &Option<dlkf_noise::Coefficient>,
                unit: &str,
                deg: Option<(f64, &str)>| match c {
        Some(c) => {
            let extra = deg
                .filter(|_| gyro)
                .map(|(f, u)| format!(" = {:.4} {u}", c.value * f))
                .unwrap_or_default();
            out!(
                "  {label:<22} {:.4e} {unit}{extra}   (T {:.3}..{:.3} s, {} points)",
                c.value,
                c.tau_from_s,
                c.tau_to_s,
                c.points
            );
        }
        None => out!("  {label:<22} not visible on the curve"),
    };
    let d = units::DEG_PER_RAD;
    line("quantisation Q", &r.quantization, "u·s", Some((d, "°")));
    line(
        "angle random walk N",
        &r.angle_random_walk,
        "u/√Hz",
        Some((d * 60.0, "°/√h")),
    );
    line(
        "bias instability B",
        &r.bias_instability,
        "u",
        Some((d * 3600.0, "°/h")),
    );
    line(
        "rate random walk K",
        &r.rate_random_walk,
        "u/√s",
        Some((d * 3600.0 * 60.0, "°/h/√h")),
    );
    line(
        "rate ramp R",
        &r.rate_ramp,
        "u/s",
        Some((d * 3600.0 * 3600.0, "°/h²")),
    );
}

fn print_tables(results: &[ColumnResult], rate: f64) {
    for c in results {
        let gyro = is_gyro(&c.name);
        out!(
            "== {} ({} samples at {rate:.6} Hz, mean {:.6e} removed; u = unit of the column{})",
            c.name,
            c.wv.samples,
            c.mean,
            if gyro {
                ", ° conversions assume rad/s"
            } else {
                ""
            }
        );
        out!("Allan read-out (IEEE Std 952):");
        print_readout(&c.readout, gyro);
        for (spec, fit) in &c.fits {
            out!(
                "Model {}: objective {:.4e}, χ² {} on {} dof{}",
                spec.to_model_string(),
                fit.objective,
                fit.chi_square
                    .map_or("undefined".into(), |x| format!("{x:.2}")),
                fit.dof,
                fit.p_value
                    .map(|p| format!(" (p = {p:.3})"))
                    .unwrap_or_default()
            );
            out!(
                "  {:<6} {:<8} {:>14}  {:<32}",
                "term",
                "param",
                "estimate",
                "95% interval (±1.96 SE)"
            );
            for p in &fit.parameters {
                out!(
                    "  {:<6} {:<8} {:>14.6e}  {}",
                    format!("{}{}", p.kind.name(), p.term + 1),
                    p.name,
                    p.estimate,
                    fmt_ci(p.ci_low, p.ci_high)
                );
            }
            for (i, t) in fit.model.terms.iter().enumerate() {
                out!(
                    "  {:<6} {}",
                    format!("{}{}", t.kind().name(), i + 1),
                    physical_text(t, rate, gyro)
                );
            }
        }
        out!();
    }
}

fn fit_json(spec: &ModelSpec, fit: &GmwmFit, rate: f64) -> Value {
    let params: Vec<Value> = fit
        .parameters
        .iter()
        .map(|p| {
            json!({"term": p.term, "kind": p.kind.name(), "name": p.name, "estimate": p.estimate,
                   "std_error": p.std_error, "ci95": [p.ci_low, p.ci_high]})
        })
        .collect();
    let physical: Vec<Value> = fit
        .model
        .terms
        .iter()
        .map(|t| match units::physical(t, rate) {
            Some(PhysicalTerm::White { density }) => json!({"density_per_sqrt_hz": density}),
            Some(PhysicalTerm::GaussMarkov {
                correlation_time_s,
                std,
            }) => {
                json!({"correlation_time_s": correlation_time_s, "std": std})
            }
            Some(PhysicalTerm::RandomWalk { k }) => json!({"k_per_sqrt_s": k}),
            Some(PhysicalTerm::Quantization { q }) => json!({"q_times_s": q}),
            Some(PhysicalTerm::Drift { r }) => json!({"r_per_s": r}),
            None => Value::Null,
        })
        .collect();
    json!({"model": spec.to_model_string(), "objective": fit.objective, "chi_square": fit.chi_square,
           "dof": fit.dof, "p_value": fit.p_value, "parameters": params, "physical": physical,
           "fitted_wavelet_variance": fit.fitted})
}

fn to_json(results: &[ColumnResult], rate: f64) -> Value {
    let coef = |c: &Option<dlkf_noise::Coefficient>| {
        c.as_ref().map(|c| json!({"value": c.value, "tau_from_s": c.tau_from_s, "tau_to_s": c.tau_to_s, "points": c.points}))
    };
    let cols: Vec<Value> = results
        .iter()
        .map(|c| {
            let r = &c.readout;
            json!({
                "column": c.name, "samples": c.wv.samples, "mean_removed": c.mean,
                "wavelet_variance": {"tau_samples": c.wv.tau, "variance": c.wv.variance,
                                     "ci95_low": c.wv.ci_low, "ci95_high": c.wv.ci_high},
                "allan": {"tau_s": c.adev.tau_s, "adev": c.adev.adev, "ci95_low": c.adev.ci_low,
                          "ci95_high": c.adev.ci_high},
                "readout": {"quantization": coef(&r.quantization), "angle_random_walk": coef(&r.angle_random_walk),
                            "bias_instability": coef(&r.bias_instability), "rate_random_walk": coef(&r.rate_random_walk),
                            "rate_ramp": coef(&r.rate_ramp)},
                "models": c.fits.iter().map(|(s, f)| fit_json(s, f, rate)).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({"sample_rate_hz": rate, "columns": cols})
}

/// Two panels per column: wavelet variance (empirical, band, fitted models) and Allan deviation.
/// The figure of the analyses, drawn into a temporary file for `path`.
fn plot(results: &[ColumnResult], rate: f64, path: &Path) -> Result<dlkf_io::TempPath> {
    let mut fig =
        Figure::new("Haar wavelet variance with GMWM fits, and Allan deviation (95% intervals)");
    for c in results {
        let tau_s: Vec<f64> = c.wv.tau.iter().map(|&t| t as f64 / rate).collect();
        let mut wv_panel = Panel::new(
            Axis::new("scale τ = 2^j samples, as time (s)").log10(),
            Axis::new(&format!("{}: wavelet variance (u²)", c.name)).log10(),
        )
        .series(Series::band(
            "95% interval",
            &tau_s,
            &c.wv.ci_low,
            &c.wv.ci_high,
        ))
        .series(Series::points("empirical", &tau_s, &c.wv.variance));
        for (spec, fit) in &c.fits {
            wv_panel = wv_panel.series(Series::line(
                &format!("GMWM {}", spec.to_model_string()),
                &tau_s,
                &fit.fitted,
            ));
        }
        let adev_panel = Panel::new(
            Axis::new("averaging time T (s)").log10(),
            Axis::new(&format!("{}: Allan deviation (u)", c.name)).log10(),
        )
        .series(Series::band(
            "95% interval",
            &c.adev.tau_s,
            &c.adev.ci_low,
            &c.adev.ci_high,
        ))
        .series(Series::line(
            "overlapping ADEV",
            &c.adev.tau_s,
            &c.adev.adev,
        ));
        fig = fig.panel(wv_panel).panel(adev_panel);
    }
    fig.render(path)
        .with_context(|| format!("writing {}", path.display()))
}

/// Per-sample white-noise variance of a column: from the first model with a `wn` term, else
/// from the Allan angle random walk (`σ² = N² fs`).
fn white_variance(c: &ColumnResult, rate: f64) -> Result<f64> {
    let from_fit = c.fits.iter().find_map(|(_, f)| {
        f.model.terms.iter().find_map(|t| match t {
            Term::White { sigma2 } => Some(*sigma2),
            _ => None,
        })
    });
    let from_allan = || {
        c.readout
            .angle_random_walk
            .as_ref()
            .map(|n| n.value * n.value * rate)
    };
    from_fit.or_else(from_allan).with_context(|| {
        format!(
            "column `{}`: no white-noise estimate, expected a model with a wn term (e.g. --model wn) or a -½ slope on the Allan curve",
            c.name
        )
    })
}

/// Mean per-sample white-noise std over the columns of `names` that were analysed.
fn mean_std(results: &[ColumnResult], names: &[&str], rate: f64) -> Result<Option<f64>> {
    let stds: Vec<f64> = results
        .iter()
        .filter(|c| names.contains(&c.name.as_str()))
        .map(|c| white_variance(c, rate).map(f64::sqrt))
        .collect::<Result<_>>()?;
    Ok((!stds.is_empty()).then(|| stds.iter().sum::<f64>() / stds.len() as f64))
}

/// The filter settings derived from the analyses, staged for `path`.
fn settings_file(results: &[ColumnResult], rate: f64, path: &Path) -> Result<dlkf_io::TempPath> {
    let mut s = dlkf::Settings::<f64>::default();
    for (axis, name) in GYRO_COLUMNS.iter().enumerate() {
        if let Some(c) = results.iter().find(|c| c.name == *name) {
            s.gyro_noise_density[axis] = units::white_density(white_variance(c, rate)?, rate);
        }
    }
    // the gyro's per-sample white noise is also the rest-bias filter's measurement noise
    if let (Some(v), Some(r)) = (
        mean_std(results, &GYRO_COLUMNS, rate)?,
        s.rest_bias.as_mut(),
    ) {
        r.measurement_std = v;
    }
    if let Some(v) = mean_std(results, &ACCEL_COLUMNS, rate)? {
        s.accel_noise_std = v;
    }
    if let Some(v) = mean_std(results, &["mx", "my", "mz"], rate)? {
        s.mag_noise_std = v;
    }
    s.validate()
        .map_err(|e| anyhow::anyhow!("derived filter settings are invalid: {e}"))?;
    let text = format!(
        "# Filter settings from `dlkf noise` (white-noise part of the static record at {} Hz).\n{}",
        dlkf_io::Shortest((rate * 1e6).round() / 1e6),
        dlkf_io::settings_toml(&dlkf_io::FilterSettings {
            settings: s,
            ..Default::default()
        })
    );
    Ok(dlkf_io::staged_file(path, text.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Uniform white noise of zero mean and unit variance from a linear congruential generator.
    fn unit_noise(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / 9007199254740992.0 - 0.5) * 12f64.sqrt()
        }
    }

    /// `dlkf noise --input INPUT --model wn --settings-out OUT --json --accel-unit UNIT`.
    fn white_noise_args(input: &Path, out: &Path, accel_unit: AccelUnit) -> Args {
        Args {
            input: input.to_path_buf(),
            columns: None,
            gyro_unit: GyroUnit::RadPerSecond,
            accel_unit,
            rate: None,
            model: vec!["wn".into()],
            plot: None,
            settings_out: Some(out.to_path_buf()),
            json: true,
            seed: 0,
        }
    }

    #[test]
    fn rate_defaults_to_the_median_time_step() {
        let x = Path::new("x.csv");
        let rate = |given, times: Option<&[f64]>, strict| sample_rate(given, times, x, strict);
        let t = [0.0, 0.01, 0.02, 0.05, 0.06];
        let (r, doubt) = rate(None, Some(&t), true).unwrap();
        assert!((r - 100.0).abs() < 1e-9 && doubt.is_none());
        assert!(rate(None, None, false).is_err());
        assert!(rate(None, Some(&[1.0, 1.0, 1.0]), false).is_err());
        // --rate overrides `t`, with a warning beyond 1 %
        assert_eq!(rate(Some(100.5), Some(&t), true).unwrap(), (100.5, None));
        let (r, doubt) = rate(Some(50.0), Some(&t), true).unwrap();
        assert_eq!(r, 50.0);
        assert_eq!(
            doubt.unwrap(),
            "x.csv: --rate 50 Hz overrides the `t` column, whose 1/median Δt is 100 Hz (a `t` in another unit, or the wrong --rate?)"
        );
        // `t` in milliseconds: a warning, an error with --settings-out; --rate overrides it
        let ms = [0.0, 10.0, 20.0, 30.0];
        let (r, doubt) = rate(None, Some(&ms), false).unwrap();
        assert!((r - 0.1).abs() < 1e-12);
        assert!(doubt.unwrap().contains("sample rate 0.1 Hz from the `t` column, expected at least 2 Hz for an IMU: timestamps in milliseconds?"));
        let msg = rate(None, Some(&ms), true).unwrap_err().to_string();
        assert!(msg.contains("timestamps in milliseconds?"), "{msg}");
        assert!(rate(Some(100.0), Some(&ms), true).unwrap().1.is_some());
        // a rate no record has: --rate 1e-300 wrote densities of 1e147
        let msg = rate(Some(1e-300), None, false).unwrap_err().to_string();
        assert_eq!(
            msg,
            "x.csv: sample rate 1e-300 Hz from --rate, expected 0.001 Hz … 10 MHz"
        );
        assert!(rate(Some(2e7), None, false).is_err());
        assert_eq!(rate(Some(1.0), None, true).unwrap(), (1.0, None));
        // six significant digits in messages
        let t = [0.0, 0.01, 0.02 + 1e-15, 0.03];
        let doubt = rate(Some(101.1), Some(&t), false).unwrap().1.unwrap();
        assert!(doubt.contains("whose 1/median Δt is 100 Hz"), "{doubt}");
    }

    /// A record with motion in it: an error with --settings-out (which would write the motion as
    /// the sensor's noise), a warning otherwise; the static record passes.
    #[test]
    fn a_moving_record_is_not_taken_for_noise() {
        let dir = tempfile::tempdir().unwrap();
        let (mut moving, mut still) = (String::from("t,gx,ax\n"), String::from("t,gx,ax\n"));
        let mut uniform = unit_noise(3);
        for k in 0..20_000 {
            let t = k as f64 * 0.01;
            let (g, a) = (2e-3 * uniform(), 0.02 * uniform());
            still.push_str(&format!("{t},{g},{a}\n"));
            moving.push_str(&format!("{t},{},{a}\n", g + 0.5 * (t * 3.0).sin()));
        }
        let out = dir.path().join("settings.toml");
        let moving = write(&dir, "moving.csv", &moving);
        let args = white_noise_args(&moving, &out, AccelUnit::MetrePerSecondSquared);
        let msg = run(args).unwrap_err().to_string();
        assert!(
            msg.contains("moving.csv: column `gx`: standard deviation 0.35"),
            "{msg}"
        );
        assert!(
            msg.contains("expected at most 0.1 rad/s for a static record"),
            "{msg}"
        );
        assert!(!out.exists());
        let no_out = Args {
            settings_out: None,
            ..white_noise_args(&moving, &out, AccelUnit::MetrePerSecondSquared)
        };
        run(no_out).unwrap();
        let still = write(&dir, "still.csv", &still);
        run(white_noise_args(
            &still,
            &out,
            AccelUnit::MetrePerSecondSquared,
        ))
        .unwrap();
        assert!(out.exists());
    }

    #[test]
    fn reads_default_columns_and_rejects_nan_with_its_location() {
        let dir = tempfile::tempdir().unwrap();
        let ok = write(&dir, "ok.csv", "t,gx,ax,other\n0,1,2,3\n0.01,4,5,6\n");
        let r = read_columns(&ok, None, &mut |_| {}).unwrap();
        assert_eq!(r.names, vec!["gx", "ax"]);
        assert_eq!(r.data[1], vec![2.0, 5.0]);
        assert_eq!(r.times.unwrap(), vec![0.0, 0.01]);
        let bad = write(&dir, "bad.csv", "t,gx\n0,1\n0.01,inf\n");
        let msg = read_columns(&bad, None, &mut |_| {})
            .err()
            .unwrap()
            .to_string();
        assert!(msg.contains("line 3") && msg.contains("`gx`"), "{msg}");
        for (text, expected) in [
            (
                "t,gx\n0,1\n0.01,1e300\n",
                "line 3: column `gx`: expected a magnitude below 1e150, found `1e300`",
            ),
            (
                "t,gx\n0,1\n0.01,2\n0.005,3\n",
                "line 4: column `t`: timestamp 0.005 s goes backwards",
            ),
            (
                "t,gx\n0,1\n0,2\n",
                "line 3: column `t`: duplicate timestamp 0 s",
            ),
        ] {
            let bad = write(&dir, "bad.csv", text);
            let msg = read_columns(&bad, None, &mut |_| {})
                .err()
                .unwrap()
                .to_string();
            assert!(msg.contains(expected), "{text}: {msg}");
        }
    }

    #[test]
    fn default_models_are_the_papers_three() {
        let m = parse_models(&[]).unwrap();
        let names: Vec<String> = m.iter().map(ModelSpec::to_model_string).collect();
        assert_eq!(names, vec!["wn", "ar1", "ar1+ar1+ar1"]);
        assert!(parse_models(&["wn+flicker".to_string()]).is_err());
    }

    #[test]
    fn settings_out_round_trips_through_the_filter_settings() {
        // White noise of known variance on gx and ax; the written TOML must parse back as
        // dlkf::Settings with the white-noise density / std of the record.
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t,gx,ax\n");
        let mut uniform = unit_noise(1);
        for k in 0..20_000 {
            text.push_str(&format!(
                "{},{},{}\n",
                k as f64 * 0.01,
                2e-3 * uniform(),
                0.02 * uniform()
            ));
        }
        let input = write(&dir, "static.csv", &text);
        let out = dir.path().join("settings.toml");
        run(white_noise_args(
            &input,
            &out,
            AccelUnit::MetrePerSecondSquared,
        ))
        .unwrap();
        let s = dlkf_io::FilterSettings::load(&out).unwrap().settings;
        let density = 2e-3 / 10.0; // σ √ts
        let rest = s.rest_bias.unwrap();
        // only gx was analysed: its per-sample σ, 2e-3 rad/s, is the rest-bias measurement noise
        assert!(
            (rest.measurement_std / 2e-3 - 1.0).abs() < 0.03,
            "{}",
            rest.measurement_std
        );
        assert!(
            (s.gyro_noise_density[0] / density - 1.0).abs() < 0.03,
            "{:?}",
            s.gyro_noise_density
        );
        assert_eq!(
            s.gyro_noise_density[1],
            dlkf::Settings::<f64>::default().gyro_noise_density[1]
        );
        assert!(
            (s.accel_noise_std / 0.02 - 1.0).abs() < 0.03,
            "{}",
            s.accel_noise_std
        );
    }

    /// A static accelerometer in g: `--settings-out` refuses it unless `--accel-unit g`, which
    /// writes its noise in m/s².
    #[test]
    fn an_accelerometer_in_g_needs_its_unit() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t,ax,ay,az\n");
        let mut noise = unit_noise(7);
        let mut e = || 0.002 * noise();
        for k in 0..20_000 {
            let t = f64::from(k) * 0.01;
            text.push_str(&format!("{t},{},{},{}\n", e(), e(), e() - 1.0));
        }
        let input = write(&dir, "static.csv", &text);
        let out = dir.path().join("settings.toml");
        let args = |accel_unit| white_noise_args(&input, &out, accel_unit);
        let msg = run(args(AccelUnit::MetrePerSecondSquared))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("static.csv") && msg.contains("(--accel-unit g)"),
            "{msg}"
        );
        assert!(!out.exists());
        run(args(AccelUnit::StandardGravity)).unwrap();
        let std = dlkf_io::FilterSettings::load(&out)
            .unwrap()
            .settings
            .accel_noise_std;
        let expected = 0.002 * dlkf::STANDARD_GRAVITY;
        assert!((std / expected - 1.0).abs() < 0.05, "{std} vs {expected}");
        // az alone: readings of 1 (in g) cannot be told from a horizontal axis's, but m/s²
        // read as g (96 "m/s²") lie beyond 3g on any axis
        let az_only = |input: &PathBuf, accel_unit| Args {
            input: input.clone(),
            columns: Some(vec!["az".into()]),
            ..args(accel_unit)
        };
        std::fs::remove_file(&out).unwrap();
        run(az_only(&input, AccelUnit::MetrePerSecondSquared)).unwrap();
        assert!(out.exists());
        let mut m_s2 = String::from("t,az\n");
        for k in 0..20_000 {
            m_s2.push_str(&format!(
                "{},{}\n",
                f64::from(k) * 0.01,
                9.8 + 0.02 * noise()
            ));
        }
        let m_s2 = write(&dir, "m_s2.csv", &m_s2);
        let msg = run(az_only(&m_s2, AccelUnit::StandardGravity))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("(--accel-unit m/s2)"), "{msg}");
    }
}
