//! Input errors: every one names the file, and where it applies the line, the column and what
//! was expected, so the command line can print it as a single clear line.

use crate::Shortest;
use std::fmt;
use std::io;

/// An input file could not be read or does not have the expected content.
///
/// Displayed as `FILE: line N: column `NAME`: message`, omitting the parts that do not apply.
#[derive(Debug)]
pub struct InputError {
    /// The file name as given by the user (`<stdin>` for standard input).
    pub file: String,
    /// The 1-based line number, when the problem is on a line.
    pub line: Option<u64>,
    /// The column (its name in the file's header), when the problem is in a column.
    pub column: Option<String>,
    /// What went wrong.
    pub kind: InputErrorKind,
}

/// What went wrong while reading an input file.
#[derive(Debug)]
#[non_exhaustive]
pub enum InputErrorKind {
    /// The file could not be opened.
    Open(io::Error),
    /// Reading failed (including corrupt or truncated gzip data).
    Read(io::Error),
    /// The file has no header line.
    Empty,
    /// The file has a header but no data line.
    NoRows,
    /// The header lacks a required column; carries the logical column name (e.g. `gx`) when the
    /// header name was mapped from it.
    MissingColumn {
        /// The logical name, when it differs from the header name searched for.
        logical: Option<String>,
    },
    /// The header names the same column twice.
    DuplicateColumn,
    /// A line (ended by a line end) has fewer fields than the header; the error's column is the
    /// first one missing.
    FieldCount {
        /// Fields in the header.
        expected: usize,
        /// Fields on this line.
        found: usize,
    },
    /// A line has more fields than the header: the extra ones have no column (the error names
    /// none).
    ExtraFields {
        /// Fields in the header.
        expected: usize,
        /// Fields on this line.
        found: usize,
        /// The header's last column, after which the extra fields come.
        last_column: String,
    },
    /// The last line has no line end and too few fields: the file was cut off.
    Truncated {
        /// Fields in the header.
        expected: usize,
        /// Fields on this line.
        found: usize,
    },
    /// A field is not a number.
    NotNumeric {
        /// The field's text (shortened).
        found: String,
    },
    /// A required field is empty.
    EmptyField,
    /// A field is NaN or infinite (an error only in strict mode; otherwise the row is skipped).
    NonFinite {
        /// The field's text (shortened).
        found: String,
    },
    /// The timestamp equals the previous one.
    DuplicateTimestamp {
        /// The timestamp, s.
        t: f64,
    },
    /// The timestamp is smaller than the previous one.
    NonMonotonicTimestamp {
        /// The previous row's timestamp, s.
        previous: f64,
        /// This row's timestamp, s.
        t: f64,
    },
    /// Some but not all of the three magnetometer fields are empty.
    PartialMagnetometer,
    /// Some but not all of the three accelerometer fields are empty.
    PartialAccelerometer,
    /// The text is not valid UTF-8 (in the header).
    NotText,
    /// A finite number of a magnitude the computation cannot take (its powers would overflow or
    /// underflow): neither zero nor within `[smallest, largest]`.
    OutOfRange {
        /// The field as written (shortened).
        found: String,
        /// The smallest magnitude accepted besides zero.
        smallest: f64,
        /// The largest magnitude accepted.
        largest: f64,
    },
    /// A finite number that is infinite once converted to SI units (e.g. `2e307` g).
    ConversionOverflow {
        /// The field as written (shortened).
        found: String,
    },
    /// The header contains a carriage return: lines end with `\r` alone (classic Mac OS).
    CarriageReturnLines,
    /// The header names more columns than [`crate::table::MAX_COLUMNS`].
    TooManyColumns {
        /// The most columns a header may name.
        max: usize,
    },
    /// A quote opened in the header is not closed.
    UnterminatedQuote,
    /// Some but not all of the four quaternion fields are empty.
    PartialQuaternion,
    /// The four quaternion fields are all zero.
    ZeroQuaternion,
    /// A line longer than [`crate::table::MAX_LINE_BYTES`] (not a CSV log, e.g. `/dev/zero`).
    LineTooLong,
    /// Corrupt gzip data that first decoded to text with an error, found when the rest of the
    /// file was read ([`crate::CsvReader::diagnose`]).
    CorruptGzip {
        /// The decoder's error.
        error: io::Error,
        /// The error the decoded text showed first (its column and what was expected).
        symptom: String,
    },
    /// Corrupt gzip data found at the end of the data by a reader that skipped bad rows
    /// ([`crate::ImuReaderOptions::skip_bad_rows`]): the rows it skipped may be the
    /// corruption's garbage, or bad rows of their own.
    CorruptGzipAfterSkipping {
        /// The decoder's error.
        error: io::Error,
        /// How many rows were skipped before it.
        skipped: u64,
        /// The first skipped row's line, and its error (its column and what was expected).
        first: (Option<u64>, String),
    },
}

impl InputError {
    /// This error, found in decoded gzip text, as a symptom of the corruption `error` the
    /// decoder reported later: same file and line, no column.
    pub(crate) fn caused_by_gzip_corruption(self, error: io::Error) -> Self {
        let symptom = self.what();
        Self {
            column: None,
            kind: InputErrorKind::CorruptGzip { error, symptom },
            ..self
        }
    }

    /// Whether this is corrupt gzip data the decoder reported.
    pub(crate) fn is_gzip_corruption(&self) -> bool {
        matches!(&self.kind, InputErrorKind::Read(e) if is_gzip_error(e))
    }

    /// This error, corrupt gzip data found at the end of the data ([`Self::is_gzip_corruption`];
    /// any other is returned as it is), after `skipped` rows were skipped as unreadable, the
    /// first with the error `first`.
    pub(crate) fn after_skipping(self, skipped: u64, first: &Self) -> Self {
        let InputErrorKind::Read(error) = self.kind else {
            return self;
        };
        Self {
            column: None,
            kind: InputErrorKind::CorruptGzipAfterSkipping {
                error,
                skipped,
                first: (first.line, first.what()),
            },
            ..self
        }
    }

    /// The error without its file and line: the column, if any, and what was expected.
    fn what(&self) -> String {
        match &self.column {
            Some(c) => format!("column `{}`: {}", printable_name(c), self.kind),
            None => self.kind.to_string(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ": line {l}")?;
        }
        write!(f, ": {}", self.what())
    }
}

impl fmt::Display for InputErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use InputErrorKind::*;
        match self {
            Open(e) => write!(f, "cannot open: {e}"),
            Read(e) if is_gzip_error(e) => {
                write!(
                    f,
                    "corrupt or truncated gzip data, expected a valid .gz stream ({e})"
                )
            }
            Read(e) => write!(f, "cannot read: {e}"),
            CorruptGzip { error, symptom } => write!(
                f,
                "corrupt or truncated gzip data, expected a valid .gz stream ({error}), which first \
                 showed here as: {symptom}"
            ),
            CorruptGzipAfterSkipping {
                error,
                skipped,
                first: (line, what),
            } => {
                write!(
                    f,
                    "corrupt or truncated gzip data, expected a valid .gz stream ({error}), found at the end of the data; {skipped} row(s) before it were skipped as unreadable (some may be its garbage), the first"
                )?;
                if let Some(l) = line {
                    write!(f, " at line {l}")?;
                }
                write!(f, ": {what}")
            }
            Empty => write!(f, "empty file, expected a header line of column names"),
            NoRows => write!(
                f,
                "no data lines, expected at least one line after the header"
            ),
            MissingColumn { logical: None } => write!(f, "missing, expected it in the header"),
            MissingColumn { logical: Some(l) } => {
                write!(f, "missing, expected it in the header (mapped from `{l}`)")
            }
            DuplicateColumn => write!(f, "appears twice in the header, expected unique names"),
            FieldCount { expected, found } => {
                write!(
                    f,
                    "expected {expected} fields as in the header, found {found}"
                )
            }
            ExtraFields {
                expected,
                found,
                last_column,
            } => write!(
                f,
                "expected {expected} fields as in the header (the last `{}`), found {found}: \
                 {} without a column",
                printable_name(last_column),
                found.saturating_sub(*expected)
            ),
            Truncated { expected, found } => write!(
                f,
                "file ends in the middle of a line, expected {expected} fields, found {found}"
            ),
            NotNumeric { found } => write!(f, "expected a number, found `{found}`"),
            EmptyField => write!(f, "expected a number, found an empty field"),
            NonFinite { found } => write!(f, "expected a finite number, found `{found}`"),
            OutOfRange {
                found,
                smallest,
                largest,
            } => write!(
                f,
                "expected zero or a magnitude between {} and {}, found `{found}`",
                Shortest(*smallest),
                Shortest(*largest)
            ),
            ConversionOverflow { found } => write!(
                f,
                "expected a number that stays finite in rad/s or m/s², found `{found}`"
            ),
            DuplicateTimestamp { t } => write!(
                f,
                "duplicate timestamp {} s, expected a value greater than the previous line's",
                Shortest(*t)
            ),
            NonMonotonicTimestamp { previous, t } => write!(
                f,
                "timestamp {} s goes backwards, expected a value greater than {} s",
                Shortest(*t),
                Shortest(*previous)
            ),
            PartialMagnetometer => write!(
                f,
                "empty, expected all three magnetometer fields or none (no sample) to be empty"
            ),
            PartialAccelerometer => write!(
                f,
                "empty, expected all three accelerometer fields or none (no sample) to be empty"
            ),
            NotText => write!(f, "expected UTF-8 text"),
            PartialQuaternion => write!(
                f,
                "empty, expected all four of qw,qx,qy,qz or none (no estimate at this row)"
            ),
            ZeroQuaternion => write!(f, "quaternion is zero, expected a unit quaternion"),
            TooManyColumns { max } => {
                write!(f, "expected a header of at most {max} columns, found more")
            }
            UnterminatedQuote => write!(
                f,
                "a quote in the header is not closed, expected each quoted name to end with `\"`"
            ),
            CarriageReturnLines => write!(
                f,
                "lines end with a carriage return alone, expected `\\n` or `\\r\\n` line ends"
            ),
            LineTooLong => write!(
                f,
                "line longer than {} MiB, expected the lines of a CSV log",
                crate::table::MAX_LINE_BYTES >> 20
            ),
        }
    }
}

/// The I/O cause, if any, is part of the message rather than a `source()`, so that printing the
/// error chain gives one line without repetition.
impl std::error::Error for InputError {}

/// Whether an I/O error came from the gzip decoder (flate2 reports corrupt data as
/// `InvalidInput`/`InvalidData`, truncated streams as `UnexpectedEof`).
fn is_gzip_error(e: &io::Error) -> bool {
    e.get_ref().is_some_and(|inner| inner.is::<GzipMarker>())
}

/// Wraps a decoder error so that it is reported as gzip corruption.
#[derive(Debug)]
pub(crate) struct GzipMarker(pub(crate) io::Error);

impl fmt::Display for GzipMarker {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for GzipMarker {}

/// A field as quoted in an error message: at most 40 characters, control characters escaped.
pub fn shorten(field: &[u8]) -> String {
    let s = String::from_utf8_lossy(field);
    let long = s.chars().count() > 40;
    let mut out: String = s
        .chars()
        .take(if long { 37 } else { 40 })
        .flat_map(printable)
        .collect();
    if long {
        out.push_str("...");
    }
    out
}

/// `c`, or its escape (`\r`, `\u{1b}`) when it is a control character, so that a message
/// quoting user data cannot move the cursor or colour the terminal.
fn printable_name(name: &str) -> String {
    name.chars().flat_map(printable).collect()
}

fn printable(c: char) -> impl Iterator<Item = char> {
    let escaped = c.is_control().then(|| c.escape_default());
    let plain = (!c.is_control()).then_some(c);
    escaped.into_iter().flatten().chain(plain)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_line_column_and_expectation() {
        let e = InputError {
            file: "a.csv".into(),
            line: Some(7),
            column: Some("gx".into()),
            kind: InputErrorKind::NotNumeric {
                found: "abc".into(),
            },
        };
        assert_eq!(
            e.to_string(),
            "a.csv: line 7: column `gx`: expected a number, found `abc`"
        );
        let e = InputError {
            file: "b.csv".into(),
            line: None,
            column: None,
            kind: InputErrorKind::Empty,
        };
        assert_eq!(
            e.to_string(),
            "b.csv: empty file, expected a header line of column names"
        );
    }

    #[test]
    fn long_fields_are_shortened() {
        let s = shorten(&[b'x'; 100]);
        assert_eq!(s.chars().count(), 40);
        assert!(s.ends_with("..."));
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(shorten(b"0.13\r8"), "0.13\\r8");
        assert_eq!(shorten(b"\x1b[31mRED"), "\\u{1b}[31mRED");
        assert_eq!(shorten("12 µT".as_bytes()), "12 µT");
        let e = InputError {
            file: "x.csv".into(),
            line: Some(2),
            column: Some("g\x1bx".into()),
            kind: InputErrorKind::EmptyField,
        };
        assert!(
            e.to_string()
                .starts_with("x.csv: line 2: column `g\\u{1b}x`"),
            "{e}"
        );
    }
}
