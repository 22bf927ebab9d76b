//! A streaming reader for numeric CSV tables: one header line of column names, then one record
//! per line, fields separated by commas.
//!
//! The reader keeps one reusable line buffer, so memory does not grow with the file. Gzip input
//! (recognised by its magic bytes, whatever the file name) is decompressed on the fly; the path
//! `-` reads standard input, line by line as it arrives. Fields are trimmed of surrounding spaces;
//! quoted fields are not supported in data lines; header names may be quoted (RFC 4180: a name
//! starting with a quote may hold commas, and `""` in it stands for a quote). Empty lines are
//! skipped; `\r\n` line ends are accepted.

use crate::error::{shorten, GzipMarker, InputError, InputErrorKind};
use flate2::bufread::MultiGzDecoder;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;

/// The name used in messages for standard input.
pub const STDIN_NAME: &str = "<stdin>";

/// Buffer size of the underlying reader, bytes.
const BUFFER_BYTES: usize = 1 << 16;

/// The longest line accepted, bytes (64 MiB: far beyond any log line, small enough to hold).
pub const MAX_LINE_BYTES: u64 = 64 << 20;

/// The most columns a header may name (a header with more is an error, so that the per-line
/// field index stays small whatever the input).
pub const MAX_COLUMNS: usize = 10_000;

/// A streaming CSV table reader (see the module documentation for the accepted format).
pub struct CsvReader {
    file: String,
    input: Box<dyn BufRead + Send>,
    buf: Vec<u8>,
    fields: Vec<(usize, usize)>,
    header: Vec<String>,
    /// The header came from [`Header::Given`], not from line 1.
    header_given: bool,
    /// The last line read was too long, and its rest is still to be passed over.
    in_long_line: bool,
    line: u64,
    rows: u64,
    /// The input is gzip from a regular file, whose end can be read (see
    /// [`CsvReader::diagnose`]).
    gzip_file: bool,
}

/// Where a table's column names come from.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Header {
    /// The first line (the default).
    #[default]
    FirstLine,
    /// These names: the input has no header line, its first line is data (a stream joined
    /// after its header went by).
    Given(Vec<String>),
}

impl std::str::FromStr for Header {
    type Err = String;
    /// Names as a header line gives them (`t,gx,gy,gz,ax,ay,az`: separated by commas, trimmed,
    /// quoted if they hold a comma).
    fn from_str(s: &str) -> Result<Self, String> {
        let names = header_names(s).map_err(|kind| format!("{kind}"))?;
        if names.iter().any(String::is_empty) {
            return Err(format!(
                "`{s}`: expected column names separated by commas, found an empty name"
            ));
        }
        Ok(Self::Given(names))
    }
}

impl CsvReader {
    /// Opens a file (gzip or plain), or standard input for `-`, and reads the header.
    pub fn open(path: &Path) -> Result<Self, InputError> {
        Self::open_with(path, Header::FirstLine)
    }

    /// [`Self::open`] with the column names from `header`.
    pub fn open_with(path: &Path, header: Header) -> Result<Self, InputError> {
        if path.as_os_str() == "-" {
            return Self::with_source(STDIN_NAME, io::stdin(), false, header);
        }
        let name = path.display().to_string();
        let file = File::open(path).map_err(|e| InputError {
            file: name.clone(),
            line: None,
            column: None,
            kind: InputErrorKind::Open(e),
        })?;
        Self::from_file(&name, file, |f| f, header)
    }

    /// Reads from any byte source (gzip recognised by its magic bytes); `name` is used in messages.
    /// Errors are not traced back to gzip corruption ([`Self::diagnose`]): the source may be a
    /// stream without an end.
    pub fn from_reader(name: &str, input: impl Read + Send + 'static) -> Result<Self, InputError> {
        Self::with_source(name, input, false, Header::FirstLine)
    }

    /// Reads the opened `file` through `wrap` (a progress-bar reader, say; `|f| f` for none),
    /// with the column names from `header`: as [`Self::from_reader`], and, when `file` is a
    /// regular file, with errors in gzip input traced back to corruption ([`Self::diagnose`]).
    pub fn from_file<R: Read + Send + 'static>(
        name: &str,
        file: File,
        wrap: impl FnOnce(File) -> R,
        header: Header,
    ) -> Result<Self, InputError> {
        let regular = file.metadata().is_ok_and(|m| m.is_file());
        Self::with_source(name, wrap(file), regular, header)
    }

    fn with_source(
        name: &str,
        input: impl Read + Send + 'static,
        regular_file: bool,
        header: Header,
    ) -> Result<Self, InputError> {
        let mut raw = BufReader::with_capacity(BUFFER_BYTES, input);
        let gzip = match raw.fill_buf() {
            Ok(b) => b.starts_with(&[0x1f, 0x8b]),
            Err(e) => return Err(read_error(name, 1, e)),
        };
        let input: Box<dyn BufRead + Send> = if gzip {
            Box::new(BufReader::with_capacity(
                BUFFER_BYTES,
                GzipReader(MultiGzDecoder::new(raw)),
            ))
        } else {
            Box::new(raw)
        };
        let mut r = Self {
            file: name.to_string(),
            input,
            buf: Vec::with_capacity(256),
            fields: Vec::with_capacity(32),
            header: Vec::new(),
            header_given: false,
            in_long_line: false,
            line: 0,
            rows: 0,
            gzip_file: gzip && regular_file,
        };
        match header {
            Header::FirstLine => r.read_header().map_err(|e| r.diagnose(e))?,
            Header::Given(names) => (r.header, r.header_given) = (names, true),
        }
        Ok(r)
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The line number (1-based) of the last line read; 0 before the header.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The column names of the header, trimmed and unquoted.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// The index of column `name`, if the header has it.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The index of column `name`, or an error naming the file and column. `logical` is the
    /// name the caller knows the column by, when a mapping renamed it.
    pub fn require(&self, name: &str, logical: Option<&str>) -> Result<usize, InputError> {
        let logical = logical.filter(|l| *l != name).map(str::to_string);
        let err = |kind| InputError {
            file: self.file.clone(),
            line: (!self.header_given).then_some(1),
            column: Some(name.to_string()),
            kind,
        };
        let mut found = self.header.iter().enumerate().filter(|(_, h)| *h == name);
        match (found.next(), found.next()) {
            (Some((i, _)), None) => Ok(i),
            (Some(_), Some(_)) => Err(err(InputErrorKind::DuplicateColumn)),
            (None, _) => Err(err(InputErrorKind::MissingColumn { logical })),
        }
    }

    /// Calls `f` on every data line in turn, until the end of the input or the first error, which
    /// is returned through [`Self::diagnose`] (and ends the reader's use).
    pub fn for_each_row(
        &mut self,
        mut f: impl FnMut(&Row<'_>) -> Result<(), InputError>,
    ) -> Result<(), InputError> {
        loop {
            let result = match self.next_row() {
                Ok(Some(row)) => f(&row),
                Ok(None) => return Ok(()),
                Err(e) => Err(e),
            };
            if let Err(e) = result {
                return Err(self.diagnose(e));
            }
        }
    }

    /// `e`, an error found in this input, or the gzip corruption behind it. Gzip verifies its
    /// data only at the end of each member (checksum and length), so corrupt compressed data can
    /// decode to text that fails to parse before the decoder notices anything. For gzip input
    /// from a regular file ([`Self::open`], [`Self::from_file`]) this reads the rest of
    /// the input and, when the decoder then reports corruption, returns
    /// [`InputErrorKind::CorruptGzip`] at `e`'s line, with `e` as its symptom. Other input (a
    /// pipe, standard input) is not read further: a live writer could keep it open.
    ///
    /// An error is final: the reader may have read to the end of its input, so it is not to be
    /// used after one.
    pub fn diagnose(&mut self, e: InputError) -> InputError {
        if !self.gzip_file || matches!(e.kind, InputErrorKind::Read(_)) {
            return e;
        }
        match io::copy(&mut self.input, &mut io::sink()) {
            Err(corrupt) => e.caused_by_gzip_corruption(corrupt),
            Ok(_) => e,
        }
    }

    /// The next data line, or `None` at the end of the input. A file without any data line is
    /// an error ([`InputErrorKind::NoRows`]). Errors are not diagnosed (see
    /// [`Self::for_each_row`] and [`Self::diagnose`]).
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, InputError> {
        let terminated = loop {
            match self.read_line()? {
                None if self.rows == 0 => return Err(self.error(None, InputErrorKind::NoRows)),
                None => return Ok(None),
                // blank lines, also with only spaces or tabs, are skipped
                Some(_) if self.buf.iter().all(u8::is_ascii_whitespace) => continue,
                Some(t) => break t,
            }
        };
        self.rows += 1;
        if self.header_given && self.rows == 1 {
            self.check_first_line()?;
        }
        let expected = self.header.len();
        let found = split_fields(&self.buf, &mut self.fields, expected + 1);
        if found > expected {
            let last_column = self.header[expected - 1].clone();
            let kind = InputErrorKind::ExtraFields {
                expected,
                found,
                last_column,
            };
            return Err(self.error(None, kind));
        }
        if found < expected {
            let (col, kind) = if terminated {
                (found, InputErrorKind::FieldCount { expected, found })
            } else {
                (found - 1, InputErrorKind::Truncated { expected, found })
            };
            return Err(self.error(Some(col), kind));
        }
        Ok(Some(Row {
            file: &self.file,
            line: self.line,
            buf: &self.buf,
            fields: &self.fields,
            header: &self.header,
        }))
    }

    /// The checks a header line gets, on the first line when the header was given
    /// ([`Header::Given`]): a byte-order mark is dropped, and lines ended by a lone `\r` are an
    /// error (they would read as one line of many fields; a bad row to a reader that skips
    /// them).
    fn check_first_line(&mut self) -> Result<(), InputError> {
        if let Some(rest) = self.buf.strip_prefix("\u{feff}".as_bytes()) {
            self.buf = rest.to_vec();
        }
        // two records or more on one line, between lone carriage returns (not one `\r` of
        // garbage, nor the `\r` of a `\n\r` line end that joining the stream cut)
        let records = self
            .buf
            .split(|&b| b == b'\r')
            .filter(|r| r.contains(&b','))
            .count();
        if records > 1 {
            return Err(self.error(None, InputErrorKind::CarriageReturnLines));
        }
        Ok(())
    }

    /// An error at the current line, in column `col` if given.
    fn error(&self, col: Option<usize>, kind: InputErrorKind) -> InputError {
        InputError {
            file: self.file.clone(),
            line: (self.line > 0).then_some(self.line),
            column: col.map(|c| self.header[c].clone()),
            kind,
        }
    }

    /// Reads one line into the buffer without its line end. Returns `None` at the end of the
    /// input, otherwise whether the line was terminated by `\n`. A line longer than
    /// [`MAX_LINE_BYTES`] is an error (memory stays bounded whatever the input).
    fn read_line(&mut self) -> Result<Option<bool>, InputError> {
        self.buf.clear();
        if self.in_long_line {
            self.pass_rest_of_long_line()?;
        }
        let n = (&mut self.input)
            .take(MAX_LINE_BYTES + 1)
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| read_error(&self.file, self.line + 1, e))?;
        if n == 0 {
            return Ok(None);
        }
        self.line += 1;
        let terminated = self.buf.last() == Some(&b'\n');
        if !terminated && n as u64 > MAX_LINE_BYTES {
            self.in_long_line = true;
            return Err(self.error(None, InputErrorKind::LineTooLong));
        }
        if terminated {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(Some(terminated))
    }

    /// Reads past the rest of a line found too long, so that a reader that goes on (skipping
    /// bad rows) starts at the next line and counts lines right: up to [`MAX_LINE_BYTES`] more
    /// of it at a time, each another [`InputErrorKind::LineTooLong`] of the same line (an
    /// endless line, `/dev/zero`, never ends).
    fn pass_rest_of_long_line(&mut self) -> Result<(), InputError> {
        let mut passed = 0;
        while passed <= MAX_LINE_BYTES {
            let (newline, len) = {
                let buf =
                    (self.input.fill_buf()).map_err(|e| read_error(&self.file, self.line, e))?;
                (buf.iter().position(|&b| b == b'\n'), buf.len())
            };
            if len == 0 {
                break; // the end of the input
            }
            if let Some(i) = newline {
                self.input.consume(i + 1);
                break;
            }
            self.input.consume(len);
            passed += len as u64;
        }
        self.in_long_line = passed > MAX_LINE_BYTES;
        if self.in_long_line {
            return Err(self.error(None, InputErrorKind::LineTooLong));
        }
        Ok(())
    }

    fn read_header(&mut self) -> Result<(), InputError> {
        if self.read_line()?.is_none() {
            return Err(self.error(None, InputErrorKind::Empty));
        }
        let text = std::str::from_utf8(&self.buf)
            .map_err(|_| self.error(None, InputErrorKind::NotText))?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(self.error(None, InputErrorKind::Empty));
        }
        if text.contains('\r') {
            return Err(self.error(None, InputErrorKind::CarriageReturnLines));
        }
        self.header = header_names(text).map_err(|kind| self.error(None, kind))?;
        Ok(())
    }
}

/// The column names of a header line, split at commas (RFC 4180, leniently): each name is
/// trimmed of spaces; a name that then starts with `"` is quoted up to its closing `"`, may hold
/// commas, and reads `""` as one `"` (`"a, b"` is the name `a, b`); the text after the closing
/// quote up to the comma is appended and the name trimmed again (`" q " x` is `q  x`). Anywhere
/// else a quote is an ordinary character (`dia (")` stays `dia (")`). An error when a quote is
/// not closed or there are more than [`MAX_COLUMNS`] names.
pub(crate) fn header_names(text: &str) -> Result<Vec<String>, InputErrorKind> {
    let mut names = Vec::new();
    let mut rest = Some(text);
    while let Some(text) = rest {
        if names.len() == MAX_COLUMNS {
            return Err(InputErrorKind::TooManyColumns { max: MAX_COLUMNS });
        }
        let (name, after) = header_name(text).ok_or(InputErrorKind::UnterminatedQuote)?;
        names.push(name);
        rest = after;
    }
    Ok(names)
}

/// The first name of a header line (see [`header_names`]) and the text after its comma, if any.
fn header_name(text: &str) -> Option<(String, Option<&str>)> {
    let Some(quoted) = text.trim_start().strip_prefix('"') else {
        let (name, after) = up_to_comma(text);
        return Some((name.trim().to_string(), after));
    };
    let mut name = String::new();
    let mut chars = quoted.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' if chars.next_if(|&(_, c)| c == '"').is_some() => name.push('"'),
            '"' => {
                let (tail, after) = up_to_comma(&quoted[i + 1..]);
                name.push_str(tail);
                return Some((name.trim().to_string(), after));
            }
            c => name.push(c),
        }
    }
    None
}

/// `text` up to its first comma, and what follows the comma if there is one.
fn up_to_comma(text: &str) -> (&str, Option<&str>) {
    match text.split_once(',') {
        Some((field, after)) => (field, Some(after)),
        None => (text, None),
    }
}

fn read_error(file: &str, line: u64, e: io::Error) -> InputError {
    InputError {
        file: file.to_string(),
        line: Some(line),
        column: None,
        kind: InputErrorKind::Read(e),
    }
}

/// Records the `(start, end)` byte range of the comma-separated fields of `line`, at most
/// `limit` of them, and returns how many fields the line has.
fn split_fields(line: &[u8], fields: &mut Vec<(usize, usize)>, limit: usize) -> usize {
    fields.clear();
    let mut start = 0;
    let mut commas = memchr::memchr_iter(b',', line);
    for i in commas.by_ref() {
        fields.push((start, i));
        start = i + 1;
        if fields.len() == limit {
            // the rest is only counted: an error line of many fields takes no memory
            return limit + commas.count() + 1;
        }
    }
    fields.push((start, line.len()));
    fields.len()
}

/// Marks every decoder error as gzip corruption (see [`InputErrorKind::Read`]).
struct GzipReader<R>(MultiGzDecoder<R>);

impl<R: BufRead> Read for GzipReader<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0
            .read(buf)
            .map_err(|e| io::Error::new(e.kind(), GzipMarker(e)))
    }
}

/// One data line of a [`CsvReader`], borrowed until the next call to
/// [`CsvReader::next_row`].
pub struct Row<'a> {
    file: &'a str,
    line: u64,
    buf: &'a [u8],
    fields: &'a [(usize, usize)],
    header: &'a [String],
}

impl Row<'_> {
    /// The 1-based line number in the file.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The text of field `i`, trimmed of spaces.
    pub fn text(&self, i: usize) -> &[u8] {
        let (a, b) = self.fields[i];
        self.buf[a..b].trim_ascii()
    }

    /// Whether field `i` is empty.
    pub fn is_empty(&self, i: usize) -> bool {
        self.text(i).is_empty()
    }

    /// Field `i` as a number: `None` if empty, NaN or ±infinity as written (`nan`, `inf`).
    pub fn number(&self, i: usize) -> Result<Option<f64>, InputError> {
        let s = self.text(i);
        if s.is_empty() {
            return Ok(None);
        }
        fast_float2::parse::<f64, _>(s)
            .map(Some)
            .map_err(|_| self.error(i, InputErrorKind::NotNumeric { found: shorten(s) }))
    }

    /// Field `i` as a number; empty is an error.
    pub fn required(&self, i: usize) -> Result<f64, InputError> {
        self.number(i)?
            .ok_or_else(|| self.error(i, InputErrorKind::EmptyField))
    }

    /// An error unless the timestamp `t` read from column `col` is later than `previous` (the
    /// previous row's): a duplicate or a step backwards names both.
    pub fn check_later(&self, col: usize, previous: f64, t: f64) -> Result<(), InputError> {
        if t > previous {
            Ok(())
        } else if t == previous {
            Err(self.error(col, InputErrorKind::DuplicateTimestamp { t }))
        } else {
            Err(self.error(col, InputErrorKind::NonMonotonicTimestamp { previous, t }))
        }
    }

    /// An error at this line in column `i`.
    pub fn error(&self, i: usize, kind: InputErrorKind) -> InputError {
        InputError {
            file: self.file.to_string(),
            line: Some(self.line),
            column: Some(self.header[i].clone()),
            kind,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn reader(text: &'static [u8]) -> Result<CsvReader, InputError> {
        CsvReader::from_reader("x.csv", text)
    }

    fn gzip(text: &[u8]) -> Vec<u8> {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(text).unwrap();
        e.finish().unwrap()
    }

    fn all_rows(r: &mut CsvReader, col: usize) -> Result<Vec<Option<f64>>, InputError> {
        let mut out = Vec::new();
        while let Some(row) = r.next_row()? {
            out.push(row.number(col)?);
        }
        Ok(out)
    }

    #[test]
    fn reads_header_fields_and_numbers() {
        let mut r = reader(b"\xef\xbb\xbf\"t\", a ,b\r\n0, 1.5 ,\n\n1,-2e3,nan\n2,inf,3").unwrap();
        assert_eq!(r.header(), ["t", "a", "b"]);
        assert_eq!(r.column("a"), Some(1));
        let row = r.next_row().unwrap().unwrap();
        assert_eq!(row.line(), 2);
        assert_eq!(row.number(1).unwrap(), Some(1.5));
        assert_eq!(row.number(2).unwrap(), None);
        let row = r.next_row().unwrap().unwrap();
        assert_eq!(row.line(), 4, "blank line 3 is skipped but counted");
        assert_eq!(row.number(1).unwrap(), Some(-2000.0));
        assert!(row.number(2).unwrap().unwrap().is_nan());
        let row = r.next_row().unwrap().unwrap();
        assert_eq!(row.number(1).unwrap(), Some(f64::INFINITY));
        assert_eq!(
            row.number(2).unwrap(),
            Some(3.0),
            "last line without newline is fine"
        );
        assert!(r.next_row().unwrap().is_none());
    }

    #[test]
    fn quoted_header_names_may_hold_commas_and_quotes() {
        let r = reader(b" \"time, s\" ,gx,\"say \"\"hi\"\"\",\"\"\nA,1,2\n").unwrap();
        assert_eq!(r.header(), ["time, s", "gx", "say \"hi\"", ""]);
        let r = reader(b"t,dia (\"),a\"b\"c, \"q\" x,\" r \" y\n0,1,2,3,4\n").unwrap();
        assert_eq!(
            r.header(),
            ["t", "dia (\")", "a\"b\"c", "q x", "r  y"],
            "a quote opens quoting only at the start of a name"
        );
        let e = reader(b"t,\"gx,gy\n0,1,2\n").err().unwrap().to_string();
        assert_eq!(
            e,
            "x.csv: line 1: a quote in the header is not closed, expected each quoted name \
             to end with `\"`"
        );
    }

    #[test]
    fn gzip_is_detected_by_content() {
        let data = gzip(b"t,a\n0,1\n1,2\n");
        let mut r = CsvReader::from_reader("x.csv.gz", std::io::Cursor::new(data)).unwrap();
        assert_eq!(all_rows(&mut r, 1).unwrap(), vec![Some(1.0), Some(2.0)]);
    }

    fn gzip_error(data: Vec<u8>) -> String {
        CsvReader::from_reader("x.csv.gz", std::io::Cursor::new(data))
            .and_then(|mut r| all_rows(&mut r, 1).map(|_| ()))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn corrupt_gzip_is_reported_as_such() {
        let good = gzip(b"t,a\n0,1\n1,2\n3,4\n");
        let n = good.len();
        let mut bad_crc = good.clone();
        bad_crc[n - 6] ^= 0xff;
        let cases = [
            ("truncated", good[..n / 2].to_vec()),
            ("bad header", vec![0x1f, 0x8b, 0x00, 0x42, 0x42, 0x42]),
            ("bad checksum", bad_crc),
        ];
        for (what, data) in cases {
            let e = gzip_error(data);
            assert!(e.contains("corrupt or truncated gzip"), "{what}: {e}");
            assert!(e.starts_with("x.csv.gz: line "), "{what}: {e}");
        }
    }

    #[test]
    fn text_errors_from_corrupt_gzip_data_are_reported_as_gzip_corruption() {
        // stored (uncompressed) blocks: a flipped byte changes the text, and only the checksum
        // at the end shows it
        let text = b"t,a\n0,1\n1,2\n2,3\n3,4\n";
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::none());
        e.write_all(text).unwrap();
        let good = e.finish().unwrap();
        let at = good.windows(4).position(|w| w == b"1,2\n").unwrap();
        let read = |data: Vec<u8>, regular_file: bool| {
            let data = std::io::Cursor::new(data);
            let mut r =
                CsvReader::with_source("x.csv.gz", data, regular_file, Header::FirstLine).unwrap();
            let mut values = Vec::new();
            r.for_each_row(|row| {
                values.push(row.required(1)?);
                Ok(())
            })
            .map(|()| values)
        };
        assert_eq!(read(good.clone(), true).unwrap(), [1.0, 2.0, 3.0, 4.0]);
        let mut bad = good.clone();
        bad[at + 2] = b'x'; // line 3 now reads `1,x`
        let e = read(bad.clone(), true).unwrap_err().to_string();
        assert!(
            e.starts_with("x.csv.gz: line 3: corrupt or truncated gzip data")
                && e.ends_with(
                    "which first showed here as: column `a`: expected a number, found `x`"
                ),
            "{e}"
        );
        // from a stream the text error stands (the rest is not read)
        let e = read(bad, false).unwrap_err().to_string();
        assert_eq!(
            e,
            "x.csv.gz: line 3: column `a`: expected a number, found `x`"
        );
        // a text error in intact gzip data is reported as it is
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::none());
        e.write_all(b"t,a\n0,1\n1,x\n2,3\n").unwrap();
        let e = read(e.finish().unwrap(), true).unwrap_err().to_string();
        assert_eq!(
            e,
            "x.csv.gz: line 3: column `a`: expected a number, found `x`"
        );
    }

    #[test]
    fn an_endless_line_is_an_error_not_unbounded_memory() {
        // finite, so that a reader without the limit fails this test instead of the machine
        let endless = (&b"t,gx\n"[..]).chain(io::repeat(b'x').take(MAX_LINE_BYTES + 2));
        let mut r = CsvReader::from_reader("zero", endless).unwrap();
        let e = r.next_row().err().unwrap();
        assert_eq!(
            e.to_string(),
            "zero: line 2: line longer than 64 MiB, expected the lines of a CSV log"
        );
        // a reader that goes on (skipping bad rows) starts at the next line, counted right,
        // whether the long line's rest ends within another 64 MiB or takes longer
        for rest in [10, MAX_LINE_BYTES + 10] {
            let long = (&b"t,gx\n"[..])
                .chain(io::repeat(b'x').take(MAX_LINE_BYTES + rest))
                .chain(&b"\n0.5,7\n"[..]);
            let mut r = CsvReader::from_reader("long", long).unwrap();
            let mut errors = 0;
            let row = loop {
                match r.next_row() {
                    Err(e) if e.kind.to_string().starts_with("line longer") => errors += 1,
                    other => break other.unwrap().map(|row| (row.line(), row.required(1))),
                }
            };
            let expected_errors = if rest > MAX_LINE_BYTES { 2 } else { 1 };
            assert_eq!(errors, expected_errors, "rest {rest}");
            let (line, value) = row.unwrap();
            assert_eq!((line, value.unwrap()), (3, 7.0), "rest {rest}");
        }
    }

    #[test]
    fn many_columns_or_fields_are_errors_not_unbounded_memory() {
        let owned = |text: String| CsvReader::from_reader("x.csv", io::Cursor::new(text));
        let header = |n: usize| vec!["c"; n].join(",") + "\n0\n";
        let e = owned(header(MAX_COLUMNS + 1)).err().unwrap();
        assert_eq!(
            e.to_string(),
            "x.csv: line 1: expected a header of at most 10000 columns, found more"
        );
        let widest = owned(header(MAX_COLUMNS)).unwrap();
        assert_eq!(widest.header().len(), MAX_COLUMNS);
        // a data line of a million fields: counted, not indexed
        let line = format!("t,a\n{}\n", ",".repeat(999_999));
        let mut r = owned(line).unwrap();
        let e = r.next_row().err().unwrap();
        assert!(
            matches!(
                e.kind,
                InputErrorKind::ExtraFields {
                    expected: 2,
                    found: 1_000_000,
                    ..
                }
            ),
            "{e}"
        );
        assert!(r.fields.capacity() < 100, "{}", r.fields.capacity());
    }

    #[test]
    fn empty_and_header_only_files_are_errors() {
        let e = reader(b"").err().unwrap();
        assert!(matches!(e.kind, InputErrorKind::Empty));
        let mut r = reader(b"t,a\n").unwrap();
        let e = r.next_row().err().unwrap();
        assert!(matches!(e.kind, InputErrorKind::NoRows), "{e}");
        let e = reader(b"t,a\r0,1\r1,2\r").err().unwrap();
        assert_eq!(
            e.to_string(),
            "x.csv: line 1: lines end with a carriage return alone, expected `\\n` or `\\r\\n` line ends"
        );
    }

    #[test]
    fn lines_of_only_spaces_are_blank_lines() {
        let mut r = reader(b"t,a\n0,1\n  \t \n1,2\n").unwrap();
        assert_eq!(r.next_row().unwrap().unwrap().number(1).unwrap(), Some(1.0));
        let row = r.next_row().unwrap().unwrap();
        assert_eq!((row.line(), row.number(1).unwrap()), (4, Some(2.0)));
    }

    #[test]
    fn field_count_and_truncation_name_line_and_column() {
        let mut r = reader(b"t,a,b\n0,1,2\n1,2\n").unwrap();
        r.next_row().unwrap();
        let e = r.next_row().err().unwrap();
        assert_eq!(
            e.to_string(),
            "x.csv: line 3: column `b`: expected 3 fields as in the header, found 2"
        );
        let mut r = reader(b"t,a,b\n0,1,2\n1,2").unwrap();
        r.next_row().unwrap();
        let e = r.next_row().err().unwrap();
        assert_eq!(
            e.to_string(),
            "x.csv: line 3: column `a`: file ends in the middle of a line, expected 3 fields, found 2"
        );
        for text in [
            &b"t,a,b\n0,1,2\n1,2,3,4,5\n"[..],
            &b"t,a,b\n0,1,2\n1,2,3,4,5"[..],
        ] {
            let mut r = reader(text).unwrap();
            r.next_row().unwrap();
            let e = r.next_row().err().unwrap();
            assert_eq!(
                e.to_string(),
                "x.csv: line 3: expected 3 fields as in the header (the last `b`), found 5: \
                 2 without a column"
            );
        }
    }

    #[test]
    fn non_numeric_and_empty_required_fields() {
        let mut r = reader(b"t,a\n0,abc\n").unwrap();
        let row = r.next_row().unwrap().unwrap();
        assert_eq!(
            row.number(1).unwrap_err().to_string(),
            "x.csv: line 2: column `a`: expected a number, found `abc`"
        );
        let mut r = reader(b"t,a\n0,\n").unwrap();
        let row = r.next_row().unwrap().unwrap();
        assert!(matches!(
            row.required(1).unwrap_err().kind,
            InputErrorKind::EmptyField
        ));
    }

    #[test]
    fn require_reports_missing_and_duplicate_columns() {
        let r = reader(b"t,a,a\n").unwrap();
        assert_eq!(r.require("t", None).unwrap(), 0);
        assert!(matches!(
            r.require("a", None).unwrap_err().kind,
            InputErrorKind::DuplicateColumn
        ));
        let e = r.require("gyro_x", Some("gx")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.csv: line 1: column `gyro_x`: missing, expected it in the header (mapped from `gx`)"
        );
    }
}
