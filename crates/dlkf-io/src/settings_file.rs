//! TOML files: filter settings (`dlkf::Settings<f64>` plus an optional `[zhu]` table of Method B
//! options) and IMU calibrations (`dlkf::ImuCalibration<f64>`).
//!
//! Settings files may omit any top-level setting (its default is used) but may not contain
//! unknown keys, so a misspelt setting is an error rather than silently ignored. An optional
//! setting that is on by default (e.g. `rest_bias`, `mag_gate`, `accel_lowpass_time`) is switched
//! off with `name = false`; a table that is given must hold every required field (`dlkf settings
//! --print-default` prints them all), and inside it an omitted optional field is off.

use dlkf::{FieldReference, ImuCalibration, Settings, SettingsError, ZhuSettings, ZhuTransition};
use std::fmt::Write as _;
use std::path::Path;
use toml::{Table, Value};

/// A settings or calibration file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SettingsFileError {
    /// The file could not be read.
    #[error("{file}: cannot read: {error}")]
    Read {
        /// The file name.
        file: String,
        /// The operating-system error (part of the message, not a `source()`).
        error: std::io::Error,
    },
    /// Not valid TOML, or a value of the wrong type.
    #[error("{file}: {location}{message}")]
    Syntax {
        /// The file name.
        file: String,
        /// `line N: column M: ` when known.
        location: String,
        /// The parser's message (one line).
        message: String,
    },
    /// A key that is not a setting.
    #[error("{file}: {location}unknown setting `{key}`, expected a field of dlkf::Settings (see `dlkf settings --print-default`) or [zhu]")]
    Unknown {
        /// The file name.
        file: String,
        /// `line N: ` when known.
        location: String,
        /// The dotted key path.
        key: String,
    },
    /// `name = false` for a setting that cannot be switched off.
    #[error("{file}: setting `{key}` cannot be switched off with `false`, expected a value")]
    NotOptional {
        /// The file name.
        file: String,
        /// The dotted key path.
        key: String,
    },
    /// A setting outside its valid range.
    #[error("{file}: {location}setting `{key}` must be {}", error.requirement)]
    Invalid {
        /// The file name.
        file: String,
        /// `line N: ` of the line that sets it, when known.
        location: String,
        /// The setting as written in the file (a dotted path: `zhu.forgetting_factor`).
        key: String,
        /// Which field and what it must satisfy.
        error: SettingsError,
    },
    /// A calibration that is not usable (non-finite or singular).
    #[error("{file}: {location}{error}")]
    Calibration {
        /// The file name.
        file: String,
        /// `line N: ` of the line that sets the refused entry, when known.
        location: String,
        /// What is wrong.
        error: dlkf::ImuCalibrationError,
    },
}

/// Method B options: the `[zhu]` table of a settings file (the rest is shared with Method A).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZhuOptions {
    /// Forgetting factor λ ∈ [0.5, 1], dimensionless. Default 0.999.
    pub forgetting_factor: f64,
    /// Transition matrix form. Default `exact`.
    pub transition: ZhuTransition,
}

impl Default for ZhuOptions {
    fn default() -> Self {
        let z = ZhuSettings::<f64>::default();
        Self {
            forgetting_factor: z.forgetting_factor,
            transition: z.transition,
        }
    }
}

/// The contents of a settings file.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FilterSettings {
    /// Method A settings (also the shared part of Method B).
    pub settings: Settings<f64>,
    /// Method B options.
    pub zhu: ZhuOptions,
}

impl FilterSettings {
    /// The Method B settings: the shared settings plus the `[zhu]` options.
    pub fn zhu_settings(&self) -> ZhuSettings<f64> {
        ZhuSettings {
            base: self.settings,
            forgetting_factor: self.zhu.forgetting_factor,
            transition: self.zhu.transition,
        }
    }

    /// Checks both the shared settings and the Method B options.
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.zhu_settings().validate()
    }

    /// Parses a settings file's text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<Self, SettingsFileError> {
        let mut table = parse_toml(text, file)?;
        check_finite(&table, "", file, text)?;
        let zhu = match table.remove("zhu") {
            Some(v) => v.clone().try_into().map_err(|e| {
                // every field of `[zhu]` has a default: none is missing
                let error = |path: &str, value| {
                    let inner = path.strip_prefix("zhu.").unwrap_or(path);
                    nested(inner, value).try_into::<ZhuOptions>().err()
                };
                let (key, e) = failing_setting("zhu", &v, &e, &error, &Table::new());
                setting_error(file, text, &key, &e)
            })?,
            None => ZhuOptions::default(),
        };
        let defaults = Table::try_from(Settings::<f64>::default()).expect("settings serialise");
        let mut switched_off = Vec::new();
        let typed = without_switches(&table, &defaults, "", &mut switched_off);
        check_types(&typed, &defaults, file, text)?;
        // Deserialised through JSON, where a switched-off setting is `null` (= `None`), over the
        // defaults (serde leaves an optional part out of the file off; here it keeps its default)
        let mut json =
            serde_json::to_value(Settings::<f64>::default()).expect("settings serialise");
        if let (Some(all), serde_json::Value::Object(given)) =
            (json.as_object_mut(), to_json_with_nulls(&table, &defaults))
        {
            all.extend(given);
        }
        let settings: Settings<f64> =
            serde_json::from_value(json).map_err(|e| {
                match named_field(&e.to_string(), "unknown field") {
                    Some(key) => unknown(file, text, key),
                    None => SettingsFileError::NotOptional {
                        file: file.to_string(),
                        key: switched_off.join(", "),
                    },
                }
            })?;
        check_round_trip(&table, &settings, file, text)?;
        let out = Self { settings, zhu };
        let invalid = |error: SettingsError, key: String| SettingsFileError::Invalid {
            file: file.to_string(),
            location: location(text, &key),
            key,
            error,
        };
        // the shared settings first, so that an error of Method B's own is one of `[zhu]`
        out.settings
            .validate()
            .map_err(|e| invalid(e, e.field.to_string()))?;
        out.validate()
            .map_err(|e| invalid(e, format!("zhu.{}", e.field)))?;
        Ok(out)
    }

    /// Reads and parses a settings file.
    pub fn load(path: &Path) -> Result<Self, SettingsFileError> {
        let (text, file) = read(path)?;
        Self::parse(&text, &file)
    }
}

/// Deserialises each setting on its own (inside a table too: [`failing_setting`]), so a type
/// error names its setting and line. `defaults`: the default settings as a table, which tells
/// whose a missing field is.
fn check_types(
    table: &Table,
    defaults: &Table,
    file: &str,
    text: &str,
) -> Result<(), SettingsFileError> {
    let error = |path: &str, value: Value| nested(path, value).try_into::<Settings<f64>>().err();
    for (k, v) in table {
        let Some(e) = error(k, v.clone()) else {
            continue;
        };
        if named_field(e.message(), "unknown field").is_some() {
            return Err(unknown(file, text, k)); // the first unknown setting in the file's order
        }
        let (key, e) = failing_setting(k, v, &e, &error, defaults);
        return Err(setting_error(file, text, &key, &e));
    }
    Ok(())
}

/// The innermost setting (a dotted path) inside `value`, the value of `path`, whose own value
/// fails to deserialise (`error` of a path and a value), with its error; `path` and its error
/// `e` when no single entry of a table fails alone (an error of their combination). A required
/// field left out is every entry's error: it is the error of the innermost table whose default
/// (in `defaults`, the default settings as a table) has that field, or, where the default has
/// no such table (a choice such as `mag_gate.reference`, whose default is a string), whose
/// removal from its parent takes the error away; else of `path`.
fn failing_setting(
    path: &str,
    value: &Value,
    e: &toml::de::Error,
    error: &dyn Fn(&str, Value) -> Option<toml::de::Error>,
    defaults: &Table,
) -> (String, toml::de::Error) {
    if let Value::Table(t) = value {
        for (k, v) in t {
            let inner = format!("{path}.{k}");
            let missing_without = |field: &str| {
                let mut rest = t.clone();
                rest.remove(k);
                error(path, Value::Table(rest))
                    .is_some_and(|e| named_field(e.message(), "missing field") == Some(field))
            };
            let own = error(&inner, v.clone()).filter(|e| {
                match named_field(e.message(), "missing field") {
                    None => true,
                    Some(field) => {
                        v.is_table()
                            && (has_default(defaults, &inner, field)
                                || default_table_at(defaults, &inner).is_none()
                                    && !missing_without(field))
                    }
                }
            });
            if let Some(e) = own {
                return failing_setting(&inner, v, &e, error, defaults);
            }
        }
    }
    (path.to_string(), e.clone())
}

/// The field a serde error `message` of the `kind` "missing field" or "unknown field" names
/// (``missing field `name` ``).
fn named_field<'a>(message: &'a str, kind: &str) -> Option<&'a str> {
    message
        .strip_prefix(kind)?
        .strip_prefix(" `")?
        .split('`')
        .next()
}

/// [`SettingsFileError::Unknown`] for the setting `key` of `file`.
fn unknown(file: &str, text: &str, key: &str) -> SettingsFileError {
    SettingsFileError::Unknown {
        file: file.to_string(),
        location: location(text, key),
        key: key.to_string(),
    }
}

/// `line N: ` of the line that sets `key` ([`line_of`]), or else its innermost parent (a key
/// inside an inline table: `reference = { known = { … } }`), or nothing.
fn location(text: &str, key: &str) -> String {
    let mut key = key;
    loop {
        if let Some(l) = line_of(text, key) {
            return format!("line {l}: ");
        }
        match key.rsplit_once('.') {
            Some((parent, _)) => key = parent,
            None => return String::new(),
        }
    }
}

/// Whether the table at the dotted `path` of `defaults` has the key `field`.
fn has_default(defaults: &Table, path: &str, field: &str) -> bool {
    default_table_at(defaults, path).is_some_and(|t| t.contains_key(field))
}

/// The table at the dotted `path` of `defaults`, if the defaults have one there.
fn default_table_at<'a>(defaults: &'a Table, path: &str) -> Option<&'a Table> {
    path.split('.')
        .try_fold(defaults, |table, key| match table.get(key) {
            Some(Value::Table(t)) => Some(t),
            _ => None,
        })
}

/// A table holding `value` at the dotted `path`.
fn nested(path: &str, value: Value) -> Value {
    path.rsplit('.').fold(value, |inner, key| {
        let mut t = Table::new();
        t.insert(key.to_string(), inner);
        Value::Table(t)
    })
}

/// A type error in setting `key`, located at the line that sets it (`key = …` or `[key…]`).
fn setting_error(file: &str, text: &str, key: &str, e: &toml::de::Error) -> SettingsFileError {
    located(file, text, key, e.message())
}

/// Rejects a NaN or an infinity anywhere in the file (TOML allows `nan` and `inf`; no setting
/// takes them), naming the setting and its line.
fn check_finite(
    table: &Table,
    prefix: &str,
    file: &str,
    text: &str,
) -> Result<(), SettingsFileError> {
    for (k, v) in table {
        let path = format!("{prefix}{k}");
        let bad = match v {
            Value::Float(x) => !x.is_finite(),
            Value::Array(a) => a
                .iter()
                .any(|e| matches!(e, Value::Float(x) if !x.is_finite())),
            Value::Table(t) => {
                check_finite(t, &format!("{path}."), file, text)?;
                false
            }
            _ => false,
        };
        if bad {
            let message = format!("expected a finite number, found {v}");
            return Err(located(file, text, &path, &message));
        }
    }
    Ok(())
}

/// An error in setting `key` (a dotted path) with `message`, located by [`line_of`].
fn located(file: &str, text: &str, key: &str, message: &str) -> SettingsFileError {
    SettingsFileError::Syntax {
        file: file.to_string(),
        location: location(text, key),
        message: format!("setting `{key}`: {}", message.replace('\n', " ").trim()),
    }
}

/// The line (1-based) that sets `key` (a dotted path): `name = …` (after its table's `[…]` line
/// for a key inside a table), or else the line that opens the table `[key]` or a sub-table.
fn line_of(text: &str, key: &str) -> Option<usize> {
    let (table, name) = key.rsplit_once('.').unwrap_or(("", key));
    let opens = |l: &str, t: &str| {
        l.strip_prefix('[')
            .and_then(|r| r.strip_prefix(t))
            .is_some_and(|r| r.starts_with(']') || r.starts_with('.'))
    };
    let sets = |l: &str| {
        l.strip_prefix(name)
            .is_some_and(|r| r.trim_start().starts_with('='))
    };
    let lines: Vec<&str> = text.lines().map(str::trim_start).collect();
    let start = match table {
        "" => Some(0),
        t => lines.iter().position(|l| opens(l, t)),
    };
    start
        .and_then(|s| lines[s..].iter().position(|l| sets(l)).map(|i| s + i))
        .or_else(|| lines.iter().position(|l| opens(l, key)))
        .map(|l| l + 1)
}

/// Whether `v` is a `false` that switches off a non-boolean setting with default `default`.
fn is_switch(v: &Value, default: Option<&Value>) -> bool {
    *v == Value::Boolean(false) && !matches!(default, Some(Value::Boolean(_)))
}

/// `user` without the switched-off settings (their dotted paths are collected).
fn without_switches(user: &Table, defaults: &Table, prefix: &str, off: &mut Vec<String>) -> Table {
    let mut out = Table::new();
    for (k, v) in user {
        let d = defaults.get(k);
        if is_switch(v, d) {
            off.push(format!("{prefix}{k}"));
            continue;
        }
        let v = match (v, d) {
            (Value::Table(u), Some(Value::Table(dt))) => {
                Value::Table(without_switches(u, dt, &format!("{prefix}{k}."), off))
            }
            (Value::Table(u), _) => Value::Table(without_switches(
                u,
                &Table::new(),
                &format!("{prefix}{k}."),
                off,
            )),
            _ => v.clone(),
        };
        out.insert(k.clone(), v);
    }
    out
}

/// `user` as JSON with every switched-off setting as `null`.
fn to_json_with_nulls(user: &Table, defaults: &Table) -> serde_json::Value {
    let mut map = serde_json::Map::new();
    for (k, v) in user {
        let d = defaults.get(k);
        let j = if is_switch(v, d) {
            serde_json::Value::Null
        } else if let Value::Table(t) = v {
            let empty = Table::new();
            let dt = match d {
                Some(Value::Table(dt)) => dt,
                _ => &empty,
            };
            to_json_with_nulls(t, dt)
        } else {
            serde_json::to_value(v).expect("TOML values convert to JSON")
        };
        map.insert(k.clone(), j);
    }
    serde_json::Value::Object(map)
}

/// Rejects any key of `user` that did not survive deserialisation (an unknown, ignored field).
fn check_round_trip(
    user: &Table,
    settings: &Settings<f64>,
    file: &str,
    text: &str,
) -> Result<(), SettingsFileError> {
    let back = Table::try_from(*settings).expect("settings serialise");
    first_missing(user, &back, "").map_or(Ok(()), |key| Err(unknown(file, text, &key)))
}

fn first_missing(user: &Table, back: &Table, prefix: &str) -> Option<String> {
    for (k, v) in user {
        let path = format!("{prefix}{k}");
        match (v, back.get(k)) {
            // `name = false` switches off a setting, which must exist
            (v, None) if *v == Value::Boolean(false) && doc(&path).is_some() => {}
            (_, None) => return Some(path),
            (Value::Table(u), Some(Value::Table(b))) => {
                if let Some(p) = first_missing(u, b, &format!("{path}.")) {
                    return Some(p);
                }
            }
            _ => {}
        }
    }
    None
}

/// Makes the calibration's field magnitude (and dip) the magnetometer gate's reference. Without a
/// gate, or without a field magnitude in the calibration, the settings are unchanged.
pub fn apply_field_reference(settings: &mut Settings<f64>, calibration: &ImuCalibration<f64>) {
    if let (Some(gate), Some(norm)) = (settings.mag_gate.as_mut(), calibration.field_norm) {
        gate.reference = FieldReference::Known {
            norm,
            dip: calibration.dip,
        };
    }
}

/// `settings` as a plain (uncommented) settings file that parses back into exactly `settings`:
/// optional settings that are on by default but off here are written as `name = false`.
pub fn settings_toml(settings: &FilterSettings) -> String {
    let defaults = Table::try_from(Settings::<f64>::default()).expect("settings serialise");
    let mut table = Table::try_from(settings.settings).expect("settings serialise");
    let off: Vec<String> = defaults
        .keys()
        .filter(|k| !table.contains_key(*k))
        .cloned()
        .collect();
    table.insert(
        "zhu".into(),
        Value::try_from(settings.zhu).expect("options serialise"),
    );
    let mut out: String = off.iter().map(|k| format!("{k} = false\n")).collect();
    out.push_str(&toml::to_string(&table).expect("settings serialise"));
    out
}

/// Reads, parses and validates an IMU calibration file (`dlkf::ImuCalibration<f64>` as TOML).
pub fn load_calibration(path: &Path) -> Result<ImuCalibration<f64>, SettingsFileError> {
    let (text, file) = read(path)?;
    // from the text, not a parsed table, so that an error has its line and column
    let cal: ImuCalibration<f64> = toml::from_str(&text).map_err(|e| syntax(&file, &text, &e))?;
    cal.validate()
        .map_err(|error| SettingsFileError::Calibration {
            file: file.clone(),
            location: location(&text, &calibration_key(&error)),
            error,
        })?;
    Ok(cal)
}

/// The key (a dotted path, for [`line_of`]) of the entry a calibration error refuses.
fn calibration_key(e: &dlkf::ImuCalibrationError) -> String {
    use dlkf::{CalibrationEntry as Entry, CalibrationError as Error};
    let name = match e.error {
        Error::NonFinite(Entry::Offset { .. }) => "offset",
        Error::NonFinite(Entry::Matrix { .. }) | Error::SingularMatrix => "matrix",
        Error::NonFinite(Entry::FieldNorm) | Error::FieldNorm => "field_norm",
        Error::NonFinite(Entry::Dip) | Error::DipAngle => "dip",
    };
    match e.section {
        Some(section) => format!("{}.{name}", section.name()),
        None => name.to_string(),
    }
}

/// The warnings about a calibration `cal` read from `file` that is valid but suspect: one line
/// per section whose matrix mirrors the axes ([`ImuCalibration::mirrored`]), e.g. `calib.toml:
/// [mag]: determinant -1.0200: this matrix mirrors the axes; if it is not a deliberate axis
/// correction the columns are wrong`.
pub fn calibration_warnings(file: &Path, cal: &ImuCalibration<f64>) -> Vec<String> {
    cal.mirrored()
        .map(|(section, det)| {
            format!(
                "{}: [{}]: determinant {}: this matrix mirrors the axes; if it is not a deliberate axis correction the columns are wrong",
                file.display(),
                section.name(),
                crate::four_decimals(det)
            )
        })
        .collect()
}

/// The largest settings, calibration or scenario file that [`read_text_file`] reads, bytes
/// (1 MiB; `dlkf settings --print-default` writes about 9 KiB).
pub const MAX_TEXT_FILE_BYTES: u64 = 1 << 20;

/// Reads a whole UTF-8 text file of at most [`MAX_TEXT_FILE_BYTES`]: a larger file, or a device
/// such as `/dev/zero`, is an error (`io::ErrorKind::FileTooLarge`) after reading one byte more,
/// not a read that fills the memory.
pub fn read_text_file(path: &Path) -> std::io::Result<String> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_TEXT_FILE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    // the size first: the cut at the limit may split a character
    if bytes.len() as u64 > MAX_TEXT_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            "larger than 1 MiB, too large for a settings, calibration or scenario file",
        ));
    }
    String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

fn read(path: &Path) -> Result<(String, String), SettingsFileError> {
    let file = path.display().to_string();
    match read_text_file(path) {
        Ok(t) => Ok((t, file)),
        Err(error) => Err(SettingsFileError::Read { file, error }),
    }
}

fn parse_toml(text: &str, file: &str) -> Result<Table, SettingsFileError> {
    text.parse::<Table>().map_err(|e| syntax(file, text, &e))
}

/// A one-line syntax error with the line and column of the error's span when known.
fn syntax(file: &str, text: &str, e: &toml::de::Error) -> SettingsFileError {
    let location = e
        .span()
        .map(|s| {
            let before = &text[..s.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            // in characters, as an editor counts them (the span is in bytes)
            let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
                .chars()
                .count()
                + 1;
            format!("line {line}: column {col}: ")
        })
        .unwrap_or_default();
    SettingsFileError::Syntax {
        file: file.to_string(),
        location,
        message: e.message().replace('\n', " ").trim().to_string(),
    }
}

/// What the default settings hold for a documented key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Example {
    /// The key is in the defaults; its default value is printed.
    Present,
    /// Off by default; printed commented out with this example value.
    Off(&'static str),
    /// A table that is off by default; printed commented out with its fields' examples.
    OffTable,
}

use Example::{Off, OffTable, Present};

/// Every setting: dotted path, meaning and unit, and what the defaults hold. The printed default
/// comes from the code (`Settings::default()`), so only the explanations live here.
const DOCS: &[(&str, &str, Example)] = &[
    ("frame", "Navigation frame of the outputs: \"ned\" (north-east-down, gravity [0, 0, +g]) or \"enu\" (east-north-up). dlkf filter --frame overrides it.", Present),
    ("gravity", "Local gravity magnitude g, m/s².", Present),
    ("gyro_max_rate", "Largest plausible angular rate, rad/s: a faster gyro sample is a glitch, skipped with its time step. 125 is above what a ±4000 °/s gyro can read (121 rad/s); set it above your sensor's range·√3 (at least 2). `gyro_max_rate = false`: no limit (the paper).", Present),
    ("max_time_step", "Longest time step the gyro propagation takes, s (> 0): a longer one is a gap (dropped samples, a garbled timestamp), across which one gyro reading cannot tell how the sensor turned, so the estimate is dropped and starts again from the next accelerometer (and magnetometer) sample; the gyro bias is kept. `max_time_step = false`: every step is taken, the estimate turned across a gap by the reading after it (the paper).", Present),
    ("gyro_noise_density", "Gyro white-noise density (angle random walk) per body axis [x, y, z], rad/s/√Hz; the per-sample variance is density²/dt. The paper's gyro: 2.157e-4.", Present),
    ("process_noise", "How the process noise Q is discretised: \"discretised\" (Q = dt·L S Lᵀ, S the gyro noise PSD, L = −[x×]) or \"paper_literal\" (as printed in the paper, about 1/dt² too large).", Present),
    ("gyro_sample", "Gyro sample driving the propagation: \"current\" (the mean rate over the interval ending at the sample) or \"mean_of_last_two\" (trapezoidal, for instantaneous rates).", Present),
    ("accel_noise_std", "Accelerometer noise, one sigma per axis per sample, m/s² (with accel_lowpass_time but without accel_consistency: the error of the low-passed vector).", Present),
    ("accel_max_g", "Largest plausible accelerometer magnitude in multiples of gravity, dimensionless (≥ 1.5): a sample above it is a glitch and changes nothing. 32 is above what a ±16 g sensor can read (16√3 = 27.7 g); set it above your sensor's range·√3. `accel_max_g = false`: no limit (the paper).", Present),
    ("accel_lowpass_time", "Time constant of the accelerometer low-pass in the gyro-propagated frame, s: averages out linear accelerations without smearing rotation. `accel_lowpass_time = false`: raw samples (the paper; accel_consistency then has no effect).", Present),
    ("skip_repeated_mag", "Skip a magnetometer sample bit-identical to the previous one (a sensor repeating its last reading), true/false.", Present),
    ("mag_noise_std", "Magnetometer noise, one sigma per axis per sample, magnetometer units (µT).", Present),
    ("declination", "Magnetic declination added to the magnetic heading, rad, positive east, within ±π; 0 = magnetic heading. dlkf filter --declination (degrees) overrides it.", Present),
    ("initial_gravity_std", "Initial one-sigma uncertainty of each gravity-state component, m/s² (unless [startup] sets its own).", Present),
    ("initial_mag_std", "Initial one-sigma uncertainty of each magnetic-state component for magnetic_model = \"vector\", magnetometer units (µT).", Present),
    ("magnetic_stage", "Whether the magnetic (heading) stage runs, true/false. dlkf filter --no-mag switches it off.", Present),
    ("accel_adaptation", "Adaptive accelerometer covariance on e = | ‖a‖ − g | (the paper's): R_a = σ_a² while e ≤ inflate_above, σ_a² + inflation_gain·e² up to reject_above, skipped beyond. Off by default; uncomment to switch on.", OffTable),
    ("accel_adaptation.inflate_above", "Norm deviation below which the accelerometer gets its nominal covariance, m/s².", Off("0.1")),
    ("accel_adaptation.reject_above", "Norm deviation at or beyond which the accelerometer sample is skipped, m/s².", Off("1.5")),
    ("accel_adaptation.inflation_gain", "Factor c of the variance inflation c·e², dimensionless.", Off("1.0")),
    ("accel_adaptation.max_rate", "Angular rate above which the accelerometer sample is skipped, rad/s (at least 0.1); omit for no rate test.", Off("10.0")),
    ("accel_consistency", "When the low-pass stands aside: samples consistent with the predicted gravity within their noise for min_duration are used directly with accel_noise_std, otherwise the low-passed vector with lowpass_std; after a consistent phase, strongly accelerated samples are skipped for norm_gate_time. No effect without accel_lowpass_time; `accel_consistency = false` (above the first table) switches it off.", Present),
    ("accel_consistency.width", "Width of the consistency test in standard deviations: consistent when ‖z − x⁻‖² < width²·(3σ_a² + tr P⁻), dimensionless.", Present),
    ("accel_consistency.min_duration", "How long consecutive samples must be consistent before they are used directly, s (> 0).", Present),
    ("accel_consistency.lowpass_std", "One-sigma error per axis of the low-passed vector (its R_a), m/s².", Present),
    ("accel_consistency.norm_gate_time", "How long after the last consistent sample the norm gate applies, s.", Present),
    ("accel_consistency.reject_above", "Norm deviation | ‖a‖ − g | at or beyond which a sample is skipped within norm_gate_time, m/s².", Present),
    ("accel_lowpass_norm_gate", "The gate on the low-passed vector's norm: while | ‖a_f‖ − g_ref |, averaged over averaging_time, stays at max_deviation or beyond (a turn, a loop: an acceleration the low-pass cannot average out), the low-passed vector is skipped and the gyro carries the attitude; g_ref is the nearer of gravity and the accelerometer's own norm at the last rest (rest_bias); not for samples used directly. No effect without accel_lowpass_time; `accel_lowpass_norm_gate = false` (above the first table) switches it off.", Present),
    ("accel_lowpass_norm_gate.max_deviation", "Averaged norm deviation | ‖a_f‖ − g_ref | of the low-passed vector at or beyond which it is skipped, m/s² (> 0).", Present),
    ("accel_lowpass_norm_gate.averaging_time", "Time constant of the deviation's own low-pass, s (> 0): a shock does not close the gate, a turn does.", Present),
    ("accel_lowpass_norm_gate.max_skip_time", "Before the first rest phase (g_ref = gravity alone): after the deviation has stayed beyond max_deviation this long, s, samples are used again until it falls below (an accelerometer whose norm is off and that is never at rest).", Present),
    ("accel_innovation_gate", "Accelerometer innovation gate with bounded gyro-only time. Off by default; uncomment to switch on.", OffTable),
    ("accel_innovation_gate.max_angle", "Skip the update when measured and predicted gravity differ by more than this angle, rad (0.1745 = 10°).", Off("0.1745")),
    ("accel_innovation_gate.max_gyro_only_time", "After this long of consecutive skips, samples are used again, s.", Off("2.0")),
    ("rest_bias", "Gyro bias estimation from rest phases (gyro and accelerometer only). `rest_bias = false` (above the first table) switches it off.", Present),
    ("rest_bias.filter_time", "Time constant of the gyro and accelerometer low-passes the rest detector compares against, s.", Present),
    ("rest_bias.max_gyro_deviation", "Largest deviation of a gyro sample from its low-pass at rest, rad/s.", Present),
    ("rest_bias.max_accel_deviation", "Largest deviation of an accelerometer sample from its low-pass at rest, m/s².", Present),
    ("rest_bias.max_rate", "Largest low-passed angular rate at rest (bias included), rad/s.", Present),
    ("rest_bias.min_duration", "How long the sensor must be steady before it counts as at rest, s.", Present),
    ("rest_bias.measurement_std", "One-sigma noise of a gyro sample as a bias measurement at rest, rad/s.", Present),
    ("rest_bias.random_walk", "Bias random walk, rad/s/√s.", Present),
    ("rest_bias.initial_std", "Initial one-sigma bias uncertainty, rad/s.", Present),
    ("rest_bias.clip", "Largest plausible bias magnitude per axis, rad/s; the filter's estimates are clipped to it, and an axis set beyond it with set_bias keeps its value.", Present),
    ("motion_bias", "Gyro bias estimation in motion: the gravity stage's accepted corrections, which a residual bias makes systematic, are integrated into rest_bias's estimate (its part across gravity; within rest_bias.clip); only from accepted samples inside the innovation gate, not at rest or in start-up, while turning slower than max_rate, from samples whose norm lies within max_norm_deviation of g or of the norm at the last rest; what it moved widens the rest gate at the next rest. No effect without rest_bias. `motion_bias = false` (above the first table) switches it off.", Present),
    ("motion_bias.time_constant", "Time constant of the integral feedback, s (> 0): a constant residual bias is learned in about this time plus the gravity stage's own.", Present),
    ("motion_bias.max_norm_deviation", "Largest norm deviation | ‖a‖ − g | (or from the norm at the last rest) of an accelerometer sample whose correction is learned from, m/s² (> 0).", Present),
    ("motion_bias.max_rate", "Largest angular rate (bias subtracted) at which corrections are learned from, rad/s (> 0): in a faster rotation a tilt offset looks like a bias of the rate times the offset.", Present),
    ("steady_turn", "Gravity along the axis of a steady turn: once rest_bias's body-frame low-passes have stayed steady (the accelerometer within max_accel_change of where it was when the turn began, the axis within max_axis_change) while the sensor turned through min_angle at min_rate or more, the gravity measurement is the low-passed accelerometer vector projected on the rotation axis (a turning vehicle's centripetal acceleration lies across it), with no norm rule or gate, used only while rest_bias's variance is below half its initial one (the bias measured), when the tilt it removes exceeds 3σ of the axis's direction error √(rate_error² + σ_b²)/rate, and when it brings the norm nearer to g or to the norm at the last rest. No effect without rest_bias. `steady_turn = false` (above the first table) switches it off.", Present),
    ("steady_turn.min_rate", "Smallest low-passed angular rate (bias subtracted) of a steady turn, rad/s (≥ 0.01).", Present),
    ("steady_turn.min_angle", "How far the sensor must have turned steadily before the axis is used, rad (> 0).", Present),
    ("steady_turn.max_accel_change", "Largest change of the low-passed accelerometer vector (body axes) since the turn began, scaled back by √(1 + (rate·rest_bias.filter_time)²) (the low-pass's shrinking of a component turning with the sensor), m/s² (> 0).", Present),
    ("steady_turn.max_axis_change", "Largest change of the rotation axis's direction since the turn began, rad (> 0, ≤ π/2).", Present),
    ("steady_turn.rate_error", "One-sigma error of the bias-corrected rate across the axis besides the bias filter's own, rad/s (> 0): with the bias variance σ_b² it tilts the axis by √(rate_error² + σ_b²)/rate, whose variance the measurement carries.", Present),
    ("magnetic_model", "The magnetic stage's model: the [magnetic_model.heading] table (heading-only stage: the magnetometer never changes tilt) or `magnetic_model = \"vector\"` above the first table (the paper's 3-state filter on the field vector).", Present),
    ("magnetic_model.heading", "Parameters of the heading-only model.", Present),
    ("magnetic_model.heading.process_noise", "Extra heading process noise, rad²/s (absorbs gyro scale and vertical-bias errors).", Present),
    ("magnetic_model.heading.timing_uncertainty", "Magnetometer timing uncertainty in gyro sample periods (inflates the heading variance during fast rotation); omit for none.", Present),
    ("magnetic_model.heading.innovation_gate", "Skip samples whose heading disagrees with the gyro-propagated one by more than this, rad; omit for no gate.", Present),
    ("magnetic_model.heading.max_gyro_only_time", "Longest time heading may run on the gyro alone because of the innovation gate, s.", Present),
    ("mag_gate", "Magnetometer gate (paper Eq 14 and more): a sample outside it is skipped. `mag_gate = false` (above the first table) uses every sample.", Present),
    ("mag_gate.norm_threshold", "Norm gate width as a fraction of the reference magnitude ‖h‖, dimensionless.", Present),
    ("mag_gate.dip_threshold", "Dip gate width, rad; omit for no dip gate.", Present),
    ("mag_gate.reference", "Reference field: \"first_sample\" (the sample that initialised the heading) or { known = { norm = 48.5, dip = 1.1 } } (norm in magnetometer units, dip in rad, dip optional). dlkf filter --calib sets it from the calibration.", Present),
    ("mag_gate.learning_time", "Time constant with which the reference follows accepted samples, s; omit for a fixed reference.", Present),
    ("mag_gate.filter_time", "Time constant of the low-passed field that the gate tests, s; omit to test raw samples.", Present),
    ("mag_gate.new_field_time", "Accept a new steady field (e.g. another room) after this long, s; omit for never.", Present),
    ("mag_gate.glitch_ratio", "A sample more than this many times both the reference's and the low-passed field's magnitude, or (with filter_time) less than the low-passed field's divided by it, is a glitch, skipped (no magnetometer reads 1000 times the Earth's field), unless such samples have lasted 1 s; dimensionless, ≥ 10; omit for no limit.", Present),
    ("startup", "Fast convergence after initialisation. `startup = false` (above the first table) switches it off.", Present),
    ("startup.duration", "Length of the start-up phase after the first accelerometer sample, s (magnetometer gates bypassed, heading gain floor).", Present),
    ("startup.gravity_std", "Initial one-sigma of each gravity-state component, m/s².", Present),
    ("startup.heading_std", "Initial one-sigma heading uncertainty (heading model), rad.", Present),
    ("startup.fast_time", "Fastest time constant used during start-up, s.", Present),
    ("zhu", "Options of Method B (dlkf filter --method zhu); the settings above are shared with it.", Present),
    ("zhu.forgetting_factor", "Forgetting factor λ in [0.5, 1]: P⁻ = ΦPΦᵀ/λ + Q; 1 is the ordinary Kalman filter.", Present),
    ("zhu.transition", "Transition matrix: \"exact\" (exp(−[ω×]dt)) or \"first_order\" (I − [ω×]dt).", Present),
];

/// The defaults as a TOML table, with the `[zhu]` options.
fn default_table() -> Table {
    let mut t = Table::try_from(Settings::<f64>::default()).expect("settings serialise");
    t.insert(
        "zhu".into(),
        Value::try_from(ZhuOptions::default()).expect("options serialise"),
    );
    t
}

fn doc(path: &str) -> Option<&'static (&'static str, &'static str, Example)> {
    DOCS.iter().find(|(p, _, _)| *p == path)
}

/// The documented keys directly under `prefix` (e.g. `"mag_gate."`, `""` for the top level).
fn children(
    prefix: &str,
) -> impl Iterator<Item = &'static (&'static str, &'static str, Example)> + '_ {
    DOCS.iter().filter(move |(p, _, _)| {
        p.strip_prefix(prefix)
            .is_some_and(|rest| !rest.contains('.'))
    })
}

/// Writes `text` as `# ` comment lines wrapped at 100 columns, after a blank line.
fn comment(out: &mut String, text: &str) {
    out.push('\n');
    let mut line = String::from("#");
    for word in text.split_whitespace() {
        if line.len() > 1 && line.chars().count() + 1 + word.chars().count() > 100 {
            let _ = writeln!(out, "{line}");
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    let _ = writeln!(out, "{line}");
}

/// The commented settings file of `dlkf settings --print-default`: every field with its meaning,
/// unit and default; optional parts that are off by default appear commented out.
pub fn default_settings_toml() -> String {
    let mut out = String::from(
        "# dlkf filter settings (TOML), read by `dlkf filter --settings FILE`.\n\
         # Every setting is listed with its meaning and unit; the values shown are the defaults.\n\
         # Delete a top-level line to use its default (inside a table every field without `#` is\n\
         # required, and an optional field left out is off). SI units and radians; magnetometer\n\
         # quantities in the magnetometer's unit (µT by convention). Command-line options (--frame,\n\
         # --declination, --no-mag, --calib) override the file. Lines starting with `# [` or `# name =` are\n\
         # settings that are off by default: uncomment them to switch them on.\n",
    );
    print_table(&mut out, &default_table(), "");
    out
}

fn print_table(out: &mut String, table: &Table, prefix: &str) {
    let text = |k: &str| doc(&format!("{prefix}{k}")).map_or("", |d| d.1);
    for (k, v) in table.iter().filter(|(_, v)| !v.is_table()) {
        comment(out, text(k));
        let _ = writeln!(out, "{k} = {v}");
    }
    for (path, t, ex) in children(prefix) {
        if let Off(e) = ex {
            comment(out, t);
            let _ = writeln!(out, "# {} = {e}", &path[prefix.len()..]);
        }
    }
    for (k, v) in table.iter() {
        if let Value::Table(sub) = v {
            let path = format!("{prefix}{k}");
            comment(out, text(k));
            let _ = writeln!(out, "[{path}]");
            print_table(out, sub, &format!("{path}."));
        }
    }
    for (path, t, _) in children(prefix).filter(|d| d.2 == OffTable) {
        comment(out, t);
        let _ = writeln!(out, "# [{path}]");
        for (child, ct, ex) in children(&format!("{path}.")) {
            if let Off(e) = ex {
                comment(out, ct);
                let _ = writeln!(out, "# {} = {e}", &child[path.len() + 1..]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dlkf::NavigationFrame;

    fn keys(t: &Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            out.push(format!("{prefix}{k}"));
            if let Value::Table(sub) = v {
                if k != "reference" {
                    keys(sub, &format!("{prefix}{k}."), out);
                }
            }
        }
    }

    #[test]
    fn printed_default_parses_back_into_the_defaults() {
        let text = default_settings_toml();
        let parsed = FilterSettings::parse(&text, "default.toml").unwrap();
        assert_eq!(parsed, FilterSettings::default());
    }

    #[test]
    fn every_setting_of_the_default_and_paper_settings_is_documented() {
        let mut all = Vec::new();
        keys(&default_table(), "", &mut all);
        let paper = Table::try_from(Settings::<f64>::paper()).unwrap();
        keys(&paper, "", &mut all);
        for k in &all {
            assert!(doc(k).is_some(), "setting `{k}` has no entry in DOCS");
        }
        let mut present = Vec::new();
        keys(&default_table(), "", &mut present);
        for (p, _, ex) in DOCS {
            assert_eq!(
                *ex == Present,
                present.contains(&p.to_string()),
                "DOCS entry `{p}`: Present must match the defaults"
            );
        }
    }

    #[test]
    fn uncommented_optional_settings_parse() {
        let text: String = default_settings_toml()
            .lines()
            .map(|l| {
                let is_setting = l.starts_with("# [")
                    || l.strip_prefix("# ").is_some_and(|r| {
                        r.split_once(" = ").is_some_and(|(k, _)| {
                            k.chars().all(|c| c.is_ascii_lowercase() || c == '_')
                        })
                    });
                if is_setting {
                    &l[2..]
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let s = FilterSettings::parse(&text, "all.toml").unwrap();
        assert!(s
            .settings
            .accel_adaptation
            .is_some_and(|a| a.max_rate == Some(10.0)));
        assert!(s.settings.accel_innovation_gate.is_some());
    }

    #[test]
    fn partial_file_overrides_only_what_it_names() {
        let text = "frame = \"enu\"\nmag_gate = false\nrest_bias = false\naccel_lowpass_time = false\n[zhu]\nforgetting_factor = 0.99\n";
        let s = FilterSettings::parse(text, "s.toml").unwrap();
        assert_eq!(s.settings.frame, NavigationFrame::Enu);
        assert!(s.settings.mag_gate.is_none());
        assert!(s.settings.rest_bias.is_none());
        assert!(s.settings.accel_lowpass_time.is_none());
        assert_eq!(s.zhu.forgetting_factor, 0.99);
        assert_eq!(s.settings.gravity, 9.80665);
        assert!(s.settings.startup.is_some());
        let t = "[mag_gate]\nnorm_threshold = 0.1\nreference = { known = { norm = 48.5 } }\n";
        let s = FilterSettings::parse(t, "s.toml").unwrap();
        let g = s.settings.mag_gate.unwrap();
        assert_eq!(
            g.reference,
            FieldReference::Known {
                norm: 48.5,
                dip: None
            }
        );
        assert_eq!(
            g.learning_time, None,
            "omitted optional field inside a table is off"
        );
    }

    #[test]
    fn unknown_keys_bad_values_and_syntax_errors_are_one_line_messages() {
        let e = FilterSettings::parse("gravty = 9.8\n", "s.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml: line 1: unknown setting `gravty`"),
            "{e}"
        );
        // several: the first in the file
        let e = FilterSettings::parse("foo = 1\nbar = 2\n", "s.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml: line 1: unknown setting `foo`"),
            "{e}"
        );
        let e = FilterSettings::parse(
            "[mag_gate]\nnorm_threshold = 0.1\nreference = \"first_sample\"\nlearnig_time = 3.0\n",
            "s.toml",
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml: line 4: unknown setting `mag_gate.learnig_time`"),
            "{e}"
        );
        let e = FilterSettings::parse("[zhu]\nlambda = 1\n", "s.toml").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("s.toml: line 2: setting `zhu.lambda`: unknown field `lambda`"),
            "{e}"
        );
        // inside a table, the key and its line (was the table's header and name)
        for (text, expected) in [
            (
                "gravity = 9.8\n\n[zhu]\nforgetting_factor = 0.99\n\ntransition = \"bogus\"\n",
                "s.toml: line 6: setting `zhu.transition`: unknown variant `bogus`",
            ),
            (
                "[mag_gate]\nnorm_threshold = \"wide\"\n",
                "s.toml: line 2: setting `mag_gate.norm_threshold`: invalid type: string \"wide\"",
            ),
            // a required field left out is the table's error, at its header (it named the
            // table's one given field), the inner table's when the field is its own
            (
                "gravity = 9.8\n[rest_bias]\nfilter_time = 1.0\n",
                "s.toml: line 2: setting `rest_bias`: missing field `",
            ),
            (
                "gravity = 9.8\n[magnetic_model]\n[magnetic_model.heading]\nprocess_noise = 1e-8\n",
                "s.toml: line 3: setting `magnetic_model.heading`: missing field `",
            ),
            // inside a choice, whose default is no table (`reference = "first_sample"`): the
            // table that lacks the field, in a table of its own or inline (at its parent's line)
            (
                "[mag_gate]\nnorm_threshold = 0.05\n\n[mag_gate.reference.known]\ndip = 1.0\n",
                "s.toml: line 4: setting `mag_gate.reference.known`: missing field `norm`",
            ),
            (
                "[mag_gate]\nnorm_threshold = 0.05\nreference = { known = { dip = 1.0 } }\n",
                "s.toml: line 3: setting `mag_gate.reference.known`: missing field `norm`",
            ),
            // a field the outer table lacks stays the outer table's
            (
                "[mag_gate]\ndip_threshold = 0.07\n[mag_gate.reference.known]\nnorm = 48.0\ndip = 1.0\n",
                "s.toml: line 1: setting `mag_gate`: missing field `norm_threshold`",
            ),
        ] {
            let e = FilterSettings::parse(text, "s.toml")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(expected), "{text}: {e}");
        }
        let e = FilterSettings::parse("gravity = -1.0\n", "s.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "s.toml: line 1: setting `gravity` must be finite and > 0 (m/s²)"
        );
        let e = FilterSettings::parse(
            "frame = \"ned\"\n[zhu]\nforgetting_factor = 1.5\n",
            "s.toml",
        );
        assert_eq!(
            e.unwrap_err().to_string(),
            "s.toml: line 3: setting `zhu.forgetting_factor` must be in [0.5, 1]"
        );
        let e = FilterSettings::parse("gravity = false\n", "s.toml").unwrap_err();
        assert!(
            e.to_string().contains("`gravity` cannot be switched off"),
            "{e}"
        );
        let e = FilterSettings::parse("\ngravity = \"x\"\n", "s.toml").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("s.toml: line 2: setting `gravity`: "),
            "{msg}"
        );
        assert!(!msg.contains('\n'), "{msg}");
        let e = FilterSettings::parse("a = = 1\n", "s.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml: line 1: column 5: "),
            "{e}"
        );
        // columns count characters, not bytes (`σ` and `°` are two bytes each)
        let e = FilterSettings::parse("# σ\n\"°\" = = 1\n", "s.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml: line 2: column 7: "),
            "{e}"
        );
    }

    /// The core types' own serde form (not the settings file's, which keeps omitted parts at
    /// their defaults) reads back what it wrote: an optional part left out is off (it read back
    /// the default's, so the paper preset came back with rest bias, start-up and low-pass), and
    /// an unknown field is an error.
    #[test]
    fn settings_serialised_with_serde_read_back_the_same() {
        let zhu = ZhuSettings::<f64> {
            base: Settings::paper(),
            ..ZhuSettings::default()
        };
        for s in [Settings::<f64>::paper(), Settings::default()] {
            let back: Settings<f64> = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
            assert_eq!(back, s);
        }
        let back: ZhuSettings<f64> = toml::from_str(&toml::to_string(&zhu).unwrap()).unwrap();
        assert_eq!(back, zhu);
        let e = toml::from_str::<Settings<f64>>("accel_noise_stdd = 0.05\n").unwrap_err();
        assert!(
            e.message().starts_with("unknown field `accel_noise_stdd`"),
            "{e}"
        );
        let e = toml::from_str::<ZhuSettings<f64>>("lambda = 0.9\n").unwrap_err();
        assert!(e.message().starts_with("unknown field `lambda`"), "{e}");
    }

    #[test]
    fn a_misspelt_setting_switched_off_is_an_unknown_setting() {
        for (text, key) in [
            ("mag_gat = false\n", "mag_gat"),
            ("restbias = false\n", "restbias"),
            (
                "[mag_gate]\nnorm_threshold = 0.1\nreference = \"first_sample\"\nfoo = false\n",
                "mag_gate.foo",
            ),
        ] {
            let e = FilterSettings::parse(text, "s.toml").unwrap_err();
            assert!(
                e.to_string()
                    .contains(&format!(": unknown setting `{key}`")),
                "{text}: {e}"
            );
        }
        // real optional settings still switch off, whether on or off by default
        let s = FilterSettings::parse("mag_gate = false\naccel_adaptation = false\n", "s.toml");
        let s = s.unwrap().settings;
        assert!(s.mag_gate.is_none() && s.accel_adaptation.is_none());
    }

    #[test]
    fn a_nan_or_infinite_setting_is_named_with_its_line() {
        for (text, message) in [
            ("gravity = nan\n", "s.toml: line 1: setting `gravity`: expected a finite number, found nan"),
            ("frame = \"ned\"\ngravity = -inf\n", "s.toml: line 2: setting `gravity`: expected a finite number, found -inf"),
            ("gyro_noise_density = [1e-3, nan, 1e-3]\n", "s.toml: line 1: setting `gyro_noise_density`: expected a finite number, found [0.001, nan, 0.001]"),
            ("[rest_bias]\nfilter_time = 1.0\n[mag_gate]\nfilter_time = inf\n", "s.toml: line 4: setting `mag_gate.filter_time`: expected a finite number, found inf"),
            // of two, the first in the file (not in alphabetical order) is named
            ("mag_noise_std = nan\naccel_noise_std = inf\n", "s.toml: line 1: setting `mag_noise_std`: expected a finite number, found nan"),
        ] {
            let e = FilterSettings::parse(text, "s.toml").unwrap_err();
            assert_eq!(e.to_string(), message, "{text}");
        }
    }

    #[test]
    fn plain_settings_files_round_trip_including_switched_off_parts() {
        for settings in [Settings::<f64>::default(), Settings::<f64>::paper()] {
            let s = FilterSettings {
                settings,
                zhu: ZhuOptions {
                    forgetting_factor: 0.98,
                    ..Default::default()
                },
            };
            let text = settings_toml(&s);
            assert_eq!(FilterSettings::parse(&text, "p.toml").unwrap(), s, "{text}");
        }
    }

    /// A section whose matrix mirrors the axes is one warning naming the file and the section;
    /// a sensor's matrix is none.
    #[test]
    fn a_mirroring_section_is_a_warning() {
        let mut cal = ImuCalibration::<f64> {
            accel: Some(dlkf::Calibration::offset_only([0.1, 0.0, 0.0])),
            ..Default::default()
        };
        let file = Path::new("calib.toml");
        assert!(calibration_warnings(file, &cal).is_empty());
        cal.mag = Some(dlkf::Calibration {
            matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.02]],
            offset: [0.0; 3],
        });
        assert_eq!(
            calibration_warnings(file, &cal),
            ["calib.toml: [mag]: determinant -1.0200: this matrix mirrors the axes; if it is not a deliberate axis correction the columns are wrong"]
        );
    }

    #[test]
    fn calibration_sets_the_gate_reference() {
        let mut s = Settings::<f64>::default();
        let cal = ImuCalibration::<f64> {
            field_norm: Some(48.0),
            dip: Some(1.1),
            ..Default::default()
        };
        apply_field_reference(&mut s, &cal);
        assert_eq!(
            s.mag_gate.unwrap().reference,
            FieldReference::Known {
                norm: 48.0,
                dip: Some(1.1)
            }
        );
    }

    #[test]
    fn calibration_file_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        let cal = ImuCalibration::<f64> {
            gyro: Some(dlkf::Calibration::offset_only([0.01, -0.02, 0.0])),
            field_norm: Some(48.0),
            dip: Some(1.1),
            ..Default::default()
        };
        std::fs::write(&p, toml::to_string(&cal).unwrap()).unwrap();
        assert_eq!(load_calibration(&p).unwrap(), cal);
        std::fs::write(
            &p,
            "[mag]\nmatrix = [[0.0,0,0],[0,1,0],[0,0,1]]\noffset = [0.0,0,0]\n",
        )
        .unwrap();
        let e = load_calibration(&p).unwrap_err();
        assert!(
            e.to_string().ends_with(
                "c.toml: line 2: [mag] calibration matrix is singular, expected an invertible one"
            ),
            "{e}"
        );
        for (text, expected) in [
            ("[gryo]\noffset = [0.5, 0, 0]\n", "unknown field `gryo`"),
            (
                "[gyro]\nmatrix = [[1.0,0,0],[0,1,0],[0,0,1]]\nofset = [0.5, 0, 0]\n",
                "unknown field `ofset`",
            ),
            (
                "field_norm = -50.0\n",
                "c.toml: line 1: calibration field_norm must be > 0",
            ),
            (
                "field_norm = 50.0\ndip = 7\n",
                "c.toml: line 2: calibration dip must lie within ±π/2 rad",
            ),
            // a non-finite entry is named (TOML has `nan` and `inf`)
            (
                "[accel]\nmatrix = [[1.0,0,0],[0,1,inf],[0,0,1]]\noffset = [0.0,0,0]\n",
                "c.toml: line 2: [accel] calibration matrix[1][2] is not finite, expected a number",
            ),
            (
                "[gyro]\nmatrix = [[1.0,0,0],[0,1,0],[0,0,1]]\noffset = [0.0,nan,0]\n",
                "line 3: [gyro] calibration offset[1] is not finite",
            ),
            ("field_norm = inf\n", "calibration field_norm is not finite"),
            // the error's line: the misspelt key, the short array
            (
                "[gyro]\nmatrix = [[1.0,0,0],[0,1,0],[0,0,1]]\nofset = [0.5, 0, 0]\n",
                "line 3: ",
            ),
            ("[gyro]\noffset = [0.5, 0]\n", "line 2: "),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = load_calibration(&p).unwrap_err().to_string();
            assert!(e.contains(expected) && !e.contains('\n'), "{text}: {e}");
        }
    }
}
