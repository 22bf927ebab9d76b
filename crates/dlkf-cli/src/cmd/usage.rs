//! Errors in the command line itself, which exit with status 2 and point to `--help` like the
//! ones clap finds: a value out of range ([`positive`], [`degrees`]) or options that do not go
//! together ([`usage`]).

/// An invalid command line that clap cannot see (options that contradict each other).
#[derive(Debug)]
pub struct Usage(pub String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Usage {}

/// A [`Usage`] error with `message`.
pub fn usage(message: impl Into<String>) -> anyhow::Error {
    Usage(message.into()).into()
}

/// A [`Usage`] error when an output that must be a file is given as `-` (standard output).
pub fn file_only(flag: &str, path: &std::path::Path) -> anyhow::Result<()> {
    if path.as_os_str() == "-" {
        return Err(usage(format!(
            "{flag} -: standard output is not offered for this output, expected a file name"
        )));
    }
    Ok(())
}

/// clap value parser: a positive finite number.
pub fn positive(text: &str) -> Result<f64, String> {
    number(
        text,
        |v| v.is_finite() && v > 0.0,
        "a positive finite number",
    )
}

/// clap value parser: a gravity magnitude, m/s², within the 1e-6 … 1e6 that the accelerometer
/// calibration accepts.
pub fn gravity(text: &str) -> Result<f64, String> {
    number(
        text,
        |v| (1e-6..=1e6).contains(&v),
        "a gravity in m/s² within 1e-6 … 1e6",
    )
}

/// clap value parser: an angle in degrees within ±180.
pub fn degrees(text: &str) -> Result<f64, String> {
    number(
        text,
        |v| v.abs() <= 180.0,
        "an angle in degrees within ±180",
    )
}

/// `text` as a number for which `accepted` holds, or an error saying what was `expected`.
fn number(text: &str, accepted: impl Fn(f64) -> bool, expected: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if accepted(v) => Ok(v),
        _ => Err(format!("expected {expected}, found `{text}`")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_accept_their_range_only() {
        assert_eq!(positive("2.5"), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "x", "1e400"] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(gravity("9.81"), Ok(9.81));
        for bad in ["0", "1e7", "nan"] {
            assert!(gravity(bad).is_err(), "{bad}");
        }
        assert_eq!(degrees("-12.5"), Ok(-12.5));
        for bad in ["181", "nan", "-inf", "1e308", "east"] {
            assert!(degrees(bad).is_err(), "{bad}");
        }
    }
}
