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
use dlkf_noise::gmwm::{self, GmwmFit, GmwmSettings, ParameterEstimate};
use dlkf_noise::units::{self, PhysicalTerm};
use dlkf_noise::{
    allan_deviation, allan_readout, wavelet_variance, AllanDeviation, AllanReadout, AllanSettings,
    ModelSpec, ReadoutSettings, TermKind, WaveletSettings, WaveletVariance,
};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

use crate::figure::{Axis, Figure, Panel, Series};

/// The gyro's and the accelerometer's standard columns, which `--gyro-unit` and `--accel-unit`
/// convert (and `--settings-out` reads).
const GYRO_COLUMNS: [&str; 3] = ["gx", "gy", "gz"];
const ACCEL_COLUMNS: [&str; 3] = ["ax", "ay", "az"];
/// The magnetometer's standard columns.
const MAG_COLUMNS: [&str; 3] = ["mx", "my", "mz"];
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
    /// Sample rate, Hz [default: 1/median(Δt) of the `t` column, whose steps must then lie
    /// within 0.05 … 1.95 times the median]. With it the samples are taken as contiguous.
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
    /// density, accelerometer and magnetometer noise std from the white-noise part (an error
    /// when that is not determined, e.g. its interval includes 0).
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
    /// The `t` column, if present.
    times: Option<Times>,
}

/// The `t` column of a record.
struct Times {
    /// The timestamps, s.
    t: Vec<f64>,
    /// The line of the file each was read from (1-based).
    lines: Vec<u64>,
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
    if args.columns.iter().flatten().any(|c| c.trim() == "t") {
        return Err(super::usage::usage(
            "--columns: `t` is the time column (it gives the sample rate), expected sensor columns such as gx,gy,gz",
        ));
    }
    let models = parse_models(&args.model)?;
    let Record {
        names,
        mut data,
        times,
    } = read_with_spinner(&args.input, args.columns.as_deref(), args.json)?;
    if args.settings_out.is_some() {
        check_settings_columns(&names, &args.input)?;
    }
    convert_units(&names, &mut data, args.gyro_unit, args.accel_unit);
    check_accel_unit(&names, &data, &args)?;
    check_static(&names, &data, &args)?;
    let (rate, doubt) = sample_rate(
        args.rate,
        times.as_ref().map(|t| t.t.as_slice()),
        &args.input,
        args.settings_out.is_some(),
    )?;
    if let Some(doubt) = doubt {
        eprintln!("dlkf: warning: {doubt}");
    }
    // --rate takes the samples as contiguous; without it, `t` must show them so
    if let (None, Some(times)) = (args.rate, &times) {
        check_steps(times, &args.input)?;
    }
    let smallest = models
        .iter()
        .map(ModelSpec::samples_needed)
        .fold(4, usize::max);
    if data[0].len() < smallest {
        bail!(
            "{}: {}, expected at least {smallest} for the requested models (and far more for a useful analysis)",
            args.input.display(),
            samples(data[0].len())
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
        .map(|path| settings_file(&results, rate, &args.input, path))
        .transpose()?;
    for staged in [plot, settings].into_iter().flatten() {
        staged.persist()?;
    }
    Ok(())
}

/// `n samples`, or `1 sample`.
fn samples(n: usize) -> String {
    match n {
        1 => "1 sample".into(),
        n => format!("{n} samples"),
    }
}

/// `--settings-out` needs one of the columns it derives settings from ([`DEFAULT_COLUMNS`]).
fn check_settings_columns(names: &[String], path: &Path) -> Result<()> {
    if names.iter().any(|n| DEFAULT_COLUMNS.contains(&n.as_str())) {
        return Ok(());
    }
    bail!(
        "{}: --settings-out: none of the analysed columns ({}) is one of {}, so nothing could be derived for the settings file",
        path.display(),
        names.join(","),
        DEFAULT_COLUMNS.join(",")
    )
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

/// The accelerometer's readings are mostly near gravity (as in `dlkf filter`: their magnitudes,
/// row by row, so that a tumble, whose mean reading is short of g, passes): with `ax, ay, az`
/// analysed, most magnitudes beyond g/3 … 3g are a unit mistake (dlkf_io::UnitProblem), an
/// error when `--settings-out` would write the accelerometer's noise in the wrong unit and a
/// warning otherwise. With only some of the three, only magnitudes beyond 3g show (the missing
/// axes may hold the rest of g), and `--settings-out` warns that the unit was not checked.
fn check_accel_unit(names: &[String], data: &[Vec<f64>], args: &Args) -> Result<()> {
    let columns = ACCEL_COLUMNS.map(|name| names.iter().position(|n| n == name));
    let present = columns.iter().flatten().count();
    if present == 0 {
        return Ok(());
    }
    let mut check = dlkf_io::UnitCheck::new(dlkf::STANDARD_GRAVITY);
    (0..data[0].len()).for_each(|row| {
        check.add(&dlkf_io::ImuSample {
            t: 0.0,
            gyro: [0.0; 3],
            accel: Some(columns.map(|k| k.map_or(0.0, |k| data[k][row]))),
            mag: None,
        })
    });
    let file = args.input.display().to_string();
    let shows = |p: &dlkf_io::UnitProblem| match *p {
        dlkf_io::UnitProblem::AccelMagnitude { mean_norm, gravity } => {
            present == 3 || mean_norm > gravity
        }
        dlkf_io::UnitProblem::Gyro { .. }
        | dlkf_io::UnitProblem::Magnetometer(_)
        | dlkf_io::UnitProblem::TimeSteps { .. }
        | dlkf_io::UnitProblem::ShortTimeSteps { .. } => false,
    };
    let Some(problem) = check.problem().filter(shows) else {
        if present < 3 && args.settings_out.is_some() {
            eprintln!("dlkf: warning: {file}: the accelerometer's unit was not checked (it needs ax, ay and az): --settings-out writes its noise in m/s² as read (--accel-unit)");
        }
        return Ok(());
    };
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
    record.map_err(|e| match e.downcast_ref::<InputError>() {
        // a sensor sampled more slowly than the others leaves its fields empty between samples
        Some(InputError {
            kind: InputErrorKind::EmptyField,
            ..
        }) => anyhow::anyhow!(
            "{e} (a sensor sampled more slowly than the others? analyse its columns apart, e.g. --columns gx,gy,gz)"
        ),
        _ => e,
    })
}

/// Reads the requested columns (and `t`, if present) as numbers; NaN, infinity, magnitudes
/// outside [`MAGNITUDE_RANGE`] (see [`finite`]), empty or non-numeric fields and timestamps that
/// do not increase are errors naming the file, line and column.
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
    let mut times = t_idx.map(|_| Times {
        t: Vec::new(),
        lines: Vec::new(),
    });
    csv.for_each_row(|row| {
        for (col, &i) in data.iter_mut().zip(&idx) {
            col.push(finite(row, i)?);
        }
        if let (Some(times), Some(i)) = (times.as_mut(), t_idx) {
            let now = finite(row, i)?;
            if let Some(&previous) = times.t.last() {
                row.check_later(i, previous, now)?;
            }
            times.t.push(now);
            times.lines.push(row.line());
        }
        if data[0].len() % 65536 == 0 {
            rows_read(data[0].len() as u64);
        }
        Ok(())
    })?;
    Ok(Record { names, data, times })
}

/// The magnitudes a reading may have besides zero: the GMWM weights `1/width²` of the wavelet
/// variances grow as `1/|x|⁴` and the variances' covariance as `|x|⁴`, which leave f64's range
/// (1e±308) a little beyond `|x| = 1e±75`.
const MAGNITUDE_RANGE: [f64; 2] = [1e-75, 1e75];

/// Field `i` of `row` as a number: NaN, infinity and a magnitude outside [`MAGNITUDE_RANGE`]
/// (zero excepted) are errors at its line and column.
fn finite(row: &dlkf_io::table::Row<'_>, i: usize) -> Result<f64, InputError> {
    let v = row.required(i)?;
    let [smallest, largest] = MAGNITUDE_RANGE;
    if v == 0.0 || (smallest..=largest).contains(&v.abs()) {
        return Ok(v);
    }
    let found = dlkf_io::error::shorten(row.text(i));
    let kind = if v.is_finite() {
        InputErrorKind::OutOfRange {
            found,
            smallest,
            largest,
        }
    } else {
        InputErrorKind::NonFinite { found }
    };
    Err(row.error(i, kind))
}

/// The sample rates a noise record may have, Hz (`--rate 1e-300` wrote densities of 1e147).
const RATE_RANGE_HZ: [f64; 2] = [1e-3, 1e7];

/// The lowest rate an IMU's `t` column plausibly gives, Hz: below it, its timestamps are more
/// likely in milliseconds (1/1000 of the rate: 0.1 Hz for 100 Hz, 1 Hz for 1 kHz).
const LOWEST_IMU_RATE_HZ: f64 = 2.0;

/// A figure for messages: six significant digits, shortest form (`100`, not `100.0000000000199`).
fn sig6(rate: f64) -> String {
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
            sig6(rate)
        );
    }
    let doubt = match (given, from_t) {
        (Some(r), Some(t)) if (r / t - 1.0).abs() > 0.01 => Some(format!(
            "{file}: --rate {} Hz overrides the `t` column, whose 1/median Δt is {} Hz (a `t` in another unit, or the wrong --rate?)",
            sig6(r),
            sig6(t)
        )),
        (None, Some(t)) if t < LOWEST_IMU_RATE_HZ => {
            let message = format!(
                "{file}: sample rate {} Hz from the `t` column, expected at least {LOWEST_IMU_RATE_HZ} Hz for an IMU: timestamps in milliseconds? (`t` must be in seconds; --rate HZ overrides it)",
                sig6(t)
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

/// The median of the time steps of `t` (the upper one of an even count), `None` for fewer than
/// two timestamps.
fn median_step(t: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let middle = dt.len() / 2;
    (!dt.is_empty()).then(|| *dt.select_nth_unstable_by(middle, f64::total_cmp).1)
}

/// The time steps of a record taken as contiguous, as multiples of its median step: the
/// simulator's largest timestamp jitter (±0.45/fs per instant) gives 0.1 … 1.9, and one sample
/// missing from a regular record 2.
const STEP_RANGE: [f64; 2] = [0.05, 1.95];

/// Without `--rate` the samples are analysed as contiguous at 1/median(Δt): a time step outside
/// [`STEP_RANGE`] times the median (a gap in the record, or a burst of samples) is an error
/// naming its line.
fn check_steps(times: &Times, path: &Path) -> Result<()> {
    let Some(median) = median_step(&times.t) else {
        return Ok(());
    };
    let [low, high] = STEP_RANGE;
    let steps = times.t.windows(2).map(|w| w[1] - w[0]);
    let Some((k, step)) = steps
        .enumerate()
        .find(|(_, step)| !(low * median..=high * median).contains(step))
    else {
        return Ok(());
    };
    bail!(
        "{}: line {}: column `t`: time step {} s, expected {low} … {high} times the median step {} s (a gap or a burst of samples: --rate HZ analyses them as contiguous)",
        path.display(),
        times.lines[k + 1],
        sig6(step),
        sig6(median)
    )
}

/// 1/median(Δt) of the `t` column, Hz.
fn rate_of_times(t: &[f64], path: &Path) -> Result<f64> {
    let Some(median) = median_step(t) else {
        bail!(
            "{}: fewer than two samples, expected a long static record",
            path.display()
        );
    };
    if median <= 0.0 {
        bail!(
            "{}: column `t`: median time step {median} s, expected increasing timestamps in seconds",
            path.display()
        );
    }
    Ok(1.0 / median)
}

/// A column whose readings are all the same has no noise to analyse.
fn check_not_constant(name: &str, x: &[f64]) -> Result<()> {
    match x.first() {
        Some(&first) if x.iter().all(|&v| v == first) => bail!(
            "column `{name}`: every reading is {}, expected a noise record (a constant column: a saturated, stuck or disconnected sensor?)",
            dlkf_io::Shortest(first)
        ),
        _ => Ok(()),
    }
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
    check_not_constant(name, x)?;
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

/// A parameter's 95% interval as `dlkf noise` prints it (with `decimals` decimals of
/// scientific notation): clipped to the parameter's range (a variance's at 0, a φ's at 0 and 1)
/// and then marked; `dlkf reproduce` prints its Table 1 intervals with it too.
pub(crate) fn fmt_ci(p: &ParameterEstimate, decimals: usize) -> String {
    let Some([l, h]) = p.clipped_interval() else {
        return "(not identifiable)".to_string();
    };
    let clipped = p.ci_low != Some(l) || p.ci_high != Some(h);
    let mark = if clipped { " clipped at the edge" } else { "" };
    format!("({l:.decimals$e}; {h:.decimals$e}){mark}")
}

/// A parameter's 95% interval as `--json` writes it (`ci95`): clipped as [`fmt_ci`] prints it,
/// both ends `None` when the parameter is not identifiable.
pub(crate) fn ci95(p: &ParameterEstimate) -> [Option<f64>; 2] {
    p.clipped_interval().map_or([None; 2], |ci| ci.map(Some))
}

/// The physical form of term `i` of a fit; `None` when one of its parameters is not
/// identifiable (an AR1's φ pinned at 0 or 1, a random walk's γ² that the wavelet variance cannot
/// tell from the other terms): its physical value would say nothing.
fn physical_of(fit: &GmwmFit, i: usize, rate: f64) -> Option<PhysicalTerm> {
    let loose = fit
        .parameters
        .iter()
        .any(|p| p.term == i && p.std_error.is_none());
    (!loose)
        .then(|| units::physical(&fit.model.terms[i], rate))
        .flatten()
}

fn is_gyro(name: &str) -> bool {
    name.starts_with('g')
}

/// Text form of the physical equivalent of a term of kind `kind` ([`physical_of`]).
fn physical_text(kind: TermKind, physical: Option<PhysicalTerm>, gyro: bool) -> String {
    let deg = |s: String| if gyro { s } else { String::new() };
    match physical {
        Some(PhysicalTerm::White { density }) => format!(
            "density {density:.4e} u/√Hz{}",
            deg(format!(
                " = {} °/√h",
                dlkf_io::four_decimals(units::rad_per_sqrt_s_to_deg_per_sqrt_h(density))
            ))
        ),
        Some(PhysicalTerm::GaussMarkov {
            correlation_time_s,
            std,
        }) => format!(
            "GM: correlation time {correlation_time_s:.4e} s, σ_GM {std:.4e} u{}",
            deg(format!(
                " = {} °/h",
                dlkf_io::four_decimals(units::rad_per_s_to_deg_per_h(std))
            ))
        ),
        Some(PhysicalTerm::RandomWalk { k }) => format!(
            "K {k:.4e} u/√s{}",
            deg(format!(
                " = {} °/h/√h",
                dlkf_io::four_decimals(units::rad_per_s_sqrt_s_to_deg_per_h_sqrt_h(k))
            ))
        ),
        Some(PhysicalTerm::Quantization { q }) => format!("Q {q:.4e} u·s"),
        Some(PhysicalTerm::Drift { r }) => format!("R {r:.4e} u/s"),
        None => match kind {
            TermKind::White => "white noise not identifiable, so no density",
            TermKind::Quantization => "quantisation not identifiable, so no Q",
            TermKind::RandomWalk => "random walk not identifiable, so no K",
            TermKind::Drift => "drift not identifiable, so no R",
            TermKind::Ar1 => "GM not identifiable, so no correlation time or σ_GM",
        }
        .into(),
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
                .map(|(f, u)| format!(" = {} {u}", dlkf_io::four_decimals(c.value * f)))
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

/// The goodness of fit as printed: the residual χ² (`rᵀΣ⁺r`, docs/noise.md) on its degrees of
/// freedom and its p-value.
fn fit_text(fit: &GmwmFit) -> String {
    let p = fit.p_value.map(|p| format!(" (p = {p:.3})"));
    format!(
        "χ² {} on {} dof{}",
        fit.chi_square
            .map_or("undefined".into(), |x| format!("{x:.2}")),
        fit.dof,
        p.unwrap_or_default()
    )
}

fn print_tables(results: &[ColumnResult], rate: f64) {
    for c in results {
        let gyro = is_gyro(&c.name);
        out!(
            "== {} ({} at {rate:.6} Hz, mean {:.6e} removed; u = unit of the column{})",
            c.name,
            samples(c.wv.samples),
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
                "Model {}: objective {:.4e}, {}",
                spec.to_model_string(),
                fit.objective,
                fit_text(fit)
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
                    fmt_ci(p, 6)
                );
            }
            for (i, t) in fit.model.terms.iter().enumerate() {
                out!(
                    "  {:<6} {}",
                    format!("{}{}", t.kind().name(), i + 1),
                    physical_text(t.kind(), physical_of(fit, i, rate), gyro)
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
            let [low, high] = ci95(p);
            json!({"term": p.term, "kind": p.kind.name(), "name": p.name, "estimate": p.estimate,
                   "std_error": p.std_error, "ci95": [low, high]})
        })
        .collect();
    let physical: Vec<Value> = (0..fit.model.terms.len())
        .map(|i| match physical_of(fit, i, rate) {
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

/// Per-sample white-noise variance of a column: from the first model with a `wn` term (an
/// error unless [`identified`]), else from the Allan angle random walk (`σ² = N² fs`).
fn white_variance(c: &ColumnResult, rate: f64) -> Result<f64> {
    let from_fit = c.fits.iter().find_map(|(spec, f)| {
        let white = f.parameters.iter().find(|p| p.kind == TermKind::White);
        white.map(|p| (spec, p))
    });
    if let Some((spec, p)) = from_fit {
        return identified(&c.name, spec, p);
    }
    let from_allan = c
        .readout
        .angle_random_walk
        .as_ref()
        .map(|n| n.value * n.value * rate);
    from_allan.with_context(|| {
        format!(
            "column `{}`: no white-noise estimate, expected a model with a wn term (e.g. --model wn) or a -½ slope on the Allan curve",
            c.name
        )
    })
}

/// The white-noise variance `p` of model `spec` fitted to column `name`, if the settings file
/// may use it: identifiable, with a 95% interval above 0 (where other terms of the model can
/// stand in for white noise, the fit may give them any share of it).
fn identified(name: &str, spec: &ModelSpec, p: &ParameterEstimate) -> Result<f64> {
    let why = match (p.ci_low, p.ci_high) {
        (Some(low), _) if low > 0.0 => return Ok(p.estimate),
        (Some(low), Some(high)) => format!("its 95% interval ({low:.4e}; {high:.4e}) includes 0"),
        _ => "it is not identifiable".into(),
    };
    bail!(
        "column `{name}`: the white-noise variance {:.4e} of model {} is poorly determined ({why}), so --settings-out would write a guess; expected a simpler model such as --model wn (or the default models)",
        p.estimate,
        spec.to_model_string()
    )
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

/// The filter settings derived from the analyses of `input`, staged for `path`.
fn settings_file(
    results: &[ColumnResult],
    rate: f64,
    input: &Path,
    path: &Path,
) -> Result<dlkf_io::TempPath> {
    let s = derived_settings(results, rate).with_context(|| input.display().to_string())?;
    let defaults = unmeasured_settings(results);
    let mut note = String::new();
    if !defaults.is_empty() {
        let (list, why) = (
            defaults.join(", "),
            "their columns are not in the file or not in --columns",
        );
        eprintln!(
            "dlkf: warning: {}: --settings-out: {list} not measured ({why}): the file keeps their defaults",
            input.display()
        );
        note = format!("# Not measured ({why}), so defaults: {list}.\n");
    }
    let text = format!(
        "# Filter settings from `dlkf noise` (white-noise part of the static record at {} Hz).\n{note}{}",
        dlkf_io::Shortest((rate * 1e6).round() / 1e6),
        dlkf_io::settings_toml(&dlkf_io::FilterSettings {
            settings: s,
            ..Default::default()
        })
    );
    Ok(dlkf_io::staged_file(path, text.as_bytes())?)
}

/// The noise settings that [`derived_settings`] leaves at their defaults, because none of the
/// columns they come from was analysed.
fn unmeasured_settings(results: &[ColumnResult]) -> Vec<String> {
    let analysed = |names: &[&str]| results.iter().any(|c| names.contains(&c.name.as_str()));
    let mut out: Vec<String> = GYRO_COLUMNS
        .iter()
        .enumerate()
        .filter(|(_, name)| !analysed(&[name]))
        .map(|(axis, name)| format!("gyro_noise_density[{axis}] ({name})"))
        .collect();
    for (setting, names) in [
        ("rest_bias.measurement_std (gx,gy,gz)", &GYRO_COLUMNS[..]),
        ("accel_noise_std (ax,ay,az)", &ACCEL_COLUMNS[..]),
        ("mag_noise_std (mx,my,mz)", &MAG_COLUMNS[..]),
    ] {
        if !analysed(names) {
            out.push(setting.into());
        }
    }
    out
}

/// The default filter settings with the noise of the analysed columns (docs/noise.md).
fn derived_settings(results: &[ColumnResult], rate: f64) -> Result<dlkf::Settings<f64>> {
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
    if let Some(v) = mean_std(results, &MAG_COLUMNS, rate)? {
        s.mag_noise_std = v;
    }
    s.validate()
        .map_err(|e| anyhow::anyhow!("derived filter settings are invalid: {e}"))?;
    Ok(s)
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
        // a tumble (half the time on one face, half on the other: a mean reading near zero) is
        // motion, not an accelerometer in g
        let mut tumble = String::from("t,gx,gy,gz,ax,ay,az\n");
        for k in 0..20_000 {
            let t = k as f64 * 0.01;
            let az = if k < 10_000 { 9.81 } else { -9.81 };
            tumble.push_str(&format!("{t},{},0,0,0,0,{az}\n", 0.5 * (t * 3.0).sin()));
        }
        let tumble = write(&dir, "tumble.csv", &tumble);
        let args = white_noise_args(&tumble, &out, AccelUnit::MetrePerSecondSquared);
        let msg = run(args).unwrap_err().to_string();
        assert!(
            msg.contains("tumble.csv: column `gx`: standard deviation"),
            "{msg}"
        );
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
        let times = r.times.unwrap();
        assert_eq!((times.t, times.lines), (vec![0.0, 0.01], vec![2, 3]));
        let edges = write(&dir, "edges.csv", "t,gx\n0,0\n0.01,1e75\n0.02,-1e-75\n");
        let r = read_columns(&edges, None, &mut |_| {}).unwrap();
        assert_eq!(r.data[0], vec![0.0, 1e75, -1e-75]);
        let bad = write(&dir, "bad.csv", "t,gx\n0,1\n0.01,inf\n");
        let msg = read_columns(&bad, None, &mut |_| {})
            .err()
            .unwrap()
            .to_string();
        assert!(msg.contains("line 3") && msg.contains("`gx`"), "{msg}");
        for (text, expected) in [
            (
                "t,gx\n0,1\n0.01,1e300\n",
                "line 3: column `gx`: expected zero or a magnitude between 1e-75 and 1e75, found `1e300`",
            ),
            // 1e80 white noise gave nonsense estimates (weights 1/width² ≈ 1/|x|⁴ overflow)
            ("t,gx\n0,1\n0.01,-2e75\n", "line 3: column `gx`: expected zero or a magnitude between 1e-75 and 1e75, found `-2e75`"),
            ("t,gx\n0,0\n0.01,1e-76\n", "line 3: column `gx`: expected zero or a magnitude between 1e-75 and 1e75, found `1e-76`"),
            ("t,gx\n0,1\n1e80,1\n", "line 3: column `t`: expected zero or a magnitude between"),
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
        // in mg: the noise of 3 "m/s²" looks like motion, but the unit is the mistake
        let mut mg = String::from("t,ax,ay,az\n");
        for k in 0..20_000 {
            let t = f64::from(k) * 0.01;
            let z = 3.0 * noise() - 1000.0;
            mg.push_str(&format!("{t},{},{},{z}\n", 3.0 * noise(), 3.0 * noise()));
        }
        let mg = write(&dir, "mg.csv", &mg);
        let msg = run(white_noise_args(
            &mg,
            &out,
            AccelUnit::MetrePerSecondSquared,
        ))
        .unwrap_err()
        .to_string();
        assert!(
            msg.starts_with(&format!(
                "{}: the accelerometer's readings have a mean magnitude of 1000.",
                mg.display()
            )),
            "{msg}"
        );
    }

    /// `--model MODEL` on INPUT, the other options at their defaults.
    fn model_args(input: &Path, model: &str) -> Args {
        Args {
            model: vec![model.into()],
            settings_out: None,
            json: false,
            ..white_noise_args(
                input,
                Path::new("unused.toml"),
                AccelUnit::MetrePerSecondSquared,
            )
        }
    }

    fn record(text: &str) -> Times {
        Times {
            t: text.split(',').map(|v| v.parse().unwrap()).collect(),
            lines: (2..).take(text.split(',').count()).collect(),
        }
    }

    /// A gap or a burst of samples is refused at its line; jitter as large as the simulator's
    /// and the BROAD records pass.
    #[test]
    fn time_steps_far_from_the_median_are_refused() {
        let x = Path::new("x.csv");
        let msg = check_steps(&record("0,0.01,0.02,3600.03,3600.04"), x)
            .unwrap_err()
            .to_string();
        assert_eq!(msg, "x.csv: line 5: column `t`: time step 3600.01 s, expected 0.05 … 1.95 times the median step 0.01 s (a gap or a burst of samples: --rate HZ analyses them as contiguous)");
        // one sample missing, and two samples 0.1 ms apart
        assert!(check_steps(&record("0,0.01,0.03,0.04,0.05"), x).is_err());
        let msg = check_steps(&record("0,0.01,0.02,0.0201,0.03,0.04"), x)
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("line 5: column `t`: time step 0.0001 s"),
            "{msg}"
        );
        check_steps(&record("0,0.019,0.02,0.039,0.04,0.059"), x).unwrap();
        check_steps(&record("0"), x).unwrap();
        // the simulator's largest jitter: ±0.45/fs at each instant
        let mut scenario = dlkf_sim::Scenario::builtin("static").unwrap();
        scenario.samples = Some(20_000);
        scenario.timestamp_jitter_s = Some(1.0 / scenario.sample_rate_hz);
        let t: Vec<f64> = scenario
            .simulate(0)
            .unwrap()
            .map(|s| s.unwrap().t)
            .collect();
        let jittered = Times {
            lines: (2..).take(t.len()).collect(),
            t,
        };
        let (median, steps) = (
            median_step(&jittered.t).unwrap(),
            jittered.t.windows(2).map(|w| w[1] - w[0]),
        );
        let widest = steps.fold([f64::INFINITY, 0.0], |[lo, hi], d| [lo.min(d), hi.max(d)]);
        assert!(
            widest[0] < 0.2 * median && widest[1] > 1.8 * median,
            "{widest:?}"
        );
        check_steps(&jittered, x).unwrap();
        let broad = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/broad");
        for entry in std::fs::read_dir(broad).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "gz") {
                let r = read_columns(&path, Some(&["gx".into()]), &mut |_| {}).unwrap();
                check_steps(&r.times.unwrap(), &path).unwrap();
            }
        }
    }

    /// A gap in `t` stops the analysis, unless --rate says to take the samples as contiguous.
    #[test]
    fn a_gap_in_the_record_needs_the_rate() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t,gx\n");
        let mut noise = unit_noise(4);
        for k in 0..20_000 {
            let t = k as f64 * 0.01 + if k >= 10_000 { 3600.0 } else { 0.0 };
            text.push_str(&format!("{t},{}\n", 2e-3 * noise()));
        }
        let input = write(&dir, "gap.csv", &text);
        let msg = format!("{:#}", run(model_args(&input, "wn")).unwrap_err());
        assert!(
            msg.contains("gap.csv: line 10002: column `t`: time step 3600.01 s"),
            "{msg}"
        );
        run(Args {
            rate: Some(100.0),
            ..model_args(&input, "wn")
        })
        .unwrap();
    }

    #[test]
    fn messages_name_the_file_and_count_in_the_singular() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            (samples(1), samples(2)),
            ("1 sample".into(), "2 samples".into())
        );
        // a constant (saturated) column is a data problem
        let mut text = String::from("t,gx\n");
        for k in 0..5000 {
            text.push_str(&format!("{},0.5\n", k as f64 * 0.01));
        }
        let constant = write(&dir, "const.csv", &text);
        let msg = format!("{:#}", run(model_args(&constant, "wn")).unwrap_err());
        assert!(
            msg.contains("const.csv: column `gx`: every reading is 0.5, expected a noise record (a constant column: a saturated"),
            "{msg}"
        );
        let one = write(&dir, "one.csv", "gx\n1\n");
        let msg = format!(
            "{:#}",
            run(Args {
                rate: Some(100.0),
                ..model_args(&one, "wn")
            })
            .unwrap_err()
        );
        assert!(
            msg.contains("one.csv: 1 sample, expected at least 4"),
            "{msg}"
        );
        // no white-noise estimate for --settings-out: the file is named
        // a random walk: no -½ slope on the Allan curve
        let (mut text, mut walk) = (String::from("t,gx\n"), 0.0);
        let mut noise = unit_noise(5);
        for k in 0..64 {
            walk += 1e-3 * noise();
            text.push_str(&format!("{},{walk}\n", k as f64 * 0.01));
        }
        let short = write(&dir, "n64.csv", &text);
        let out = dir.path().join("x.toml");
        let args = Args {
            model: vec!["gm".into()],
            ..white_noise_args(&short, &out, AccelUnit::MetrePerSecondSquared)
        };
        let msg = format!("{:#}", run(args).unwrap_err());
        assert!(
            msg.contains("n64.csv: column `gx`: no white-noise estimate"),
            "{msg}"
        );
        assert!(!out.exists());
    }

    fn parameter(name: &'static str, kind: TermKind, ci: Option<(f64, f64)>) -> ParameterEstimate {
        ParameterEstimate {
            term: 0,
            kind,
            name,
            estimate: 0.5,
            std_error: ci.map(|(l, h)| (h - l) / 3.92),
            ci_low: ci.map(|c| c.0),
            ci_high: ci.map(|c| c.1),
        }
    }

    /// Printed intervals lie in the parameter's range; a term with a parameter that is not
    /// identifiable (a φ, a γ²) has no physical value.
    #[test]
    fn intervals_and_physical_terms_stay_meaningful() {
        let phi = parameter("phi", TermKind::Ar1, Some((0.9667, 1.0155)));
        assert_eq!(
            fmt_ci(&phi, 6),
            "(9.667000e-1; 1.000000e0) clipped at the edge"
        );
        let var = parameter("sigma2", TermKind::White, Some((-5.36e-6, 8.72e-6)));
        assert_eq!(
            fmt_ci(&var, 6),
            "(0.000000e0; 8.720000e-6) clipped at the edge"
        );
        let inside = parameter("sigma2", TermKind::White, Some((1.0, 2.0)));
        assert_eq!(fmt_ci(&inside, 6), "(1.000000e0; 2.000000e0)");
        let loose = parameter("phi", TermKind::Ar1, None);
        assert_eq!(fmt_ci(&loose, 6), "(not identifiable)");
        let spec = ModelSpec::parse("ar1").unwrap();
        let mut fit = GmwmFit {
            model: spec.model(&[1.0 - 1e-15, 1e-12]),
            parameters: vec![
                loose,
                parameter("sigma2", TermKind::Ar1, Some((0.5e-12, 1.5e-12))),
            ],
            objective: 1.0,
            chi_square: None,
            dof: 10,
            p_value: None,
            fitted: vec![],
        };
        assert!(physical_of(&fit, 0, 100.0).is_none());
        assert_eq!(
            physical_text(TermKind::Ar1, physical_of(&fit, 0, 100.0), true),
            "GM not identifiable, so no correlation time or σ_GM"
        );
        assert!(fit_json(&spec, &fit, 100.0)["physical"][0].is_null());
        fit.parameters[0] = phi;
        assert!(physical_of(&fit, 0, 100.0).is_some());
        assert_eq!(
            fit_json(&spec, &fit, 100.0)["parameters"][0]["ci95"][1],
            1.0
        );
        // a random walk's γ² without an interval has no K (it had one)
        let spec = ModelSpec::parse("rw").unwrap();
        let mut fit = GmwmFit {
            model: spec.model(&[1e-10]),
            parameters: vec![parameter("gamma2", TermKind::RandomWalk, None)],
            ..fit
        };
        assert_eq!(
            physical_text(TermKind::RandomWalk, physical_of(&fit, 0, 100.0), true),
            "random walk not identifiable, so no K"
        );
        assert!(fit_json(&spec, &fit, 100.0)["physical"][0].is_null());
        fit.parameters[0] = parameter("gamma2", TermKind::RandomWalk, Some((0.5e-10, 1.5e-10)));
        let text = physical_text(TermKind::RandomWalk, physical_of(&fit, 0, 100.0), true);
        assert!(text.starts_with("K 1.0000e-4 u/√s"), "{text}");
    }

    /// A white-noise variance without an interval is refused as well as one whose interval
    /// includes 0.
    #[test]
    fn only_an_identified_white_noise_is_written() {
        let spec = ModelSpec::parse("wn+qn+rw+dr+gm").unwrap();
        let loose = parameter("sigma2", TermKind::White, None);
        let msg = identified("gx", &spec, &loose).unwrap_err().to_string();
        assert!(
            msg.contains("model wn+qn+rw+dr+ar1 is poorly determined (it is not identifiable)"),
            "{msg}"
        );
        let low = parameter("sigma2", TermKind::White, Some((-1.0, 2.0)));
        let msg = identified("gx", &spec, &low).unwrap_err().to_string();
        assert!(
            msg.contains("(its 95% interval (-1.0000e0; 2.0000e0) includes 0)"),
            "{msg}"
        );
        let good = parameter("sigma2", TermKind::White, Some((0.25, 0.75)));
        assert_eq!(identified("gx", &spec, &good).unwrap(), 0.5);
    }

    /// The goodness of fit is printed for every model, a drift model's too (its `rᵀΣ⁺r` is
    /// calibrated); one the fit could not evaluate reads "undefined" and is null in JSON.
    #[test]
    fn goodness_of_fit_text_and_json() {
        let spec = ModelSpec::parse("wn+dr").unwrap();
        let fit = GmwmFit {
            model: spec.model(&[1.0, 1e-5]),
            parameters: vec![],
            objective: 1.0,
            chi_square: None,
            dof: 10,
            p_value: None,
            fitted: vec![],
        };
        assert_eq!(fit_text(&fit), "χ² undefined on 10 dof");
        let json = fit_json(&spec, &fit, 100.0);
        assert!(json["chi_square"].is_null() && json["p_value"].is_null());
        let fit = GmwmFit {
            chi_square: Some(12.345),
            p_value: Some(0.5),
            ..fit
        };
        assert_eq!(fit_text(&fit), "χ² 12.35 on 10 dof (p = 0.500)");
        assert_eq!(fit_json(&spec, &fit, 100.0)["chi_square"], 12.345);
    }

    /// --settings-out refuses a white-noise variance the model cannot pin down (white noise
    /// fitted with wn+gm, whose GM term can stand in for it), and a record without any column
    /// it derives settings from; --model wn writes the file.
    #[test]
    fn settings_out_refuses_what_it_cannot_derive() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t,gx,wx\n");
        let mut noise = unit_noise(6);
        for k in 0..20_000 {
            text.push_str(&format!(
                "{},{},{}\n",
                k as f64 * 0.01,
                2e-3 * noise(),
                noise()
            ));
        }
        let input = write(&dir, "white.csv", &text);
        let out = dir.path().join("w.toml");
        let with = |model: &str, columns: &str| Args {
            model: vec![model.into()],
            columns: Some(vec![columns.into()]),
            ..white_noise_args(&input, &out, AccelUnit::MetrePerSecondSquared)
        };
        let msg = format!("{:#}", run(with("wn+gm", "gx")).unwrap_err());
        assert!(
            msg.contains("white.csv: column `gx`: the white-noise variance "),
            "{msg}"
        );
        assert!(
            msg.contains(" of model wn+ar1 is poorly determined ("),
            "{msg}"
        );
        assert!(
            msg.contains("expected a simpler model such as --model wn (or the default models)"),
            "{msg}"
        );
        assert!(!out.exists());
        let msg = format!("{:#}", run(with("wn", "wx")).unwrap_err());
        assert!(msg.contains("white.csv: --settings-out: none of the analysed columns (wx) is one of gx,gy,gz,ax,ay,az,mx,my,mz, so nothing could be derived for the settings file"), "{msg}");
        assert!(!out.exists());
        run(with("wn", "gx")).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("# Not measured (their columns are not in the file or not in --columns), so defaults: gyro_noise_density[1] (gy), gyro_noise_density[2] (gz), accel_noise_std (ax,ay,az), mag_noise_std (mx,my,mz).\n"), "{text}");
        // the time column is no sensor column
        let msg = format!("{:#}", run(with("wn", "t")).unwrap_err());
        assert!(msg.contains("--columns: `t` is the time column"), "{msg}");
    }
}
