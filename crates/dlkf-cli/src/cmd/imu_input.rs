//! The options that say how to read an IMU recording's columns, shared by `dlkf filter` and
//! `dlkf calib`, the unit check both run on what they read, and the calibration file both read.

use dlkf_io::{AccelUnit, ColumnMap, GyroUnit, ImuReaderOptions, TimeUnit, UnitProblem};

/// Units and column names of an IMU recording.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ImuColumns {
    /// Unit of the gyro columns: rad/s or deg/s.
    #[arg(long, default_value = "rad/s")]
    pub gyro_unit: GyroUnit,
    /// Unit of the accelerometer columns: m/s2 or g.
    #[arg(long, default_value = "m/s2")]
    pub accel_unit: AccelUnit,
    /// Unit of the time column: s, ms, us or ns (a microcontroller's millis() or micros()).
    #[arg(long, default_value = "s")]
    pub time_unit: TimeUnit,
    /// Column names when they differ from t,gx,...,mz: e.g. `gx=gyro_x,gy=gyro_y,gz=gyro_z`.
    #[arg(long)]
    pub columns: Option<ColumnMap>,
}

impl ImuColumns {
    /// The reader options for these columns.
    pub fn reader_options(&self, ignore_magnetometer: bool, strict: bool) -> ImuReaderOptions {
        ImuReaderOptions {
            columns: self.columns.clone().unwrap_or_default(),
            gyro_unit: self.gyro_unit,
            accel_unit: self.accel_unit,
            time_unit: self.time_unit,
            ignore_magnetometer,
            strict,
            skip_bad_rows: false,
        }
    }
}

/// Prints the warning line for a unit problem of `file` (dlkf_io::UnitCheck).
pub fn warn(file: &str, problem: &UnitProblem) {
    eprintln!("dlkf: warning: {file}: {problem}");
}

/// Reads a calibration file (`dlkf_io::load_calibration`) and prints its warnings
/// ([`warn_calibration`]).
pub fn load_calibration(path: &std::path::Path) -> anyhow::Result<dlkf::ImuCalibration<f64>> {
    let cal = dlkf_io::load_calibration(path)?;
    warn_calibration(path, &cal);
    Ok(cal)
}

/// Prints the warnings about a calibration read from `path` (`dlkf_io::calibration_warnings`:
/// a section whose matrix mirrors the axes), once each.
pub fn warn_calibration(path: &std::path::Path, cal: &dlkf::ImuCalibration<f64>) {
    for w in dlkf_io::calibration_warnings(path, cal) {
        eprintln!("dlkf: warning: {w}");
    }
}
