//! `dlkf calib mag|accel|gyro`: estimate a sensor calibration from a recording, print the fit
//! and its quality, merge it into a calibration file (`ImuCalibration<f64>` as TOML) and
//! optionally plot the raw and corrected samples. See docs/calibration.md.

use crate::figure::{Axis, Colour, Figure, Panel, Series};
use anyhow::Context;
use dlkf::{Calibration, ImuCalibration, Vec3};
use dlkf_calib::file::{self, Section};
use dlkf_calib::{
    AccelFit, AccelModel, AccelSettings, Alignment, DipSign, FitQuality, GyroFit, GyroSettings,
    Hemisphere, ImuSample, MagFit, MagModel, MagSettings, StaticDetector,
};
use std::path::{Path, PathBuf};

/// The magnetometer's unit as printed: the input's, whatever it is (µT by convention).
const MAG_UNIT: &str = "(input unit)";

/// Which sensor to calibrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// Magnetometer: hard/soft iron, alignment to the accelerometer, field magnitude and dip.
    Mag,
    /// Accelerometer: offsets, scale factors, cross-axis terms from static poses.
    Accel,
    /// Gyroscope: bias from static segments.
    Gyro,
}

/// The fitted model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// mag: ellipsoid, falling back to the sphere on poor coverage (with a warning); accel:
    /// full with ≥ 9 poses, else diagonal.
    Auto,
    /// mag only: hard-iron offset and soft-iron matrix.
    Ellipsoid,
    /// mag only: hard-iron offset only.
    Sphere,
    /// accel only: offsets, scale factors and cross-axis terms.
    Full,
    /// accel only: offsets and scale factors.
    Diagonal,
}

/// The magnetic hemisphere of the recording, for the sign of the dip.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HemisphereArg {
    /// North of the magnetic equator: the dip must be positive (field pointing down).
    North,
    /// South of the magnetic equator: the dip must be negative (field pointing up).
    South,
}

impl From<HemisphereArg> for Hemisphere {
    fn from(h: HemisphereArg) -> Self {
        match h {
            HemisphereArg::North => Hemisphere::North,
            HemisphereArg::South => Hemisphere::South,
        }
    }
}

/// Arguments of `dlkf calib`.
#[derive(clap::Args)]
pub struct Args {
    /// The sensor to calibrate.
    #[arg(value_enum)]
    pub target: Target,
    /// CSV recording with header t,gx,gy,gz,ax,ay,az and optionally mx,my,mz (s, rad/s, m/s²,
    /// magnetometer units: µT by convention, the unit the calibration is then in).
    #[arg(long)]
    pub input: PathBuf,
    /// Units and column names of the input.
    #[command(flatten)]
    pub input_columns: super::imu_input::ImuColumns,
    /// Calibration file to write; an existing file is merged (its other sections are kept) and,
    /// for `mag`, its accelerometer section corrects the static poses of the alignment.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Figure of the raw and corrected samples (PNG or SVG by extension).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Model to fit.
    #[arg(long, value_enum, default_value_t = ModelArg::Auto)]
    pub model: ModelArg,
    /// mag only: the magnetic hemisphere of the recording. A fitted dip of the other sign, 10°
    /// or more from zero, is then an error (a reversed magnetometer axis); closer to the magnetic
    /// equator, a warning. Default: not known (a negative dip is a warning naming both causes).
    #[arg(long, value_enum)]
    pub hemisphere: Option<HemisphereArg>,
    /// Local gravity magnitude, m/s²: the accelerometer's poses are fitted to it, and every
    /// target checks the accelerometer's unit against it.
    #[arg(long, default_value_t = dlkf::STANDARD_GRAVITY, value_parser = super::usage::gravity)]
    pub gravity: f64,
    /// Static detector: sliding window length, s.
    #[arg(long, default_value_t = StaticDetector::default().window_s, value_parser = super::usage::positive)]
    pub static_window: f64,
    /// Static detector: largest per-axis gyro standard deviation in a window, rad/s.
    #[arg(long, default_value_t = StaticDetector::default().gyro_std_max, value_parser = super::usage::positive)]
    pub static_gyro_std: f64,
    /// Static detector: largest per-axis accelerometer standard deviation in a window, m/s².
    #[arg(long, default_value_t = StaticDetector::default().accel_std_max, value_parser = super::usage::positive)]
    pub static_accel_std: f64,
    /// Static detector: largest per-axis magnetometer standard deviation in a window, in the
    /// input's magnetometer unit (default: magnetometer not used by the detector).
    #[arg(long, value_parser = super::usage::positive)]
    pub static_mag_std: Option<f64>,
    /// Static detector: shortest static segment kept, s.
    #[arg(long, default_value_t = StaticDetector::default().min_duration_s, value_parser = super::usage::positive)]
    pub static_min_duration: f64,
}

/// Runs `dlkf calib`.
pub fn run(args: Args) -> anyhow::Result<()> {
    for (flag, output) in [("--output", &args.output), ("--plot", &args.plot)] {
        if let Some(output) = output {
            super::usage::file_only(flag, output)?;
            dlkf_io::check_not_input(output, &args.input)?;
        }
    }
    if let Some(output) = args.output.as_deref().filter(|p| p.is_dir()) {
        return Err(super::usage::usage(format!(
            "--output {}: is a directory, expected a calibration file name",
            output.display()
        )));
    }
    if args.output.is_some() && args.output == args.plot {
        return Err(super::usage::usage(
            "--output and --plot name the same file, expected two different files",
        ));
    }
    if let Some(plot) = &args.plot {
        crate::figure::FigureFormat::of(plot)?;
    }
    let choice = choose(args.target, args.model)?;
    if args.hemisphere.is_some() && args.target != Target::Mag {
        return Err(super::usage::usage(
            "--hemisphere applies to `calib mag` only (the sign of the dip)",
        ));
    }
    let hemisphere = args.hemisphere.map(Hemisphere::from);
    let options = args.input_columns.reader_options(false, true);
    let Recording {
        samples,
        lines,
        has_magnetometer,
    } = read_samples(&args.input, &options)?;
    if matches!(choice, Choice::Mag(_)) && !has_magnetometer {
        anyhow::bail!(
            "{}: the header has no magnetometer columns ({}), expected them for `calib mag`",
            args.input.display(),
            ["mx", "my", "mz"]
                .map(|c| options.columns.header_name(c))
                .join(", ")
        );
    }
    let check = dlkf_io::UnitCheck::new(args.gravity).with_time_unit(args.input_columns.time_unit);
    check_units(&args.input, &samples, check, &choice)?;
    let existing = match &args.output {
        Some(p) if p.exists() => read_calibration(p, args.target)?,
        _ => ImuCalibration::default(),
    };
    let detector = StaticDetector {
        window_s: args.static_window,
        gyro_std_max: args.static_gyro_std,
        accel_std_max: args.static_accel_std,
        mag_std_max: args.static_mag_std,
        min_duration_s: args.static_min_duration,
    };
    out!("static detector: {}", detector.describe());
    let (section, figure) = match choice {
        Choice::Mag(model) => calibrate_mag(
            &samples,
            existing.accel.as_ref(),
            model,
            detector,
            hemisphere,
        ),
        Choice::Accel(model) => calibrate_accel(&samples, model, args.gravity, detector),
        Choice::Gyro => calibrate_gyro(&samples, detector),
    }
    .map_err(|e| {
        let at = place(&e, &lines, &options.columns);
        let what = format!(
            "{}{at}: {} calibration",
            args.input.display(),
            sensor(args.target)
        );
        anyhow::Error::new(e).context(what)
    })?;
    // after the fit: a glitch that refuses the fit is named by its error instead
    if let Some(w) = spike_warning(&args.input, &samples, &detector, &lines, &options.columns) {
        eprintln!("dlkf: warning: {w}");
    }
    // both outputs are made before either is moved into place
    let plot = args.plot.as_deref().map(|p| figure.render(p)).transpose()?;
    let stale = args
        .output
        .as_deref()
        .and_then(|p| stale_warning(p, &existing, &section));
    let calibration = args
        .output
        .as_deref()
        .map(|p| calibration_file(p, &file::merge(existing, section)))
        .transpose()?;
    for (what, staged) in [("plot", plot), ("calibration", calibration)] {
        if let Some(staged) = staged {
            let path = staged.destination().to_path_buf();
            staged.persist()?;
            out!("{what} written to {}", path.display());
        }
    }
    if let Some(w) = stale {
        eprintln!("dlkf: warning: {w}");
    }
    Ok(())
}

/// The warning for a new accelerometer calibration written into `output` whose `[mag]`
/// alignment was fitted with the previous one ([`file::stale_mag_alignment`]).
fn stale_warning(
    output: &Path,
    existing: &ImuCalibration<f64>,
    section: &Section,
) -> Option<String> {
    let dip = file::stale_mag_alignment(existing, section)?;
    let previous = if existing.accel.is_some() {
        "the previous accelerometer calibration"
    } else {
        "the raw accelerometer (no [accel] section then)"
    };
    Some(format!(
        "{}: its [mag] alignment (dip {:.1}°) was fitted with {previous}, not the one written now: refit it with `dlkf calib mag --input <the magnetometer recording> --output {}`",
        output.display(),
        dip.to_degrees(),
        output.display()
    ))
}

/// Where in the file an error about one reading or one column lies: `: line L: column `mx``
/// for an outlier, `: column `ax`` for a saturated axis, else nothing.
fn place(e: &dlkf_calib::CalibError, lines: &[u64], columns: &dlkf_io::ColumnMap) -> String {
    use dlkf_calib::CalibError;
    match e {
        CalibError::Outlier {
            sensor,
            index,
            axis,
            ..
        } => row_place(*sensor, *index, *axis, lines, columns),
        CalibError::Saturated { sensor, axis, .. } => {
            format!(": column `{}`", column(*sensor, *axis, columns))
        }
        _ => String::new(),
    }
}

/// `: line L: column `gx``: where the reading of `sensor` on `axis` in sample `index` lies.
fn row_place(
    sensor: dlkf_calib::Sensor,
    index: usize,
    axis: usize,
    lines: &[u64],
    columns: &dlkf_io::ColumnMap,
) -> String {
    let line = lines
        .get(index)
        .map_or(String::new(), |l| format!(": line {l}"));
    format!("{line}: column `{}`", column(sensor, axis, columns))
}

/// The header name of `sensor`'s column on `axis`.
fn column(sensor: dlkf_calib::Sensor, axis: usize, columns: &dlkf_io::ColumnMap) -> String {
    use dlkf_calib::Sensor;
    let prefix = match sensor {
        Sensor::Gyro => "g",
        Sensor::Accel => "a",
        _ => "m",
    };
    columns
        .header_name(&format!("{prefix}{}", ["x", "y", "z"][axis.min(2)]))
        .to_string()
}

/// The warning for the rows that break a static run on their own
/// ([`StaticDetector::spikes`]): the first one by its line and column, and how many more there
/// are; `None` when there is none (or the detector fails, which the fit then reports).
fn spike_warning(
    input: &Path,
    samples: &[ImuSample],
    detector: &StaticDetector,
    lines: &[u64],
    columns: &dlkf_io::ColumnMap,
) -> Option<String> {
    let spikes = detector.spikes(samples).ok()?;
    let first = spikes.first()?;
    let more = match spikes.len() - 1 {
        0 => String::new(),
        1 => " (and 1 more such row)".to_string(),
        n => format!(" (and {n} more such rows)"),
    };
    Some(format!(
        "{}{}: the reading {:?} breaks a static segment, unlike the rows either side (a glitch?): it is left out of the static segments with half a window on each side{more}",
        input.display(),
        row_place(first.sensor, first.index, first.axis, lines, columns),
        first.value,
    ))
}

fn sensor(t: Target) -> dlkf_calib::Sensor {
    match t {
        Target::Mag => dlkf_calib::Sensor::Mag,
        Target::Accel => dlkf_calib::Sensor::Accel,
        Target::Gyro => dlkf_calib::Sensor::Gyro,
    }
}

/// The fit to run: the sensor with its model.
enum Choice {
    Mag(MagModel),
    Accel(AccelModel),
    Gyro,
}

/// Checks that the model belongs to the sensor.
fn choose(target: Target, model: ModelArg) -> anyhow::Result<Choice> {
    Ok(match target {
        Target::Mag => Choice::Mag(mag_model(model)?),
        Target::Accel => Choice::Accel(accel_model(model)?),
        Target::Gyro if model == ModelArg::Auto => Choice::Gyro,
        Target::Gyro => {
            return Err(super::usage::usage(
                "--model does not apply to the gyroscope (bias only)",
            ))
        }
    })
}

fn calibrate_mag(
    samples: &[ImuSample],
    accel: Option<&Calibration<f64>>,
    model: MagModel,
    detector: StaticDetector,
    hemisphere: Option<Hemisphere>,
) -> Result<(Section, Figure), dlkf_calib::CalibError> {
    let settings = MagSettings {
        model,
        detector,
        hemisphere,
        ..MagSettings::default()
    };
    if accel.is_some() {
        out!("using the accelerometer calibration of the output file for the alignment");
    }
    let fit = dlkf_calib::fit_mag(samples, accel, &settings)?;
    print_mag(&fit, hemisphere, accel.is_some());
    let raw: Vec<Vec3<f64>> = samples.iter().filter_map(|s| s.mag).collect();
    let fig = sphere_figure(
        "Magnetometer",
        MAG_UNIT,
        &raw,
        &fit.calibration,
        fit.field_norm,
    );
    let section = Section::Mag {
        calibration: fit.calibration,
        field_norm: fit.field_norm,
        dip: fit.dip(),
    };
    Ok((section, fig))
}

fn calibrate_accel(
    samples: &[ImuSample],
    model: AccelModel,
    gravity: f64,
    detector: StaticDetector,
) -> Result<(Section, Figure), dlkf_calib::CalibError> {
    let settings = AccelSettings {
        gravity,
        model,
        detector,
        ..AccelSettings::default()
    };
    let fit = dlkf_calib::fit_accel(samples, &settings)?;
    print_accel(&fit);
    let title = "Accelerometer (static poses)";
    let fig = sphere_figure(title, "m/s²", &fit.poses, &fit.calibration, gravity);
    Ok((Section::Accel(fit.calibration), fig))
}

fn calibrate_gyro(
    samples: &[ImuSample],
    detector: StaticDetector,
) -> Result<(Section, Figure), dlkf_calib::CalibError> {
    let fit = dlkf_calib::fit_gyro(samples, &GyroSettings { detector })?;
    print_gyro(&fit);
    for (axis, _) in ["x", "y", "z"]
        .iter()
        .zip(fit.constant_axes)
        .filter(|(_, c)| *c)
    {
        eprintln!(
            "dlkf: warning: gyro axis {axis} reads the same value in every static sample: a quantisation step coarser than the noise (the bias is then known to one step), or a stuck or saturated sensor"
        );
    }
    Ok((Section::Gyro(fit.calibration), gyro_figure(samples, &fit)))
}

fn mag_model(m: ModelArg) -> anyhow::Result<MagModel> {
    Ok(match m {
        ModelArg::Auto => MagModel::Auto,
        ModelArg::Ellipsoid => MagModel::Ellipsoid,
        ModelArg::Sphere => MagModel::Sphere,
        other => {
            return Err(super::usage::usage(format!(
                "--model {} is for the accelerometer; mag takes auto, ellipsoid or sphere",
                model_name(other)
            )))
        }
    })
}

fn accel_model(m: ModelArg) -> anyhow::Result<AccelModel> {
    Ok(match m {
        ModelArg::Auto => AccelModel::Auto,
        ModelArg::Full => AccelModel::Full,
        ModelArg::Diagonal => AccelModel::Diagonal,
        other => {
            return Err(super::usage::usage(format!(
                "--model {} is for the magnetometer; accel takes auto, full or diagonal",
                model_name(other)
            )))
        }
    })
}

/// The name of a model as typed on the command line.
fn model_name(m: ModelArg) -> String {
    format!("{m:?}").to_lowercase()
}

/// The recording's units checked by `check` (a fresh dlkf_io::UnitCheck): an accelerometer far from gravity is an
/// error for the accelerometer's calibration (its poses would be fitted to the wrong sphere)
/// and a warning otherwise; a gyro that does not turn the readings is a warning (the
/// magnetometer's readings: not for the magnetometer's calibration, which aligns its axes).
fn check_units(
    input: &Path,
    samples: &[ImuSample],
    mut check: dlkf_io::UnitCheck,
    choice: &Choice,
) -> anyhow::Result<()> {
    for s in samples {
        check.add(&dlkf_io::ImuSample {
            t: s.t,
            gyro: s.gyro,
            accel: Some(s.accel),
            mag: s.mag,
        });
    }
    let file = input.display().to_string();
    match check.problem() {
        Some(p @ dlkf_io::UnitProblem::AccelMagnitude { .. })
            if matches!(choice, Choice::Accel(_)) =>
        {
            anyhow::bail!("{file}: {p}")
        }
        // the magnetometer's fit takes its axes to the accelerometer's (the alignment), and
        // `dlkf filter` checks the calibrated readings again
        Some(dlkf_io::UnitProblem::Magnetometer(_)) if matches!(choice, Choice::Mag(_)) => {}
        Some(p) => super::imu_input::warn(&file, &p),
        None => {}
    }
    Ok(())
}

/// A whole recording as `calib` fits it.
struct Recording {
    samples: Vec<ImuSample>,
    /// The line (1-based) of every sample in the file.
    lines: Vec<u64>,
    /// Whether the header has magnetometer columns.
    has_magnetometer: bool,
}

/// Reads the whole recording (strict: a NaN is an error with its line and column).
fn read_samples(path: &Path, options: &dlkf_io::ImuReaderOptions) -> anyhow::Result<Recording> {
    let mut reader = dlkf_io::ImuReader::open(path, options)?;
    let mut out = Vec::new();
    let mut lines = Vec::new();
    // a slower accelerometer: rows between its readings hold the last one; rows before the first
    // reading are skipped
    let mut last_accel = None;
    while let Some(s) = reader.next_sample()? {
        last_accel = s.accel.or(last_accel);
        if let Some(accel) = last_accel {
            out.push(ImuSample {
                t: s.t,
                gyro: s.gyro,
                accel,
                mag: s.mag,
            });
            lines.push(reader.line());
        }
    }
    Ok(Recording {
        samples: out,
        lines,
        has_magnetometer: reader.has_magnetometer(),
    })
}

/// Reads the calibration file to merge into, with the warnings about the sections this run
/// keeps (the `target`'s own section is replaced, so what it holds does not matter).
fn read_calibration(path: &Path, target: Target) -> anyhow::Result<ImuCalibration<f64>> {
    let cal = dlkf_io::load_calibration(path)?;
    let mut kept = cal;
    match target {
        Target::Mag => kept.mag = None,
        Target::Accel => kept.accel = None,
        Target::Gyro => kept.gyro = None,
    }
    super::imu_input::warn_calibration(path, &kept);
    Ok(cal)
}

/// The calibration file's text, staged for `path`.
fn calibration_file(path: &Path, cal: &ImuCalibration<f64>) -> anyhow::Result<dlkf_io::TempPath> {
    let text = file::to_toml(cal).context("cannot serialise the calibration")?;
    Ok(dlkf_io::staged_file(path, text.as_bytes())?)
}

/// `x` with five significant digits: fixed decimals from 0.01 to 1e5, else the exponent form
/// (a field in tesla, 5e-5, would be 0.0000 with four decimals).
fn significant(x: f64) -> String {
    if (0.01..1e5).contains(&x.abs()) {
        let decimals = (4 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.4e}")
    }
}

fn print_calibration(c: &Calibration<f64>, unit: &str) {
    let o = c.offset;
    let o = o.map(significant);
    out!("offset b = [{}, {}, {}] {unit}", o[0], o[1], o[2]);
    out!("matrix M (u_c = M·(u − b)):");
    for r in &c.matrix {
        out!("  [{:>12.8}, {:>12.8}, {:>12.8}]", r[0], r[1], r[2]);
    }
}

fn print_quality(q: &FitQuality, unit: &str, coverage_of: &str) {
    let spread = |s: &dlkf_calib::NormSpread| {
        format!(
            "mean {} {unit}, std {} {unit} ({:.3} %), max dev {} {unit}",
            significant(s.mean),
            significant(s.std),
            100.0 * s.relative_std(),
            significant(s.max_abs_dev)
        )
    };
    out!("norm before: {}", spread(&q.before));
    out!("norm after:  {}", spread(&q.after));
    out!("coverage: {:.0} % of {coverage_of}", 100.0 * q.coverage);
    out!("condition number: {:.2}", q.condition);
}

fn print_mag(fit: &MagFit, hemisphere: Option<Hemisphere>, accel_calibrated: bool) {
    if let Some(why) = &fit.fallback {
        eprintln!(
            "dlkf: warning: ellipsoid fit refused, fell back to the sphere (hard iron only): {why}"
        );
    }
    out!("magnetometer model: {:?}", fit.model);
    print_calibration(&fit.calibration, MAG_UNIT);
    out!(
        "field magnitude ‖h‖ = {} {MAG_UNIT}",
        significant(fit.field_norm)
    );
    match &fit.alignment {
        Alignment::Aligned {
            dip,
            dip_residual_std,
            poses,
            condition,
            ..
        } => {
            out!(
                "aligned to the accelerometer from {poses} static poses: dip {:.3}° (scatter {:.3}°), condition {:.1}",
                dip.to_degrees(), dip_residual_std.to_degrees(), condition
            );
        }
        Alignment::Skipped(why) => {
            let unchecked = if hemisphere.is_some() {
                " (so --hemisphere was not checked)"
            } else {
                ""
            };
            eprintln!(
                "dlkf: warning: magnetometer not aligned to the accelerometer, no dip{unchecked}: {why}"
            )
        }
    }
    print_quality(&fit.quality, MAG_UNIT, "72 equal-area cells");
    let scatter = dip_scatter_warning(fit, accel_calibrated);
    mag_warnings(fit, hemisphere)
        .iter()
        .chain(&scatter)
        .for_each(|w| eprintln!("dlkf: warning: {w}"));
}

/// The scatter of the per-pose dips above which the alignment is suspect, rad: 0.5°, where the
/// simulated records with a calibrated accelerometer scatter by about 0.03° and an uncalibrated
/// one (2.6 % norm spread) by about 1.3°.
const DIP_SCATTER_MAX: f64 = 0.5 * core::f64::consts::PI / 180.0;

/// The warning about per-pose dips that scatter beyond [`DIP_SCATTER_MAX`], naming the likely
/// cause: with `accel_calibrated` false, the accelerometer's own errors.
fn dip_scatter_warning(fit: &MagFit, accel_calibrated: bool) -> Option<String> {
    let Alignment::Aligned {
        dip_residual_std, ..
    } = fit.alignment
    else {
        return None;
    };
    let cause = if accel_calibrated {
        "a field disturbed during the recording, or poses that were not still"
    } else {
        "the accelerometer is not calibrated (no [accel] section in the output file): run `dlkf calib accel` into it first, then `dlkf calib mag` again"
    };
    (dip_residual_std > DIP_SCATTER_MAX).then(|| {
        format!(
            "the per-pose dips scatter by {:.2}°, more than {:.1}°: the alignment and the dip are doubtful; {cause}",
            dip_residual_std.to_degrees(),
            DIP_SCATTER_MAX.to_degrees()
        )
    })
}

/// The warnings about a magnetometer fit that was returned: a negative dip with the hemisphere
/// not given (the southern hemisphere, or a reversed axis), a dip against the hemisphere given
/// but near the magnetic equator (no evidence), and a corrected norm that scatters beyond
/// [`dlkf_calib::MAX_RELATIVE_RESIDUAL`] of the field.
fn mag_warnings(fit: &MagFit, hemisphere: Option<Hemisphere>) -> Vec<String> {
    let mut out = Vec::new();
    let dip = fit.dip().unwrap_or(0.0).to_degrees();
    match (fit.dip_sign(hemisphere), hemisphere) {
        (Some(DipSign::Ambiguous), _) => out.push(format!(
            "dip {dip:.1}°: right in the southern hemisphere; in the northern, a magnetometer axis is reversed relative to the accelerometer's (check its column signs; --hemisphere north|south makes this an error or no warning)"
        )),
        (Some(DipSign::NearEquator), Some(h)) => out.push(format!(
            "dip {dip:.1}°, against the {h} hemisphere given, but within {:.0}° of the magnetic equator, where its sign is no evidence: a reversed magnetometer axis is not ruled out (check its column signs)",
            dlkf_calib::EQUATOR_DIP.to_degrees()
        )),
        _ => {}
    }
    if let Some(r) = fit.mismatch() {
        out.push(format!(
            "the corrected norm scatters by {:.2} % of the field (std), more than {} %: the {:?} model does not match the data (soft iron the sphere cannot correct, or a field disturbed during the recording); {}",
            100.0 * r,
            100.0 * dlkf_calib::MAX_RELATIVE_RESIDUAL,
            fit.model,
            dlkf_calib::Sensor::Mag.advice()
        ));
    }
    out
}

fn print_accel(fit: &AccelFit) {
    if let Some(why) = &fit.fallback {
        eprintln!("dlkf: warning: cross-axis terms not estimated (diagonal model): {why}");
    }
    out!(
        "accelerometer model: {:?}, {} static poses",
        fit.model,
        fit.poses.len()
    );
    print_calibration(&fit.calibration, "m/s²");
    print_quality(&fit.quality, "m/s²", "the six axis directions (±x, ±y, ±z)");
    if let Some(w) = exactly_determined(fit) {
        eprintln!("dlkf: warning: {w}");
    }
}

/// The warning for an accelerometer fit with no more poses than parameters: its norm after is
/// zero whatever the data.
fn exactly_determined(fit: &AccelFit) -> Option<String> {
    let parameters = if fit.model == AccelModel::Full { 9 } else { 6 };
    (fit.poses.len() <= parameters).then(|| {
        format!(
            "{} static poses for the {parameters} parameters of the {:?} model: no residual degrees of freedom, so the norm after checks nothing (add tilted poses)",
            fit.poses.len(),
            fit.model
        )
    })
}

fn print_gyro(fit: &GyroFit) {
    let dur: usize = fit.segments.iter().map(|s| s.len()).sum();
    out!(
        "gyroscope bias from {} static segments ({dur} samples)",
        fit.segments.len()
    );
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        out!(
            "  {axis}: bias {:+.6} rad/s ± {:.6} (1σ), noise std {:.6} rad/s",
            fit.bias[k],
            fit.bias_std_error[k],
            fit.noise_std[k]
        );
    }
}

/// At most this many points per series in a figure.
const MAX_POINTS: usize = 3000;

fn thin(v: &[Vec3<f64>]) -> Vec<Vec3<f64>> {
    let step = v.len().div_ceil(MAX_POINTS).max(1);
    v.iter().step_by(step).copied().collect()
}

/// Three 2-D projections (xy, xz, yz) of the raw and corrected samples with the fitted circle,
/// on square panels with the same range on both axes so that circles look round.
fn sphere_figure(
    name: &str,
    unit: &str,
    raw: &[Vec3<f64>],
    cal: &Calibration<f64>,
    radius: f64,
) -> Figure {
    let raw = thin(raw);
    let corrected: Vec<Vec3<f64>> = raw.iter().map(|u| cal.apply(*u)).collect();
    let (cx, cy): (Vec<f64>, Vec<f64>) = (0..=360)
        .map(|i| f64::from(i).to_radians())
        .map(|a| (radius * a.cos(), radius * a.sin()))
        .unzip();
    let values = raw.iter().chain(&corrected).flatten().copied();
    let (lo, hi) = values.fold((-radius, radius), |(l, h), v| (l.min(v), h.max(v)));
    let pad = 0.05 * (hi - lo);
    let axis =
        |k: usize| Axis::new(&axis_label(["x", "y", "z"][k], unit)).range(lo - pad, hi + pad);
    let col = |v: &[Vec3<f64>], k: usize| v.iter().map(|u| u[k]).collect::<Vec<f64>>();
    let mut fig = Figure::new(&format!("{name}: raw and corrected samples")).size(640, 600);
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let panel = Panel::new(axis(i), axis(j))
            .series(
                Series::points("raw", &col(&raw, i), &col(&raw, j))
                    .colour(Colour::GREY)
                    .width(1),
            )
            .series(Series::points("corrected", &col(&corrected, i), &col(&corrected, j)).width(1))
            .series(
                Series::dashed(&format!("fitted circle r = {radius:.3} {unit}"), &cx, &cy)
                    .colour(Colour::BLACK),
            );
        fig = fig.panel(panel);
    }
    fig
}

/// `name (unit)`, or `name (input unit)` for a unit already in parentheses.
fn axis_label(name: &str, unit: &str) -> String {
    if unit.starts_with('(') {
        format!("{name} {unit}")
    } else {
        format!("{name} ({unit})")
    }
}

/// The three gyro axes over time with the estimated bias.
fn gyro_figure(samples: &[ImuSample], fit: &GyroFit) -> Figure {
    let step = samples.len().div_ceil(4 * MAX_POINTS).max(1);
    let s: Vec<&ImuSample> = samples.iter().step_by(step).collect();
    let t: Vec<f64> = s.iter().map(|x| x.t).collect();
    let mut fig = Figure::new("Gyroscope: raw rate and estimated bias");
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let y: Vec<f64> = s.iter().map(|x| x.gyro[k]).collect();
        let b = vec![fit.bias[k]; t.len()];
        fig = fig.panel(
            Panel::new(
                Axis::new("time (s)"),
                Axis::new(&format!("g{axis} (rad/s)")),
            )
            .series(Series::line("raw", &t, &y).width(1))
            .series(Series::dashed("bias", &t, &b).colour(Colour::BLACK)),
        );
    }
    fig
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dlkf-sim scenario holding each pose (roll, pitch, yaw in degrees) 2 s with 1.5 s moves,
    /// with hard/soft iron, accelerometer scale/offset and gyro bias.
    fn scenario(poses: &[[f64; 3]]) -> String {
        let mut segs = String::from("  { duration_s = 2.0 },\n");
        for p in &poses[1..] {
            segs += &format!(
                "  {{ to = [{}, {}, {}], duration_s = 1.5 }},\n  {{ duration_s = 2.0 }},\n",
                p[0], p[1], p[2]
            );
        }
        let noise = |s: f64, b: [f64; 3]| {
            let axis = |x: f64| {
                format!(
                    "[{{ type = \"white\", sigma = {s} }}, {{ type = \"constant\", bias = {x} }}]"
                )
            };
            format!(
                "axis_noise = [{}, {}, {}]",
                axis(b[0]),
                axis(b[1]),
                axis(b[2])
            )
        };
        format!(
            "name = \"calib\"\nsample_rate_hz = 100.0\n[motion]\ntype = \"tracks\"\n\
             [motion.attitude_deg]\ntype = \"segments\"\nstart = [{}, {}, {}]\nsegments = [\n{segs}]\n\
             [magnetic]\nfield_ut = 50.0\ninclination_deg = 60.0\n\
             [gyro.errors]\n{}\n[accel.errors]\nscale_factor = [0.02, -0.015, 0.01]\n{}\n\
             [mag]\nhard_iron_ut = [25.0, -18.0, 40.0]\n\
             soft_iron = [[1.1, 0.05, 0.0], [0.0, 0.9, 0.04], [0.05, 0.0, 1.0]]\n[mag.errors]\n{}\n",
            poses[0][0],
            poses[0][1],
            poses[0][2],
            noise(0.003, [0.01, -0.02, 0.005]),
            noise(0.02, [0.15, -0.25, 0.3]),
            noise(0.25, [0.0; 3]),
        )
    }

    fn write_record(dir: &Path, poses: &[[f64; 3]]) -> PathBuf {
        write_record_with(dir, poses, |_| {})
    }

    /// The record of `poses` with every simulated sample changed by `change`.
    fn write_record_with(
        dir: &Path,
        poses: &[[f64; 3]],
        change: impl Fn(&mut dlkf_sim::Sample),
    ) -> PathBuf {
        write_simulated(dir, &scenario(poses), change)
    }

    /// `rec.csv` in `dir`: the scenario `toml` simulated (seed 1), every sample changed by
    /// `change`.
    fn write_simulated(dir: &Path, toml: &str, change: impl Fn(&mut dlkf_sim::Sample)) -> PathBuf {
        let sc = dlkf_sim::Scenario::from_toml_str(toml).unwrap();
        let path = dir.join("rec.csv");
        let mut f = std::fs::File::create(&path).unwrap();
        let samples = sc.simulate(1).unwrap().map(|r| {
            r.map(|mut s| {
                change(&mut s);
                s
            })
        });
        dlkf_sim::write_csv(&mut f, samples).unwrap();
        path
    }

    /// The magnetometer fit of a record as `run` makes it.
    fn mag_fit(input: &Path) -> MagFit {
        let options = dlkf_io::ImuReaderOptions::default();
        let rec = read_samples(input, &options).unwrap();
        dlkf_calib::fit_mag(&rec.samples, None, &MagSettings::default()).unwrap()
    }

    /// `write_record_with` on the scenario changed by `edit`.
    fn write_scenario_with(
        dir: &Path,
        edit: impl Fn(String) -> String,
        change: impl Fn(&mut dlkf_sim::Sample),
    ) -> PathBuf {
        write_simulated(dir, &edit(scenario(&poses())), change)
    }

    /// The magnetometer's z reading negated (a left-handed magnetometer: the dip is negated).
    fn reverse_z(s: &mut dlkf_sim::Sample) {
        if let Some(m) = s.mag.as_mut() {
            m[2] = -m[2];
        }
    }

    /// `--hemisphere north` makes the dip of −60° of a reversed magnetometer z an error (one
    /// line, nothing written), `south` takes it without a warning and refuses the right
    /// magnetometer's +60°; at an inclination of 5° the reversed sign is a warning saying it is no
    /// evidence; `--hemisphere` with another target is a usage error.
    #[test]
    fn the_hemisphere_decides_the_sign_of_the_dip() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("calib.toml");
        let with = |target, input: &Path, h| Args {
            hemisphere: Some(h),
            ..args(target, input, Some(out.clone()), None)
        };
        let right = write_record(dir.path(), &poses());
        let msg = format!(
            "{:#}",
            run(with(Target::Mag, &right, HemisphereArg::South)).unwrap_err()
        );
        assert!(
            msg.contains("rec.csv: magnetometer calibration: magnetometer-to-accelerometer alignment: dip 60.")
                && msg.contains("° in the southern hemisphere, expected a negative dip: a magnetometer axis is reversed"),
            "{msg}"
        );
        let msg = format!(
            "{:#}",
            run(with(Target::Gyro, &right, HemisphereArg::North)).unwrap_err()
        );
        assert!(
            msg.contains("--hemisphere applies to `calib mag` only"),
            "{msg}"
        );
        let reversed = write_record_with(dir.path(), &poses(), reverse_z);
        let msg = format!(
            "{:#}",
            run(with(Target::Mag, &reversed, HemisphereArg::North)).unwrap_err()
        );
        assert!(
            msg.contains("dip -60.")
                && msg.contains("° in the northern hemisphere, expected a positive dip"),
            "{msg}"
        );
        assert!(!out.exists());
        let fit = mag_fit(&reversed);
        assert_eq!(
            mag_warnings(&fit, Some(Hemisphere::South)),
            Vec::<String>::new()
        );
        run(with(Target::Mag, &reversed, HemisphereArg::South)).unwrap();
        assert!(out.exists());
        let equator = write_scenario_with(
            dir.path(),
            |s| s.replace("inclination_deg = 60.0", "inclination_deg = 5.0"),
            reverse_z,
        );
        let fit = mag_fit(&equator);
        let w = mag_warnings(&fit, Some(Hemisphere::North));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].starts_with("dip -") && w[0].contains("°, against the northern hemisphere given, but within 10° of the magnetic equator, where its sign is no evidence"),
            "{w:?}"
        );
        std::fs::remove_file(&out).unwrap();
        run(with(Target::Mag, &equator, HemisphereArg::North)).unwrap();
        assert!(out.exists());
    }

    /// A magnetometer with its z axis reversed (a left-handed one) fits as cleanly as a right one,
    /// with the dip negated (−60° for +60°): the data cannot tell it from the southern hemisphere,
    /// so a negative dip is a warning naming both; the right record has no warning.
    #[test]
    fn a_negative_dip_is_a_warning() {
        let dir = tempfile::tempdir().unwrap();
        let right = mag_fit(&write_record(dir.path(), &poses()));
        assert!(
            mag_warnings(&right, None).is_empty(),
            "{:?}",
            mag_warnings(&right, None)
        );
        let reflected = write_record_with(dir.path(), &poses(), |s| {
            if let Some(m) = s.mag.as_mut() {
                m[2] = -m[2];
            }
        });
        let fit = mag_fit(&reflected);
        let dip = fit.dip().unwrap().to_degrees();
        assert!((dip + 60.0).abs() < 0.3, "dip {dip}");
        let w = mag_warnings(&fit, None);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].starts_with("dip -60.")
                && w[0].contains("°: right in the southern hemisphere; in the northern, a magnetometer axis is reversed"),
            "{w:?}"
        );
    }

    /// Per-pose dips that scatter (an accelerometer with 1–2 % scale errors and 0.15–0.3 m/s²
    /// biases, not calibrated: 1.8°) are a warning that says to calibrate the accelerometer first; without those errors
    /// they do not scatter.
    #[test]
    fn a_scattered_dip_asks_for_the_accelerometer_first() {
        let dir = tempfile::tempdir().unwrap();
        let fit = mag_fit(&write_record(dir.path(), &poses()));
        let w = dip_scatter_warning(&fit, false).unwrap();
        assert!(
            w.starts_with("the per-pose dips scatter by 1.")
                && w.ends_with("run `dlkf calib accel` into it first, then `dlkf calib mag` again"),
            "{w}"
        );
        assert!(dip_scatter_warning(&fit, true)
            .unwrap()
            .contains("a field disturbed"));
        let exact = write_scenario_with(
            dir.path(),
            |s| {
                // no scale factors, no biases (the gyro's are 0.01, -0.02, 0.005)
                s.replace("[0.02, -0.015, 0.01]", "[0.0, 0.0, 0.0]")
                    .replace("bias = 0.15 ", "bias = 0.0 ")
                    .replace("bias = -0.25 ", "bias = 0.0 ")
                    .replace("bias = 0.3 ", "bias = 0.0 ")
            },
            |_| {},
        );
        let fit = mag_fit(&exact);
        assert_eq!(dip_scatter_warning(&fit, false), None);
    }

    /// A glitch row is named by the file, its line and its column; a clipped axis by its column;
    /// nothing is written.
    #[test]
    fn a_glitch_or_a_clipped_axis_names_its_column() {
        let dir = tempfile::tempdir().unwrap();
        let input = write_record(dir.path(), &poses());
        let text = std::fs::read_to_string(&input).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mx = lines[0].split(',').position(|c| c == "mx").unwrap();
        let mut fields: Vec<String> = lines[700].split(',').map(String::from).collect();
        fields[mx] = "1e4".into();
        lines[700] = fields.join(",");
        std::fs::write(&input, lines.join("\n") + "\n").unwrap();
        let out = dir.path().join("calib.toml");
        let err = run(args(Target::Mag, &input, Some(out.clone()), None)).unwrap_err();
        let msg = format!("{err:#}");
        assert!(
            msg.contains("rec.csv: line 701: column `mx`: magnetometer calibration")
                && msg.contains("10000"),
            "{msg}"
        );
        assert!(!out.exists());
        let clipped = write_record_with(dir.path(), &poses(), |s| {
            if let Some(m) = s.mag.as_mut() {
                m[2] = m[2].min(80.0);
            }
        });
        let msg = format!(
            "{:#}",
            run(args(Target::Mag, &clipped, None, None)).unwrap_err()
        );
        assert!(
            msg.contains("rec.csv: column `mz`") && msg.contains("read exactly 80"),
            "{msg}"
        );
    }

    /// The record of `poses` with the field `column` of file line `line` (1-based) set to `value`.
    fn write_record_glitch(dir: &Path, column: &str, line: usize, value: &str) -> PathBuf {
        let input = write_record(dir, &poses());
        let text = std::fs::read_to_string(&input).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let k = lines[0].split(',').position(|c| c == column).unwrap();
        let mut fields: Vec<String> = lines[line - 1].split(',').map(String::from).collect();
        fields[k] = value.into();
        lines[line - 1] = fields.join(",");
        std::fs::write(&input, lines.join("\n") + "\n").unwrap();
        input
    }

    /// An accelerometer glitch row is refused by `calib accel` and `calib mag` with its line and
    /// column (line 101 lies in the first pose, held from 0 to 2 s); nothing is written.
    #[test]
    fn an_accelerometer_glitch_names_its_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let input = write_record_glitch(dir.path(), "ay", 101, "1e4");
        let out = dir.path().join("calib.toml");
        for (target, what) in [
            (Target::Accel, "accelerometer"),
            (Target::Mag, "magnetometer"),
        ] {
            let err = run(args(target, &input, Some(out.clone()), None)).unwrap_err();
            let msg = format!("{err:#}");
            assert!(
                msg.contains(&format!(
                    "rec.csv: line 101: column `ay`: {what} calibration"
                )) && msg.contains("10000"),
                "{msg}"
            );
            assert!(!out.exists());
        }
    }

    /// A 1e6 rad/s gyro row inside the first static pose (line 101) is named by the warning of
    /// `calib gyro` (the detector leaves it out of the bias); a clean record has no warning.
    #[test]
    fn a_gyro_glitch_in_a_static_pose_is_a_warning() {
        let dir = tempfile::tempdir().unwrap();
        let columns = dlkf_io::ColumnMap::default();
        let warning = |input: &Path| {
            let rec = read_samples(input, &Default::default()).unwrap();
            let d = StaticDetector::default();
            spike_warning(input, &rec.samples, &d, &rec.lines, &columns)
        };
        assert_eq!(warning(&write_record(dir.path(), &poses())), None);
        let input = write_record_glitch(dir.path(), "gz", 101, "1e6");
        let w = warning(&input).expect("warning");
        assert!(
            w.ends_with("rec.csv: line 101: column `gz`: the reading 1000000.0 breaks a static segment, unlike the rows either side (a glitch?): it is left out of the static segments with half a window on each side"),
            "{w}"
        );
        run(args(Target::Gyro, &input, None, None)).unwrap();
    }

    /// Refused before any fit: `--output` naming a directory, and `calib mag` on a header
    /// without magnetometer columns (it said "0 magnetometer samples … rotate the sensor").
    #[test]
    fn a_directory_or_missing_columns_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let input = write_record(dir.path(), &poses());
        let msg = format!(
            "{:#}",
            run(args(
                Target::Gyro,
                &input,
                Some(dir.path().to_path_buf()),
                None
            ))
            .unwrap_err()
        );
        assert!(
            msg.contains("is a directory, expected a calibration file name"),
            "{msg}"
        );
        let text = std::fs::read_to_string(&input).unwrap();
        let no_mag: String = text
            .lines()
            .map(|l| l.split(',').take(7).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        std::fs::write(&input, no_mag).unwrap();
        let msg = format!(
            "{:#}",
            run(args(Target::Mag, &input, None, None)).unwrap_err()
        );
        assert!(
            msg.contains("rec.csv: the header has no magnetometer columns (mx, my, mz)"),
            "{msg}"
        );
    }

    /// Six poses for the six parameters of the diagonal model: the warning that nothing is
    /// checked; sixteen poses: none.
    #[test]
    fn an_exactly_determined_accel_fit_is_a_warning() {
        let dir = tempfile::tempdir().unwrap();
        let fit = |poses: &[[f64; 3]]| {
            let rec = read_samples(&write_record(dir.path(), poses), &Default::default()).unwrap();
            dlkf_calib::fit_accel(&rec.samples, &AccelSettings::default()).unwrap()
        };
        let six = fit(&poses()[..6]);
        let w = exactly_determined(&six).expect("warning");
        assert!(
            w.starts_with("6 static poses for the 6 parameters of the Diagonal model"),
            "{w}"
        );
        assert_eq!(exactly_determined(&fit(&poses())), None);
    }

    /// Values in tesla keep their digits; a unit in parentheses is not put in a second pair.
    #[test]
    fn small_values_and_units_print_legibly() {
        assert_eq!(significant(5.0123e-5), "5.0123e-5");
        assert_eq!(significant(50.87311), "50.873");
        assert_eq!(significant(0.25), "0.25000");
        assert_eq!(axis_label("x", MAG_UNIT), "x (input unit)");
        assert_eq!(axis_label("x", "m/s²"), "x (m/s²)");
    }

    fn args(target: Target, input: &Path, output: Option<PathBuf>, plot: Option<PathBuf>) -> Args {
        let d = StaticDetector::default();
        Args {
            target,
            input: input.to_path_buf(),
            input_columns: Default::default(),
            output,
            plot,
            model: ModelArg::Auto,
            hemisphere: None,
            gravity: dlkf::STANDARD_GRAVITY,
            static_window: d.window_s,
            static_gyro_std: d.gyro_std_max,
            static_accel_std: d.accel_std_max,
            static_mag_std: d.mag_std_max,
            static_min_duration: d.min_duration_s,
        }
    }

    /// Sixteen poses: the six faces, then tilted poses at various headings.
    fn poses() -> Vec<[f64; 3]> {
        let mut p = vec![
            [0.0, 0.0, 0.0],
            [180.0, 0.0, 40.0],
            [90.0, 0.0, 80.0],
            [-90.0, 0.0, 120.0],
            [0.0, 85.0, 160.0],
            [0.0, -85.0, -160.0],
        ];
        for i in 0..10 {
            let a = f64::from(i);
            p.push([
                170.0 * (a * 2.1).sin(),
                70.0 * (a * 1.3).cos(),
                36.0 * a - 170.0,
            ]);
        }
        p
    }

    /// gyro, accel then mag into one file: every section is kept, the magnetometer is aligned
    /// (the dip of 60° is recovered within 0.2°) and the plots are written.
    #[test]
    fn three_calibrations_merge_into_one_file() {
        let dir = tempfile::tempdir().unwrap();
        let input = write_record(dir.path(), &poses());
        let out = dir.path().join("calib.toml");
        for (t, plot) in [
            (Target::Gyro, "g.svg"),
            (Target::Accel, "a.svg"),
            (Target::Mag, "m.svg"),
        ] {
            let plot = dir.path().join(plot);
            run(args(t, &input, Some(out.clone()), Some(plot.clone()))).unwrap();
            assert!(plot.exists());
        }
        let cal = dlkf_io::load_calibration(&out).unwrap();
        let gyro = cal.gyro.expect("gyro section");
        assert!((gyro.offset[1] + 0.02).abs() < 1e-3, "{gyro:?}");
        assert!((cal.accel.expect("accel section").offset[2] - 0.3).abs() < 0.02);
        assert!((cal.mag.expect("mag section").offset[0] - 25.0).abs() < 0.2);
        let dip = cal.dip.expect("dip").to_degrees();
        assert!((dip - 60.0).abs() < 0.2, "dip {dip}");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 5, "no temporary file left: {names:?}");
    }

    /// `calib accel` after `calib mag` into the same file: the warning that the alignment is
    /// stale names the file, the dip and the command to refit it; `calib mag` again and then the
    /// same `calib accel` (the same numbers) give none.
    #[test]
    fn a_new_accelerometer_calibration_warns_of_a_stale_alignment() {
        let dir = tempfile::tempdir().unwrap();
        let input = write_record(dir.path(), &poses());
        let out = dir.path().join("calib.toml");
        run(args(Target::Mag, &input, Some(out.clone()), None)).unwrap();
        let existing = dlkf_io::load_calibration(&out).unwrap();
        let rec = read_samples(&input, &Default::default()).unwrap();
        let accel = dlkf_calib::fit_accel(&rec.samples, &AccelSettings::default()).unwrap();
        let section = Section::Accel(accel.calibration);
        let w = stale_warning(&out, &existing, &section).expect("warning");
        assert!(
            w.contains("calib.toml: its [mag] alignment (dip 60.")
                && w.ends_with(&format!(
                    "°) was fitted with the raw accelerometer (no [accel] section then), not the one written now: refit it with `dlkf calib mag --input <the magnetometer recording> --output {}`",
                    out.display()
                )),
            "{w}"
        );
        run(args(Target::Accel, &input, Some(out.clone()), None)).unwrap();
        run(args(Target::Mag, &input, Some(out.clone()), None)).unwrap();
        let refitted = dlkf_io::load_calibration(&out).unwrap();
        assert_eq!(stale_warning(&out, &refitted, &section), None);
        let other = Section::Accel(Calibration::offset_only([0.1, 0.0, 0.0]));
        let w = stale_warning(&out, &refitted, &other).expect("warning");
        assert!(
            w.contains(
                "was fitted with the previous accelerometer calibration, not the one written now"
            ),
            "{w}"
        );
    }

    /// Heading changes only: a one-line error saying what to record, and no output file.
    #[test]
    fn one_axis_rotation_is_an_error_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let poses: Vec<[f64; 3]> = (0..20).map(|i| [10.0, 5.0, 35.0 * f64::from(i)]).collect();
        let input = write_record(dir.path(), &poses);
        let out = dir.path().join("calib.toml");
        let err = run(args(Target::Mag, &input, Some(out.clone()), None)).unwrap_err();
        let msg = format!("{err:#}");
        assert!(msg.contains("rec.csv") && msg.contains("two axes"), "{msg}");
        assert!(!out.exists());
    }

    /// A NaN in the recording is an error naming the file, the line and the column.
    #[test]
    fn nan_is_an_error_with_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("nan.csv");
        std::fs::write(
            &input,
            "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,-9.8,20,0,40\n0.01,0,NaN,0,0,0,-9.8,20,0,40\n",
        )
        .unwrap();
        let msg = format!(
            "{:#}",
            run(args(Target::Gyro, &input, None, None)).unwrap_err()
        );
        assert!(
            msg.contains("nan.csv") && msg.contains("line 3") && msg.contains("gy"),
            "{msg}"
        );
    }

    /// A model that does not belong to the sensor is refused.
    #[test]
    fn wrong_model_is_refused() {
        assert!(choose(Target::Mag, ModelArg::Full).is_err());
        assert!(choose(Target::Accel, ModelArg::Sphere).is_err());
        assert!(choose(Target::Gyro, ModelArg::Diagonal).is_err());
        assert!(matches!(
            choose(Target::Mag, ModelArg::Sphere),
            Ok(Choice::Mag(MagModel::Sphere))
        ));
    }
}
