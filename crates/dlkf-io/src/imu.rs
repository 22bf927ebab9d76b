//! IMU logs: CSV files with columns `t,gx,gy,gz,ax,ay,az[,mx,my,mz]` (any order, any further
//! columns ignored), read one sample at a time with unit conversion and validation.

use crate::error::{shorten, InputError, InputErrorKind};
use crate::table::{CsvReader, Row};
use dlkf::STANDARD_GRAVITY;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// The unit of the gyroscope columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GyroUnit {
    /// Radians per second (`rad/s`, the default).
    #[default]
    RadPerSecond,
    /// Degrees per second (`deg/s`).
    DegPerSecond,
}

impl GyroUnit {
    /// The factor converting this unit into rad/s.
    pub fn to_rad_per_second(self) -> f64 {
        match self {
            Self::RadPerSecond => 1.0,
            Self::DegPerSecond => std::f64::consts::PI / 180.0,
        }
    }
}

impl FromStr for GyroUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rad/s" => Ok(Self::RadPerSecond),
            "deg/s" => Ok(Self::DegPerSecond),
            _ => Err(format!("unknown gyro unit `{s}`, expected rad/s or deg/s")),
        }
    }
}

/// The unit of the accelerometer columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AccelUnit {
    /// Metres per second squared (`m/s2`, the default).
    #[default]
    MetrePerSecondSquared,
    /// Multiples of standard gravity (`g`, 9.80665 m/s²).
    StandardGravity,
}

impl AccelUnit {
    /// The factor converting this unit into m/s².
    pub fn to_metre_per_second_squared(self) -> f64 {
        match self {
            Self::MetrePerSecondSquared => 1.0,
            Self::StandardGravity => STANDARD_GRAVITY,
        }
    }
}

impl FromStr for AccelUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "m/s2" | "m/s^2" | "m/s²" => Ok(Self::MetrePerSecondSquared),
            "g" => Ok(Self::StandardGravity),
            _ => Err(format!(
                "unknown accelerometer unit `{s}`, expected m/s2 or g"
            )),
        }
    }
}

/// The unit of the time column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeUnit {
    /// Seconds (`s`, the default).
    #[default]
    Second,
    /// Milliseconds (`ms`: a microcontroller's `millis()`).
    Millisecond,
    /// Microseconds (`us` or `µs`: `micros()`).
    Microsecond,
    /// Nanoseconds (`ns`).
    Nanosecond,
}

impl TimeUnit {
    /// How many of this unit make a second: a time is divided by it (a correctly rounded
    /// division, so `12` ms reads as exactly the `f64` nearest 0.012 s).
    pub fn per_second(self) -> f64 {
        match self {
            Self::Second => 1.0,
            Self::Millisecond => 1e3,
            Self::Microsecond => 1e6,
            Self::Nanosecond => 1e9,
        }
    }

    /// The unit a thousand times finer (`None` below nanoseconds).
    pub fn finer(self) -> Option<Self> {
        match self {
            Self::Second => Some(Self::Millisecond),
            Self::Millisecond => Some(Self::Microsecond),
            Self::Microsecond => Some(Self::Nanosecond),
            Self::Nanosecond => None,
        }
    }

    /// The unit a thousand times coarser (`None` above seconds).
    pub fn coarser(self) -> Option<Self> {
        match self {
            Self::Second => None,
            Self::Millisecond => Some(Self::Second),
            Self::Microsecond => Some(Self::Millisecond),
            Self::Nanosecond => Some(Self::Microsecond),
        }
    }

    /// The unit's name, plural (`"milliseconds"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Second => "seconds",
            Self::Millisecond => "milliseconds",
            Self::Microsecond => "microseconds",
            Self::Nanosecond => "nanoseconds",
        }
    }

    /// The value of `--time-unit` that reads it (`"ms"`).
    pub fn option(self) -> &'static str {
        match self {
            Self::Second => "s",
            Self::Millisecond => "ms",
            Self::Microsecond => "us",
            Self::Nanosecond => "ns",
        }
    }
}

impl FromStr for TimeUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "µs" => Ok(Self::Microsecond),
            _ => [
                Self::Second,
                Self::Millisecond,
                Self::Microsecond,
                Self::Nanosecond,
            ]
            .into_iter()
            .find(|u| u.option() == s)
            .ok_or_else(|| format!("unknown time unit `{s}`, expected s, ms, us or ns")),
        }
    }
}

/// The logical columns of an IMU log, in order.
pub const IMU_COLUMNS: [&str; 10] = ["t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"];

/// Which header name holds each logical column (default: the logical name itself).
///
/// Parsed from `logical=header` pairs separated by commas, e.g. `gx=gyro_x,gy=gyro_y`; a pair
/// whose header name holds a comma or a quote is quoted whole, as in a CSV header:
/// `"t=time, s"` (a quote inside is written `""`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColumnMap {
    names: [String; 10],
}

impl Default for ColumnMap {
    fn default() -> Self {
        Self {
            names: IMU_COLUMNS.map(str::to_string),
        }
    }
}

impl ColumnMap {
    /// The header name of a logical column (one of [`IMU_COLUMNS`]).
    ///
    /// # Panics
    /// If `logical` is not one of [`IMU_COLUMNS`] (a programming error).
    pub fn header_name(&self, logical: &str) -> &str {
        let i = IMU_COLUMNS
            .iter()
            .position(|c| *c == logical)
            .expect("logical column name");
        &self.names[i]
    }
}

impl FromStr for ColumnMap {
    type Err = String;
    fn from_str(spec: &str) -> Result<Self, String> {
        let mut map = Self::default();
        let mut given = [false; IMU_COLUMNS.len()];
        // split as a header line is: a pair quoted whole may hold commas (`"t=time, s"`)
        let pairs = crate::table::header_names(spec).map_err(|_| {
            format!("`{spec}`: a quote is not closed, expected `\"logical=header\"`")
        })?;
        for pair in pairs.iter().map(|p| p.trim()).filter(|p| !p.is_empty()) {
            let (logical, header) = pair
                .split_once('=')
                .ok_or_else(|| format!("`{pair}`: expected logical=header, e.g. gx=gyro_x"))?;
            let (logical, header) = (logical.trim(), header.trim());
            let i = IMU_COLUMNS
                .iter()
                .position(|c| *c == logical)
                .ok_or_else(|| {
                    format!(
                        "`{logical}`: unknown column, expected one of {}",
                        IMU_COLUMNS.join(",")
                    )
                })?;
            if header.is_empty() {
                return Err(format!("`{pair}`: expected a header name after `=`"));
            }
            if std::mem::replace(&mut given[i], true) {
                return Err(format!("`{logical}` is mapped twice, expected it once"));
            }
            map.names[i] = header.to_string();
        }
        for (i, name) in map.names.iter().enumerate() {
            if let Some(j) = (i + 1..IMU_COLUMNS.len()).find(|&j| map.names[j] == *name) {
                return Err(format!(
                    "`{}` and `{}` would both read the header column `{name}`, expected a different column for each",
                    IMU_COLUMNS[i], IMU_COLUMNS[j]
                ));
            }
        }
        Ok(map)
    }
}

impl fmt::Display for ColumnMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pairs: Vec<String> = IMU_COLUMNS
            .iter()
            .zip(&self.names)
            .map(|(l, h)| {
                let pair = format!("{l}={h}");
                if pair.contains([',', '"']) {
                    format!("\"{}\"", pair.replace('"', "\"\""))
                } else {
                    pair
                }
            })
            .collect();
        f.write_str(&pairs.join(","))
    }
}

/// How to read an IMU log.
#[derive(Clone, Debug, Default)]
pub struct ImuReaderOptions {
    /// Header names of the logical columns. Default: `t,gx,…,mz` as is.
    pub columns: ColumnMap,
    /// Unit of the gyroscope columns. Default rad/s.
    pub gyro_unit: GyroUnit,
    /// Unit of the accelerometer columns. Default m/s².
    pub accel_unit: AccelUnit,
    /// Unit of the time column. Default s.
    pub time_unit: TimeUnit,
    /// Ignore magnetometer columns even when present. Default false.
    pub ignore_magnetometer: bool,
    /// Reject rows with NaN or infinite values instead of skipping (and counting) them.
    /// Default false.
    pub strict: bool,
    /// Skip (and count, [`ImuReader::bad_rows`]) the rows that cannot be read instead of
    /// failing: a wrong number of fields, a field that is not a number (garbage, a repeated
    /// header), an empty time or gyro field, a partly empty sensor, a line too long (counted
    /// once), a timestamp equal to the previous one; and return a row whose timestamp is
    /// earlier than the previous one (the sender's clock restarted, or a row out of order: the
    /// caller starts a new time base there) instead of failing. For a live stream (a serial
    /// port), where such lines are usual. Default false.
    pub skip_bad_rows: bool,
}

/// One IMU sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Timestamp, s.
    pub t: f64,
    /// Angular rate, rad/s.
    pub gyro: [f64; 3],
    /// Specific force as the accelerometer reports it, m/s²; `None` when this row has no
    /// accelerometer sample (all three fields empty: a slower accelerometer).
    pub accel: Option<[f64; 3]>,
    /// Magnetic field in the file's unit (µT by convention); `None` when this row has no
    /// magnetometer sample (all three fields empty) or the file has no magnetometer columns.
    pub mag: Option<[f64; 3]>,
}

/// Streams [`ImuSample`]s from a CSV log in constant memory.
///
/// Timestamps must increase strictly. Rows with a NaN or infinite value are skipped and counted
/// ([`ImuReader::skipped`]), or rejected in strict mode; rows that cannot be read are an error,
/// or skipped and counted with [`ImuReaderOptions::skip_bad_rows`] ([`ImuReader::bad_rows`]).
pub struct ImuReader {
    csv: CsvReader,
    /// Indices of t, gx, gy, gz, ax, ay, az.
    idx: [usize; 7],
    mag_idx: Option<[usize; 3]>,
    gyro_scale: f64,
    accel_scale: f64,
    /// Time units per second.
    time_divisor: f64,
    strict: bool,
    skip_bad_rows: bool,
    last_t: Option<f64>,
    skipped: u64,
    /// Why the first skipped row was skipped: the error strict mode would have raised.
    first_skipped: Option<InputError>,
    bad_rows: u64,
    /// Why the first bad row was skipped: the error it would have been.
    first_bad_row: Option<InputError>,
    /// The line of the last bad row.
    last_bad_line: Option<u64>,
}

impl ImuReader {
    /// Opens a log (plain or gzip CSV; `-` for standard input).
    pub fn open(path: &Path, options: &ImuReaderOptions) -> Result<Self, InputError> {
        Self::new(CsvReader::open(path)?, options)
    }

    /// Reads a log from an open table, checking that its header has the needed columns.
    ///
    /// The magnetometer is used when the header has any of the mapped `mx,my,mz` names (then
    /// all three are required) and `ignore_magnetometer` is false.
    pub fn new(csv: CsvReader, options: &ImuReaderOptions) -> Result<Self, InputError> {
        let cols = &options.columns;
        let require = |logical: &str| csv.require(cols.header_name(logical), Some(logical));
        let mut idx = [0; 7];
        for (slot, logical) in idx.iter_mut().zip(&IMU_COLUMNS[..7]) {
            *slot = require(logical)?;
        }
        let mag_names = &IMU_COLUMNS[7..];
        let any_mag = mag_names
            .iter()
            .any(|l| csv.column(cols.header_name(l)).is_some());
        let mag_idx = if any_mag && !options.ignore_magnetometer {
            Some([require("mx")?, require("my")?, require("mz")?])
        } else {
            None
        };
        Ok(Self {
            csv,
            idx,
            mag_idx,
            gyro_scale: options.gyro_unit.to_rad_per_second(),
            accel_scale: options.accel_unit.to_metre_per_second_squared(),
            time_divisor: options.time_unit.per_second(),
            strict: options.strict,
            skip_bad_rows: options.skip_bad_rows,
            last_t: None,
            skipped: 0,
            first_skipped: None,
            bad_rows: 0,
            first_bad_row: None,
            last_bad_line: None,
        })
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        self.csv.file()
    }

    /// The line number (1-based) of the last sample returned.
    pub fn line(&self) -> u64 {
        self.csv.line()
    }

    /// Whether magnetometer columns are read.
    pub fn has_magnetometer(&self) -> bool {
        self.mag_idx.is_some()
    }

    /// The number of rows skipped so far because a value was NaN or infinite.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Why the first skipped row was skipped (its file, line, column and value): the error
    /// that strict mode raises there.
    pub fn first_skipped(&self) -> Option<&InputError> {
        self.first_skipped.as_ref()
    }

    /// The number of rows skipped so far because they could not be read
    /// ([`ImuReaderOptions::skip_bad_rows`]).
    pub fn bad_rows(&self) -> u64 {
        self.bad_rows
    }

    /// Why the first bad row was skipped: the error it would have been without
    /// [`ImuReaderOptions::skip_bad_rows`].
    pub fn first_bad_row(&self) -> Option<&InputError> {
        self.first_bad_row.as_ref()
    }

    /// The next valid sample, or `None` at the end of the file. An error in gzip input from a
    /// file is reported as the gzip corruption behind it, if any ([`CsvReader::diagnose`]).
    pub fn next_sample(&mut self) -> Result<Option<ImuSample>, InputError> {
        loop {
            match self.next_read()? {
                Some(ImuRead::Sample(s)) => return Ok(Some(s)),
                Some(ImuRead::Skipped) => {}
                None => return Ok(None),
            }
        }
    }

    /// As [`Self::next_sample`], but with [`ImuReaderOptions::skip_bad_rows`] it returns after
    /// each row it skips too, so that a caller reading a live stream can say so at once. Corrupt
    /// gzip data that shows only at the end (gzip's checksum) is then reported with the rows
    /// skipped before it ([`InputErrorKind::CorruptGzipAfterSkipping`]).
    pub fn next_read(&mut self) -> Result<Option<ImuRead>, InputError> {
        match self.read_sample() {
            Ok(sample) => Ok(sample.map(ImuRead::Sample)),
            Err(e) if self.skip_bad_rows && is_bad_row(&e.kind) => {
                // a line over 64 MiB is read (and refused) 64 MiB at a time: one bad row
                let same_long_line =
                    matches!(e.kind, InputErrorKind::LineTooLong) && e.line == self.last_bad_line;
                self.bad_rows += u64::from(!same_long_line);
                self.last_bad_line = e.line;
                self.first_bad_row.get_or_insert(e);
                Ok(Some(ImuRead::Skipped))
            }
            Err(e) => Err(match &self.first_bad_row {
                Some(first) if e.is_gzip_corruption() => e.after_skipping(self.bad_rows, first),
                _ => self.csv.diagnose(e),
            }),
        }
    }

    fn read_sample(&mut self) -> Result<Option<ImuSample>, InputError> {
        loop {
            let Some(row) = self.csv.next_row()? else {
                return Ok(None);
            };
            let scales = [self.gyro_scale, self.accel_scale];
            let parsed = parse_sample(&row, &self.idx, self.mag_idx.as_ref(), scales)?;
            let sample = match parsed {
                Parsed::Sample(s) => s,
                Parsed::NonFinite(col) => {
                    let found = shorten(row.text(col));
                    let kind = if row.number(col)?.is_some_and(f64::is_finite) {
                        InputErrorKind::ConversionOverflow { found }
                    } else {
                        InputErrorKind::NonFinite { found }
                    };
                    let error = row.error(col, kind);
                    if self.strict {
                        return Err(error);
                    }
                    self.skipped += 1;
                    self.first_skipped.get_or_insert(error);
                    continue;
                }
            };
            let sample = ImuSample {
                t: sample.t / self.time_divisor,
                ..sample
            };
            if let Some(prev) = self.last_t {
                // a new time base (a restarted clock, a row out of order): returned
                let restarted = self.skip_bad_rows && sample.t < prev;
                if !restarted {
                    row.check_later(self.idx[0], prev, sample.t)?;
                }
            }
            self.last_t = Some(sample.t);
            return Ok(Some(sample));
        }
    }
}

impl Iterator for ImuReader {
    type Item = Result<ImuSample, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_sample().transpose()
    }
}

/// What [`ImuReader::next_read`] read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImuRead {
    /// A valid sample.
    Sample(ImuSample),
    /// A row skipped as unreadable ([`ImuReaderOptions::skip_bad_rows`]; counted in
    /// [`ImuReader::bad_rows`]).
    Skipped,
}

/// Whether an error of this kind is one row's, which [`ImuReaderOptions::skip_bad_rows`]
/// skips (not the input's: a read error, a missing column).
fn is_bad_row(kind: &InputErrorKind) -> bool {
    use InputErrorKind as K;
    matches!(
        kind,
        K::FieldCount { .. }
            | K::ExtraFields { .. }
            | K::Truncated { .. }
            | K::LineTooLong
            | K::NotNumeric { .. }
            | K::EmptyField
            | K::PartialAccelerometer
            | K::PartialMagnetometer
            | K::DuplicateTimestamp { .. }
            | K::CarriageReturnLines
    )
}

/// A parsed row: a sample with finite values, or the first column holding NaN/infinity.
enum Parsed {
    Sample(ImuSample),
    NonFinite(usize),
}

/// The row's sample with the gyro and accelerometer multiplied by `scales` (to rad/s and m/s²),
/// or the first column whose value is not finite once converted.
fn parse_sample(
    row: &Row<'_>,
    idx: &[usize; 7],
    mag_idx: Option<&[usize; 3]>,
    [gyro_scale, accel_scale]: [f64; 2],
) -> Result<Parsed, InputError> {
    let mut v = [0.0; 4];
    for (slot, &i) in v.iter_mut().zip(&idx[..4]) {
        *slot = row.required(i)?;
    }
    for g in &mut v[1..] {
        *g *= gyro_scale;
    }
    let accel_idx = [idx[4], idx[5], idx[6]];
    let accel = parse_triple(row, &accel_idx, InputErrorKind::PartialAccelerometer)?
        .map(|a| a.map(|x| x * accel_scale));
    let mag = match mag_idx {
        Some(m) => parse_triple(row, m, InputErrorKind::PartialMagnetometer)?,
        None => None,
    };
    let non_finite = idx[..4]
        .iter()
        .zip(&v)
        .chain(accel_idx.iter().zip(accel.iter().flatten()))
        .chain(mag_idx.into_iter().flatten().zip(mag.iter().flatten()))
        .find(|(_, x)| !x.is_finite());
    if let Some((&col, _)) = non_finite {
        return Ok(Parsed::NonFinite(col));
    }
    Ok(Parsed::Sample(ImuSample {
        t: v[0],
        gyro: [v[1], v[2], v[3]],
        accel,
        mag,
    }))
}

/// All three fields empty: no sample (a slower sensor); all three present: a sample; otherwise
/// the error `partial`.
fn parse_triple(
    row: &Row<'_>,
    idx: &[usize; 3],
    partial: InputErrorKind,
) -> Result<Option<[f64; 3]>, InputError> {
    let values = [
        row.number(idx[0])?,
        row.number(idx[1])?,
        row.number(idx[2])?,
    ];
    match values {
        [Some(x), Some(y), Some(z)] => Ok(Some([x, y, z])),
        [None, None, None] => Ok(None),
        _ => {
            let k = values.iter().position(Option::is_none).unwrap_or(0);
            Err(row.error(idx[k], partial))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &'static str, opts: &ImuReaderOptions) -> Result<Vec<ImuSample>, InputError> {
        let csv = CsvReader::from_reader("imu.csv", text.as_bytes())?;
        ImuReader::new(csv, opts)?.collect()
    }

    const HEADER: &str = "t,gx,gy,gz,ax,ay,az,mx,my,mz,extra\n";

    #[test]
    fn bad_rows_are_skipped_and_a_restarted_clock_returned_with_skip_bad_rows() {
        // in ms: a row out of order, 0.5 ms back, starts a new time base as a restart does
        let text = "t,gx,gy,gz,ax,ay,az\n\
                    5000,0,0,0,0,0,1\n\
                    oops\n\
                    6000,0,0,0,0,0,1,\n\
                    6000,0,0,0,0,0,1\n\
                    6000,0,0,0,0,0,1\n\
                    5999.5,0,0,0,0,0,1\n\
                    7000,0,0,0,x,0,1\n\
                    0,0,0,0,0,0,1\n\
                    1,0,0,0,0,0,1\n";
        let skip = ImuReaderOptions {
            skip_bad_rows: true,
            time_unit: TimeUnit::Millisecond,
            ..Default::default()
        };
        let csv = CsvReader::from_reader("imu.csv", text.as_bytes()).unwrap();
        let mut r = ImuReader::new(csv, &skip).unwrap();
        let mut reads = Vec::new();
        while let Some(read) = r.next_read().unwrap() {
            reads.push(match read {
                ImuRead::Sample(s) => Some(s.t),
                ImuRead::Skipped => None,
            });
        }
        let (n, t) = (None, Some);
        assert_eq!(
            reads,
            [t(5.0), n, n, t(6.0), n, t(5.9995), n, t(0.0), t(0.001)]
        );
        assert_eq!(r.bad_rows(), 4);
        let first = r.first_bad_row().unwrap().to_string();
        assert_eq!(
            first,
            "imu.csv: line 3: column `gx`: expected 7 fields as in the header, found 1"
        );
        // without the option the first is the error
        assert!(read(text, &ImuReaderOptions::default()).is_err());
        assert_eq!("us".parse(), Ok(TimeUnit::Microsecond));
        assert!("min".parse::<TimeUnit>().is_err());
        assert!("t,,gx".parse::<crate::Header>().is_err());
    }

    #[test]
    fn reads_samples_with_and_without_magnetometer() {
        let text = "t,gx,gy,gz,ax,ay,az,mx,my,mz,extra\n\
                    0,1,2,3,4,5,6,7,8,9,x\n\
                    0.01,1,2,3,4,5,6,,,,y\n";
        let s = read(text, &ImuReaderOptions::default()).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].t, 0.0);
        assert_eq!(s[0].gyro, [1.0, 2.0, 3.0]);
        assert_eq!(s[0].accel, Some([4.0, 5.0, 6.0]));
        assert_eq!(s[0].mag, Some([7.0, 8.0, 9.0]));
        assert_eq!(s[1].mag, None);
        let opts = ImuReaderOptions {
            ignore_magnetometer: true,
            ..Default::default()
        };
        assert_eq!(read(text, &opts).unwrap()[0].mag, None);
    }

    #[test]
    fn six_column_file_has_no_magnetometer() {
        let csv =
            CsvReader::from_reader("imu.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,1\n".as_bytes())
                .unwrap();
        let r = ImuReader::new(csv, &ImuReaderOptions::default()).unwrap();
        assert!(!r.has_magnetometer());
    }

    #[test]
    fn units_are_converted() {
        let opts = ImuReaderOptions {
            gyro_unit: GyroUnit::DegPerSecond,
            accel_unit: AccelUnit::StandardGravity,
            ..Default::default()
        };
        let s = read("t,gx,gy,gz,ax,ay,az\n0,180,0,-90,0,0,1\n", &opts).unwrap();
        assert!((s[0].gyro[0] - std::f64::consts::PI).abs() < 1e-15);
        assert!((s[0].gyro[2] + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(s[0].accel.map(|a| a[2]), Some(9.80665));
    }

    #[test]
    fn column_map_renames_and_reports_mapped_names() {
        let map: ColumnMap = "gx=gyro_x, gy=gyro_y,gz=gyro_z".parse().unwrap();
        assert_eq!(map.header_name("gx"), "gyro_x");
        assert_eq!(map.header_name("ax"), "ax");
        let opts = ImuReaderOptions {
            columns: map,
            ..Default::default()
        };
        let s = read("t,gyro_x,gyro_y,gyro_z,ax,ay,az\n0,1,2,3,4,5,6\n", &opts).unwrap();
        assert_eq!(s[0].gyro, [1.0, 2.0, 3.0]);
        let e = read("t,gx,gyro_y,gyro_z,ax,ay,az\n0,1,2,3,4,5,6\n", &opts).unwrap_err();
        assert!(e.to_string().contains("column `gyro_x`: missing"), "{e}");
        assert!("gq=x".parse::<ColumnMap>().is_err());
        assert!("gx".parse::<ColumnMap>().is_err());
        for (spec, expected) in [
            ("t=time,t=wx", "`t` is mapped twice"),
            (
                "gx=wx,gy=wx",
                "`gx` and `gy` would both read the header column `wx`",
            ),
            (
                "gx=ax",
                "`gx` and `ax` would both read the header column `ax`",
            ),
        ] {
            let e = spec.parse::<ColumnMap>().unwrap_err();
            assert!(e.starts_with(expected), "{spec}: {e}");
        }
        // swapping two columns is fine
        assert!("gx=gy,gy=gx".parse::<ColumnMap>().is_ok());
        assert!("gx=".parse::<ColumnMap>().is_err());
        // a header name with a comma or a quote: the pair quoted whole, as in a CSV header
        let quoted: ColumnMap = r#""t=time, s",gx=wx,"gy=dia ("")""#.parse().unwrap();
        assert_eq!(
            (quoted.header_name("t"), quoted.header_name("gy")),
            ("time, s", "dia (\")")
        );
        assert_eq!(quoted.to_string().parse::<ColumnMap>().unwrap(), quoted);
        assert!(r#""t=time, s"#.parse::<ColumnMap>().is_err());
    }

    #[test]
    fn missing_one_magnetometer_column_is_an_error() {
        let e = read(
            "t,gx,gy,gz,ax,ay,az,mx,my\n0,1,2,3,4,5,6,7,8\n",
            &Default::default(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 1: column `mz`: missing, expected it in the header"
        );
    }

    #[test]
    fn empty_accelerometer_fields_mean_no_accelerometer_sample_and_partial_ones_are_errors() {
        let text = "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,5,6\n0.01,1,2,3,,,\n";
        let s = read(text, &Default::default()).unwrap();
        assert_eq!((s[0].accel, s[1].accel), (Some([4.0, 5.0, 6.0]), None));
        let text = "t,gx,gy,gz,ax,ay,az\n0,1,2,3,4,,6\n";
        let e = read(text, &Default::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 2: column `ay`: empty, expected all three accelerometer fields or none (no sample) to be empty"
        );
    }

    #[test]
    fn partially_empty_magnetometer_is_an_error() {
        let text = "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,1,2,3,4,5,6,7,,9\n";
        let e = read(text, &Default::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 2: column `my`: empty, expected all three magnetometer fields or none (no sample) to be empty"
        );
    }

    #[test]
    fn non_finite_rows_are_skipped_and_counted_or_rejected_in_strict_mode() {
        let text = "t,gx,gy,gz,ax,ay,az,mx,my,mz,extra\n\
                    0,1,2,3,4,5,6,7,8,9,nan\n\
                    1,nan,2,3,4,5,6,7,8,9,0\n\
                    2,1,2,3,4,5,6,7,8,inf,0\n\
                    3,1,2,3,4,5,6,7,8,9,0\n";
        let csv = CsvReader::from_reader("imu.csv", text.as_bytes()).unwrap();
        let mut r = ImuReader::new(csv, &Default::default()).unwrap();
        let ts: Vec<f64> = r.by_ref().map(|s| s.unwrap().t).collect();
        assert_eq!(
            ts,
            vec![0.0, 3.0],
            "NaN in an ignored column does not matter"
        );
        assert_eq!(r.skipped(), 2);
        // the first skipped row's reason is the error strict mode raises
        assert_eq!(
            r.first_skipped().map(|e| e.to_string()).as_deref(),
            Some("imu.csv: line 3: column `gx`: expected a finite number, found `nan`")
        );
        let strict = ImuReaderOptions {
            strict: true,
            ..Default::default()
        };
        let e = read(text, &strict).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 3: column `gx`: expected a finite number, found `nan`"
        );
    }

    #[test]
    fn values_that_overflow_in_si_units_are_skipped_or_rejected_in_strict_mode() {
        // 2e307 g is finite as written but infinite in m/s²; 1e308 °/s stays finite in rad/s
        let text = "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,2e307\n1,1e308,0,0,0,0,1\n";
        let units = ImuReaderOptions {
            gyro_unit: GyroUnit::DegPerSecond,
            accel_unit: AccelUnit::StandardGravity,
            ..Default::default()
        };
        let csv = CsvReader::from_reader("imu.csv", text.as_bytes()).unwrap();
        let mut r = ImuReader::new(csv, &units).unwrap();
        let s: Vec<ImuSample> = r.by_ref().map(|s| s.unwrap()).collect();
        assert_eq!((s.len(), s[0].t, r.skipped()), (1, 1.0, 1));
        assert!(s[0].gyro[0].is_finite());
        let strict = ImuReaderOptions {
            strict: true,
            ..units
        };
        let e = read(text, &strict).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 2: column `az`: expected a number that stays finite in rad/s or m/s², \
             found `2e307`"
        );
    }

    #[test]
    fn timestamps_must_increase() {
        let dup = format!("{HEADER}0,1,2,3,4,5,6,7,8,9,0\n0,1,2,3,4,5,6,7,8,9,0\n");
        let e = read(Box::leak(dup.into_boxed_str()), &Default::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 3: column `t`: duplicate timestamp 0 s, expected a value greater than the previous line's"
        );
        let back = format!("{HEADER}1,1,2,3,4,5,6,7,8,9,0\n0.5,1,2,3,4,5,6,7,8,9,0\n");
        let e = read(Box::leak(back.into_boxed_str()), &Default::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 3: column `t`: timestamp 0.5 s goes backwards, expected a value greater than 1 s"
        );
    }

    #[test]
    fn non_numeric_field_names_column() {
        let e = read("t,gx,gy,gz,ax,ay,az\n0,1,2,x3,4,5,6\n", &Default::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "imu.csv: line 2: column `gz`: expected a number, found `x3`"
        );
    }

    #[test]
    fn unit_names_parse() {
        assert_eq!("deg/s".parse::<GyroUnit>().unwrap(), GyroUnit::DegPerSecond);
        assert_eq!(
            "g".parse::<AccelUnit>().unwrap(),
            AccelUnit::StandardGravity
        );
        assert!("rpm".parse::<GyroUnit>().is_err());
    }
}
