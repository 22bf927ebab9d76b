#![forbid(unsafe_code)]
#![warn(missing_docs)]
//! Input and output for dlkf: a streaming CSV reader for IMU logs, atomic output files, and the
//! accuracy metrics used to evaluate orientation estimates against ground truth.

pub mod bias;
pub mod error;
pub mod eval;
pub mod imu;
pub mod magnetometer;
pub mod output;
pub mod run;
pub mod saturation;
pub mod settings_file;
pub mod shortest;
pub mod table;
pub mod units_check;

pub use error::{InputError, InputErrorKind};
pub use eval::{
    evaluate, pair_rows, sample_errors, EvalError, Join, Orientations, Rmse, RmseAccumulator,
    SampleErrors,
};
pub use imu::{
    AccelUnit, ColumnMap, GyroUnit, ImuRead, ImuReader, ImuReaderOptions, ImuSample, TimeUnit,
};
pub use magnetometer::{MagProblem, MagReading};
pub use output::{
    check_not_input, remove_temporary_files, staged_file, write_file, AtomicFile, LineOutput,
    OutputError, TempPath,
};
pub use run::{step, Used};
pub use saturation::{Saturated, SaturationCheck};
pub use settings_file::{
    apply_field_reference, calibration_warnings, default_settings_toml, load_calibration,
    read_text_file, settings_toml, FilterSettings, SettingsFileError, ZhuOptions,
    MAX_TEXT_FILE_BYTES,
};
pub use shortest::{four_decimals, Shortest};
pub use table::{CsvReader, Header, Row};
pub use units_check::{AxisMap, Reading, UnitCheck, UnitProblem};
