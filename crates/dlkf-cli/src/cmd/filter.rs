//! `dlkf filter`: orientation estimates from a CSV log, streamed in constant memory.
//!
//! Every input row gives one output row (rows with a NaN or infinite value are skipped, with a
//! warning at the end); the first row only initialises the filter (there is no
//! time step before it), later rows run one full update with `dt` from the timestamps.

use anyhow::Context;
use dlkf::{Dlkf, Estimate, ImuCalibration, NavigationFrame, OrientationFilter, Zhu};
use dlkf_io::{step, CsvReader, FilterSettings, ImuReader, ImuSample, LineOutput, Used};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The output header.
pub const OUTPUT_HEADER: &str =
    "t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,accel_used,mag_used,tilt_std_deg,heading_std_deg\n";

/// Which filter to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Method A: the dual-linear Kalman filter (the paper's method).
    Dual,
    /// Method B: the 6-state linear Kalman filter of Zhu et al. 2007 (the paper's comparison);
    /// without --settings it uses the paper's settings.
    Zhu,
}

/// Navigation frame of the outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Frame {
    /// North-east-down (the default).
    Ned,
    /// East-north-up (ROS, the BROAD benchmark).
    Enu,
}

/// Arguments of `dlkf filter`.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Input: CSV (or .csv.gz) with header t,gx,gy,gz,ax,ay,az[,mx,my,mz]; other columns are \
ignored; empty mx,my,mz = no magnetometer sample on that row. Output columns:\n  \
t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,accel_used,mag_used,tilt_std_deg,heading_std_deg\n\
With --input - and --output - every line is written and flushed as soon as its input line is read."
)]
pub struct Args {
    /// Input CSV log (`.csv` or `.csv.gz`; `-` for standard input).
    #[arg(long, short)]
    pub input: PathBuf,
    /// Output CSV (`-` for standard output); written to a temporary file and renamed at the end.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Settings file (TOML; see `dlkf settings --print-default`). Default: built-in defaults.
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// Filter method.
    #[arg(long, value_enum, default_value_t = Method::Dual)]
    pub method: Method,
    /// Navigation frame of the outputs (overrides the settings file; default ned).
    #[arg(long, value_enum)]
    pub frame: Option<Frame>,
    /// Ignore the magnetometer: roll and pitch only, no heading.
    #[arg(long)]
    pub no_mag: bool,
    /// Units and column names of the input.
    #[command(flatten)]
    pub input_columns: super::imu_input::ImuColumns,
    /// Magnetic declination, degrees, positive east (overrides the settings file): gives true
    /// instead of magnetic heading.
    #[arg(long, allow_hyphen_values = true, value_parser = super::usage::degrees)]
    pub declination: Option<f64>,
    /// Sensor calibration (TOML, as written by `dlkf calib`), applied before filtering; its field
    /// norm and dip become the magnetometer gate's reference.
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Reject rows with NaN or infinite values, gyro samples the filter refuses (e.g. 1e300
    /// rad/s, or a glitch above `gyro_max_rate`) and accelerometer and magnetometer glitches
    /// (above `accel_max_g`, outside `mag_gate.glitch_ratio`'s limits), instead of skipping them
    /// with a warning.
    #[arg(long, conflicts_with = "skip_bad_rows")]
    pub strict: bool,
    /// Skip the rows that cannot be read (a wrong number of fields, garbage, a repeated header,
    /// a duplicate timestamp), with a warning, instead of stopping; a timestamp earlier than the
    /// previous one starts a new time base (a restarted clock, a row out of order: no time step
    /// across it). For a live stream such as a serial port.
    #[arg(long)]
    pub skip_bad_rows: bool,
    /// The input has no header line: these are its column names, comma-separated (e.g.
    /// `t,gx,gy,gz,ax,ay,az,mx,my,mz`), and its first line is data (a stream joined after its
    /// header went by).
    #[arg(long, value_name = "NAMES")]
    pub header: Option<dlkf_io::Header>,
}

/// Runs `dlkf filter`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let inputs = [
        Some(&args.input),
        args.settings.as_ref(),
        args.calib.as_ref(),
    ];
    for input in inputs.into_iter().flatten() {
        dlkf_io::check_not_input(&args.output, input)?;
    }
    let calibration = args
        .calib
        .as_deref()
        .map(super::imu_input::load_calibration)
        .transpose()?;
    let settings = settings(&args, calibration.as_ref())?;
    let mut filter = new_filter(args.method, &settings)?;
    let options = dlkf_io::ImuReaderOptions {
        skip_bad_rows: args.skip_bad_rows,
        ..args.input_columns.reader_options(args.no_mag, args.strict)
    };
    let header = args.header.clone().unwrap_or_default();
    let (csv, progress) = open_input(&args.input, header)?;
    let live = is_live(&args.input);
    let mut reader = ImuReader::new(csv, &options)?;
    let mut output = LineOutput::open(&args.output)?;
    let mut gone = reader_gone(output.write_line(OUTPUT_HEADER.as_bytes()))?;
    let mut line = String::with_capacity(256);
    let mut previous_t = None;
    let mut had_estimate = false;
    let mut tallies = RowTallies::default();
    let mut units = dlkf_io::UnitCheck::new(settings.settings.gravity)
        .with_time_unit(args.input_columns.time_unit);
    let mut saturation = dlkf_io::SaturationCheck::new();
    let mut notes = StreamNotes::new(live, settings.settings.max_time_step);
    while !gone {
        let raw = match reader.next_read()? {
            Some(dlkf_io::ImuRead::Sample(s)) => s,
            Some(dlkf_io::ImuRead::Skipped) => {
                notes.skipped(&reader);
                continue;
            }
            None => break,
        };
        // the raw readings: the calibration's M·(u − b) mixes the axes, so clipped runs would no
        // longer read one value
        saturation.add(&raw);
        let sample = calibrate(raw, calibration.as_ref());
        units.add(&sample);
        if notes.see(&reader, previous_t, sample.t) {
            previous_t = None; // a restarted clock: no time step across it
        }
        let used = step(filter.as_mut(), &sample, previous_t);
        let step_from_estimate = previous_t.filter(|_| had_estimate).map(|p| (p, sample.t));
        notes.stepped(&reader, &units, step_from_estimate, &used);
        previous_t = Some(sample.t);
        let estimate = filter.estimate();
        had_estimate = estimate.is_some();
        tallies.add(&used, estimate.as_ref(), &reader, &options, args.strict)?;
        format_row(&mut line, sample.t, estimate.as_ref(), used);
        gone = reader_gone(output.write_line(line.as_bytes()))?;
    }
    let unit_problem = units.problem();
    if let Some(p @ dlkf_io::UnitProblem::AccelMagnitude { .. }) = unit_problem {
        // before the output is moved into place: an orientation from such readings is wrong
        anyhow::bail!("{}: {p}", reader.file());
    }
    if !gone && tallies.estimated == 0 {
        // an output without a single orientation is no result: not moved into place
        return Err(no_estimate(&reader));
    }
    if !gone {
        reader_gone(output.finish())?;
    }
    if let Some(p) = progress {
        p.finish_and_clear();
    }
    // first: a unit mistake is the likely cause of the rejections and failures below
    if let Some(p) = unit_problem {
        super::imu_input::warn(reader.file(), &p);
    }
    notes.summarise(&reader, unit_problem.as_ref());
    if let Some(first) = reader.first_skipped() {
        eprintln!(
            "dlkf: warning: {}: skipped {} row(s) with NaN or infinite values (first: {first}; use --strict to reject them)",
            reader.file(),
            reader.skipped()
        );
    }
    tallies.warn_rejections();
    if tallies.estimated > 0
        && tallies.headed == 0
        && reader.has_magnetometer()
        && settings.settings.magnetic_stage
    {
        eprintln!(
            "dlkf: warning: {}: no row has a heading: the magnetometer was never used, expected finite, non-zero readings (or --no-mag)",
            reader.file()
        );
    }
    for s in saturation.findings() {
        eprintln!("dlkf: warning: {}: {s}", reader.file());
    }
    tallies.warn_restarts_and_failures();
    Ok(())
}

/// The error when no row got an estimate, with what was skipped.
fn no_estimate(reader: &ImuReader) -> anyhow::Error {
    let mut skipped = Vec::new();
    if reader.skipped() > 0 {
        skipped.push(format!(
            "{} rows skipped for NaN or infinite values",
            reader.skipped()
        ));
    }
    if let Some(first) = reader.first_bad_row() {
        skipped.push(format!(
            "{} rows skipped as unreadable, first: {first}",
            reader.bad_rows()
        ));
    }
    let skipped = if skipped.is_empty() {
        String::new()
    } else {
        format!(" ({})", skipped.join("; "))
    };
    anyhow::anyhow!(
        "{}: no row has an estimate{skipped}: the filter never started, expected at least one accelerometer sample with a finite, non-zero reading",
        reader.file()
    )
}

/// What `filter` counts of the filter's outcomes row by row, each with the first's place, and
/// says at the end: rejected gyro samples, glitches, numerical failures, restarts of a stage,
/// and the rows with an estimate and with a heading.
#[derive(Default)]
struct RowTallies {
    gyro_rejected: Tally,
    /// In the order of [`GLITCH_LIMITS`].
    glitches: [Tally; 4],
    numerical: Tally,
    stage_restarts: Tally,
    estimated: u64,
    headed: u64,
}

impl RowTallies {
    /// Counts the outcomes `used` and the `estimate` of the row `reader` read last; with
    /// `strict`, a rejected gyro sample or a glitch is the error instead.
    fn add(
        &mut self,
        used: &Used,
        estimate: Option<&Estimate<f64>>,
        reader: &ImuReader,
        options: &dlkf_io::ImuReaderOptions,
        strict: bool,
    ) -> anyhow::Result<()> {
        if let Some(reason) = used.gyro_rejected {
            let at = place(reader);
            if strict {
                anyhow::bail!("{at}: the filter rejected the gyro sample ({reason}), expected an angular rate a sensor can report");
            }
            self.gyro_rejected.note(reader, format!("{at}: {reason}"));
        }
        let skipped = [
            used.accel_glitch,
            used.mag_glitch,
            used.accel_too_large,
            used.mag_too_large,
        ];
        for (k, glitch) in skipped.into_iter().enumerate() {
            if !glitch {
                continue;
            }
            let at = place(reader);
            let limit = &GLITCH_LIMITS[k];
            if strict {
                let columns = limit.columns.map(|c| options.columns.header_name(c));
                anyhow::bail!(
                    "{at}: columns {}: the {} reading is {}, expected {}",
                    columns.join(", "),
                    limit.sensor,
                    limit.beyond,
                    limit.expected
                );
            }
            self.glitches[k].note(reader, at);
        }
        if used.numerical {
            self.numerical.note(reader, place(reader));
        }
        if used.restarted {
            self.stage_restarts.note(reader, place(reader));
        }
        self.estimated += u64::from(estimate.is_some());
        self.headed += u64::from(estimate.is_some_and(|e| e.yaw().is_some()));
        Ok(())
    }

    /// The warnings of the rejected gyro samples and of the glitches.
    fn warn_rejections(&self) {
        if let Some((n, first)) = self.gyro_rejected.seen() {
            eprintln!(
                "dlkf: warning: the filter rejected the gyro sample of {n} row(s), which were not propagated (first: {first}; use --strict to reject them)"
            );
        }
        for (limit, tally) in GLITCH_LIMITS.iter().zip(&self.glitches) {
            if let Some((n, first)) = tally.seen() {
                eprintln!(
                    "dlkf: warning: {n} {} reading(s) {} were skipped as glitches (first: {first}; use --strict to reject them)",
                    limit.sensor, limit.beyond
                );
            }
        }
    }

    /// The warnings of the restarts of a stage and of the numerical failures.
    fn warn_restarts_and_failures(&self) {
        if let Some((n, first)) = self.stage_restarts.seen() {
            eprintln!(
                "dlkf: warning: {n} row(s) started a stage again from their accelerometer or magnetometer reading, which lay on the far side of the estimate: the sensor turned without the gyro reporting it (saturated or lost? a wrong gyro axis, sign or unit?); the orientation jumps there (first: {first})"
            );
        }
        if let Some((n, first)) = self.numerical.seen() {
            eprintln!(
                "dlkf: warning: the accelerometer or magnetometer update of {n} row(s) failed numerically and was skipped (first: {first}); expected settings and values of sensible magnitude (check the noise settings and the units)"
            );
        }
    }
}

/// What `filter` says about the stream itself: the rows it could not read
/// (`--skip-bad-rows`), restarts of the sender's clock and gaps in the timestamps, each counted
/// with the first's place; on a live input (standard input, a pipe) the first of each, and a
/// unit mistake, as soon as seen, since a stream may never end. A gap is said live at the next
/// unit check (every [`LIVE_UNIT_CHECK_ROWS`] rows); one the filter propagated across only when
/// that check finds no time unit mistake, which would explain it.
struct StreamNotes {
    live: bool,
    /// The filter's [`dlkf::Settings::max_time_step`], s, for the warnings.
    max_time_step: Option<f64>,
    bad_row_told: bool,
    unit_told: bool,
    gap_told: bool,
    rows: u64,
    /// Timestamps earlier than the previous row's.
    restarts: Tally,
    /// Gaps: time steps at which the filter started again ([`RESTARTED`]), and time steps longer
    /// than [`dlkf_io::units_check::LONG_STEP`] it propagated across ([`PROPAGATED`]).
    gaps: [Tally; 2],
}

/// On a live input the unit check is asked every this many rows until it finds a mistake.
const LIVE_UNIT_CHECK_ROWS: u64 = 256;
const RESTART: &str =
    "taken as a new time base (the sender's clock restarted, or a row out of order): no time step across it";
const LATER: &str = "later ones are counted";
/// The kinds of gap in [`StreamNotes::gaps`].
const RESTARTED: usize = 0;
const PROPAGATED: usize = 1;
/// What a gap of each kind meant for the estimate.
const GAP_MEANING: [&str; 2] = [
    "the filter dropped its estimate (the step is longer than max_time_step) and started again from the accelerometer (and magnetometer) readings after it",
    "the orientation was propagated across it with the one gyro reading after it, so the estimate (and its tilt_std_deg and heading_std_deg) can be wrong for a while after it",
];

impl StreamNotes {
    fn new(live: bool, max_time_step: Option<f64>) -> Self {
        Self {
            live,
            max_time_step,
            bad_row_told: false,
            unit_told: false,
            gap_told: false,
            rows: 0,
            restarts: Tally::default(),
            gaps: Default::default(),
        }
    }

    /// Notes a row skipped as unreadable: on a live input the first is said at once.
    fn skipped(&mut self, reader: &ImuReader) {
        if let (true, false, Some(first)) = (self.live, self.bad_row_told, reader.first_bad_row()) {
            eprintln!("dlkf: warning: {first}: row skipped (--skip-bad-rows; {LATER})");
            self.bad_row_told = true;
        }
    }

    /// Notes the row just read (time `t`, after `previous`); `true` when its timestamp went
    /// back: a new time base.
    fn see(&mut self, reader: &ImuReader, previous: Option<f64>, t: f64) -> bool {
        self.rows += 1;
        let went_back = previous.is_some_and(|p| t < p);
        if let (true, Some(p)) = (went_back, previous) {
            let (s, p) = (dlkf_io::Shortest(t), dlkf_io::Shortest(p));
            let first = format!(
                "{}: the timestamp went back from {p} s to {s} s",
                place(reader)
            );
            if self.live && self.restarts.first.is_none() {
                eprintln!("dlkf: warning: {first}: {RESTART} ({LATER})");
            }
            self.restarts.note(reader, first);
        }
        went_back
    }

    /// Notes the time step `(previous, t)` that the filter, which had an estimate, has just been
    /// given (`used`; `None`: no step, or no estimate yet, so nothing to drop or propagate): a
    /// gap when the filter started again at it, or when it took it and it is longer than
    /// [`dlkf_io::units_check::LONG_STEP`] (a rejected gyro sample's step is not taken: its
    /// warning says so). Then, on a live input, the unit check of every
    /// [`LIVE_UNIT_CHECK_ROWS`] rows.
    fn stepped(
        &mut self,
        reader: &ImuReader,
        units: &dlkf_io::UnitCheck,
        step: Option<(f64, f64)>,
        used: &Used,
    ) {
        if let Some((p, t)) = step {
            let long = t - p > dlkf_io::units_check::LONG_STEP;
            let kind = match (used.gap, used.gyro_rejected.is_none() && long) {
                (true, _) => Some(RESTARTED),
                (false, true) => Some(PROPAGATED),
                (false, false) => None,
            };
            if let Some(kind) = kind {
                let first = format!(
                    "{}: a gap of {} s after {} s",
                    place(reader),
                    dlkf_io::four_decimals(t - p),
                    dlkf_io::Shortest(p)
                );
                self.gaps[kind].note(reader, first);
            }
        }
        if self.live && self.rows % LIVE_UNIT_CHECK_ROWS == 0 {
            self.check_live(reader, units);
        }
    }

    /// The kinds of gap to tell of: a unit mistake (`problem`) explains the gaps the filter
    /// propagated across, not the restarts it made at them.
    fn told_gaps(&self, problem: Option<&dlkf_io::UnitProblem>) -> impl Iterator<Item = usize> {
        let explained = matches!(problem, Some(dlkf_io::UnitProblem::TimeSteps { .. }));
        [RESTARTED, PROPAGATED]
            .into_iter()
            .filter(move |&kind| kind == RESTARTED || !explained)
    }

    /// The live unit check, and the first gap.
    fn check_live(&mut self, reader: &ImuReader, units: &dlkf_io::UnitCheck) {
        let problem = units.problem();
        if let (false, Some(p)) = (self.unit_told, &problem) {
            let file = reader.file();
            eprintln!("dlkf: warning: {file} (so far, {} rows): {p}", self.rows);
            self.unit_told = true;
        }
        if self.gap_told {
            return;
        }
        let first = self
            .told_gaps(problem.as_ref())
            .filter_map(|kind| Some((kind, self.gaps[kind].first.as_ref()?)))
            .min_by_key(|&(_, &(_, line))| line)
            .map(|(kind, (first, _))| (kind, first));
        if let Some((kind, first)) = first {
            eprintln!("dlkf: warning: {first}: {} ({LATER})", GAP_MEANING[kind]);
            self.gap_told = true;
        }
    }

    /// The warnings at the end of the input.
    fn summarise(&self, reader: &ImuReader, problem: Option<&dlkf_io::UnitProblem>) {
        if let Some(first) = reader.first_bad_row() {
            eprintln!(
                "dlkf: warning: {}: skipped {} row(s) that could not be read (first: {first})",
                reader.file(),
                reader.bad_rows()
            );
        }
        if let Some((n, first)) = self.restarts.seen() {
            eprintln!("dlkf: warning: the timestamps went back {n} time(s), each {RESTART} (first: {first})");
        }
        for kind in self.told_gaps(problem) {
            if let Some((n, first)) = self.gaps[kind].seen() {
                let step = match (kind, self.max_time_step) {
                    (RESTARTED, Some(max)) => max,
                    _ => dlkf_io::units_check::LONG_STEP,
                };
                eprintln!(
                    "dlkf: warning: {n} gap(s) in the timestamps longer than {} s (first: {first}): at each, {}",
                    dlkf_io::Shortest(step),
                    GAP_MEANING[kind]
                );
            }
        }
    }
}

/// The place of the row `reader` read last, `file: line N`, as the warnings name it.
fn place(reader: &ImuReader) -> String {
    format!("{}: line {}", reader.file(), reader.line())
}

/// How many rows something happened at, and the first of them: its message and line.
#[derive(Default)]
struct Tally {
    n: u64,
    first: Option<(String, u64)>,
}

impl Tally {
    /// Counts the row `reader` read last, with its `message` if it is the first.
    fn note(&mut self, reader: &ImuReader, message: String) {
        self.n += 1;
        self.first.get_or_insert((message, reader.line()));
    }

    /// The count and the first message, if anything was counted.
    fn seen(&self) -> Option<(u64, &str)> {
        self.first
            .as_ref()
            .map(|(message, _)| (self.n, message.as_str()))
    }
}

/// Whether `path` is read as it arrives (standard input, a pipe, a FIFO), not a file.
fn is_live(path: &Path) -> bool {
    path.as_os_str() == "-" || std::fs::metadata(path).is_ok_and(|m| !m.is_file())
}

/// A sensor whose glitches `filter` counts, and how its messages describe them.
struct GlitchLimit {
    /// The sensor's name.
    sensor: &'static str,
    /// Its logical columns.
    columns: [&'static str; 3],
    /// Where a glitch lies (naming the setting that defines it).
    beyond: &'static str,
    /// What `--strict` expected instead.
    expected: &'static str,
}

/// Where a finite reading that the filter cannot square lies.
const TOO_LARGE: &str = "too large for the filter (beyond about 1e154: the square overflows)";

/// The glitches `filter` counts, in the order of [`dlkf_io::Used`]'s `accel_glitch`,
/// `mag_glitch`, `accel_too_large` and `mag_too_large`. The magnetometer's limits are relative
/// to the field of the readings before (the first reading sets it), so a glitch can be in those.
const GLITCH_LIMITS: [GlitchLimit; 4] = [
    GlitchLimit {
        sensor: "accelerometer",
        columns: ["ax", "ay", "az"],
        beyond: "above accel_max_g",
        expected: "one a sensor can report",
    },
    GlitchLimit {
        sensor: "magnetometer",
        columns: ["mx", "my", "mz"],
        beyond: "outside mag_gate.glitch_ratio's limits",
        expected: "one within that factor of the field of the readings before it (the glitch is in this reading, or in those that set the field: the first reading, or a run of a second)",
    },
    GlitchLimit {
        sensor: "accelerometer",
        columns: ["ax", "ay", "az"],
        beyond: TOO_LARGE,
        expected: "one a sensor can report",
    },
    GlitchLimit {
        sensor: "magnetometer",
        columns: ["mx", "my", "mz"],
        beyond: TOO_LARGE,
        expected: "one a sensor can report",
    },
];

/// Whether a write to the output failed because the reader of standard output has gone (e.g.
/// `| head`): an early end, not an error, as in `dlkf sim`. Other errors are returned.
fn reader_gone(result: Result<(), dlkf_io::OutputError>) -> anyhow::Result<bool> {
    match result {
        Err(e) if e.error.kind() == std::io::ErrorKind::BrokenPipe => Ok(true),
        other => Ok(other.map(|()| false)?),
    }
}

/// The filter settings: defaults or the file, then the command-line overrides and calibration.
fn settings(
    args: &Args,
    calibration: Option<&ImuCalibration<f64>>,
) -> anyhow::Result<FilterSettings> {
    let mut s = match &args.settings {
        Some(p) => FilterSettings::load(p)?,
        // Method B is the paper's comparison filter: without a file it runs on the paper's
        // settings (`dlkf::ZhuSettings::default()`), Method A on the recommended defaults.
        None => FilterSettings {
            settings: match args.method {
                Method::Dual => dlkf::Settings::default(),
                Method::Zhu => dlkf::Settings::paper(),
            },
            ..FilterSettings::default()
        },
    };
    let base = &mut s.settings;
    if let Some(f) = args.frame {
        base.frame = match f {
            Frame::Ned => NavigationFrame::Ned,
            Frame::Enu => NavigationFrame::Enu,
        };
    }
    if let Some(d) = args.declination {
        anyhow::ensure!(
            d.is_finite(),
            "--declination: expected a finite angle in degrees, found {d}"
        );
        base.declination = d.to_radians();
    }
    if args.no_mag {
        base.magnetic_stage = false;
    }
    if let Some(c) = calibration {
        dlkf_io::apply_field_reference(base, c);
    }
    s.validate()
        .map_err(|e| anyhow::anyhow!("settings after command-line options: {e}"))?;
    Ok(s)
}

fn new_filter(
    method: Method,
    s: &FilterSettings,
) -> anyhow::Result<Box<dyn OrientationFilter<f64>>> {
    let filter: Box<dyn OrientationFilter<f64>> = match method {
        Method::Dual => Box::new(Dlkf::new(s.settings).map_err(|e| anyhow::anyhow!("{e}"))?),
        Method::Zhu => Box::new(Zhu::new(s.zhu_settings()).map_err(|e| anyhow::anyhow!("{e}"))?),
    };
    Ok(filter)
}

/// Opens the input, with a progress bar (by bytes read) when stderr is a terminal and the input
/// is a file.
fn open_input(
    path: &Path,
    header: dlkf_io::Header,
) -> anyhow::Result<(CsvReader, Option<ProgressBar>)> {
    let is_file = path.as_os_str() != "-";
    if !(is_file && std::io::stderr().is_terminal()) {
        return Ok((CsvReader::open_with(path, header)?, None));
    }
    let name = path.display().to_string();
    let file = std::fs::File::open(path).with_context(|| format!("{name}: cannot open"))?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    let bar = ProgressBar::new(size).with_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {bytes}/{total_bytes} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let csv = CsvReader::from_file(&name, file, |f| bar.wrap_read(f), header)?;
    Ok((csv, Some(bar)))
}

fn calibrate(s: ImuSample, c: Option<&ImuCalibration<f64>>) -> ImuSample {
    let Some(c) = c else { return s };
    let apply =
        |cal: &Option<dlkf::Calibration<f64>>, v: [f64; 3]| cal.as_ref().map_or(v, |k| k.apply(v));
    ImuSample {
        gyro: apply(&c.gyro, s.gyro),
        accel: s.accel.map(|a| apply(&c.accel, a)),
        mag: s.mag.map(|m| apply(&c.mag, m)),
        ..s
    }
}

/// Formats one output line (with its newline) into `line`. Before initialisation every estimate
/// field is empty; without heading, yaw and its uncertainty are empty and the quaternion is the
/// tilt-only one. The time is written exactly ([`dlkf_io::Shortest`]), the quaternion with 9
/// decimals, angles and uncertainties in degrees with 4.
fn format_row(line: &mut String, t: f64, estimate: Option<&Estimate<f64>>, used: Used) {
    line.clear();
    let _ = write!(line, "{}", dlkf_io::Shortest(t));
    match estimate {
        Some(e) => {
            let q = e.best_quaternion().canonical();
            for v in [q.w, q.x, q.y, q.z] {
                line.push(',');
                push_fixed(line, v, 9);
            }
            for v in [Some(e.roll()), Some(e.pitch()), e.yaw()] {
                line.push(',');
                if let Some(v) = v {
                    push_fixed(line, v.to_degrees(), 4);
                }
            }
        }
        None => line.push_str(",,,,,,,"),
    }
    for flag in [used.accel, used.mag] {
        line.push_str(if flag { ",1" } else { ",0" });
    }
    let stds = estimate.map_or([None, None], |e| [Some(e.tilt_std()), e.heading_std()]);
    for v in stds {
        line.push(',');
        if let Some(v) = v {
            push_fixed(line, v.to_degrees(), 4);
        }
    }
    line.push('\n');
}

/// Appends `v` with exactly `decimals` decimals (at most 9), as two integers written by `itoa`
/// (several times faster than `{:.N}` and than `core::fmt`'s integer formatting, which dominated
/// the run time of `dlkf filter`); values too large for that are written in full.
fn push_fixed(out: &mut String, v: f64, decimals: u32) {
    let unit = 10u64.pow(decimals);
    let scaled = (v * unit as f64).round();
    if scaled.is_nan() || scaled.abs() >= 9.0e15 {
        let _ = write!(out, "{}", dlkf_io::Shortest(v));
        return;
    }
    let n = scaled as i64;
    if n < 0 {
        out.push('-');
    }
    let a = n.unsigned_abs();
    let mut digits = itoa::Buffer::new();
    out.push_str(digits.format(a / unit));
    out.push('.');
    let fraction = digits.format(a % unit);
    for _ in fraction.len()..decimals as usize {
        out.push('0');
    }
    out.push_str(fraction);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_before_initialisation_has_empty_estimate_fields() {
        let mut line = String::new();
        format_row(&mut line, 0.5, None, Used::default());
        assert_eq!(line, "0.5,,,,,,,,0,0,,\n");
        assert_eq!(
            line.matches(',').count(),
            OUTPUT_HEADER.matches(',').count()
        );
    }

    #[test]
    fn fixed_decimals_match_std_formatting() {
        for (v, d) in [
            (0.5, 9),
            (-0.123456789012, 9),
            (179.99996, 4),
            (-0.00001, 4),
            (1e20, 4),
            (f64::NAN, 4),
        ] {
            let mut s = String::new();
            push_fixed(&mut s, v, d);
            let expected = if v.abs() < 1e15 {
                format!("{v:.*}", d as usize).replace("-0.0000", "0.0000")
            } else {
                dlkf_io::Shortest(v).to_string()
            };
            assert_eq!(s, expected, "{v}");
        }
    }

    #[test]
    fn fixed_decimals_keep_the_leading_zeros_of_the_fraction() {
        // values whose fraction has 0 to 8 leading zeros, both signs, against `{:.N}`
        for d in [4, 9] {
            for k in 0..=d {
                for v in [3.0 + 7.0 * 10f64.powi(-k), -(0.0 + 5.0 * 10f64.powi(-k))] {
                    let mut s = String::new();
                    push_fixed(&mut s, v, d as u32);
                    assert_eq!(s, format!("{v:.*}", d as usize), "{v} with {d} decimals");
                }
            }
        }
    }

    #[test]
    fn first_sample_initialises_without_gyro() {
        let mut f = Dlkf::new(dlkf::Settings::default()).unwrap();
        let s = ImuSample {
            t: 1.0,
            gyro: [5.0, 0.0, 0.0],
            accel: Some([0.0, 0.0, 9.80665]),
            mag: Some([20.0, 0.0, 40.0]),
        };
        let used = step(&mut f, &s, None);
        assert!(used.accel);
        let e = f.estimate().unwrap();
        let mut line = String::new();
        format_row(&mut line, s.t, Some(&e), used);
        assert_eq!(
            line.matches(',').count(),
            OUTPUT_HEADER.matches(',').count()
        );
        assert!(line.starts_with("1,"), "{line}");
    }
}
