//! Output that never leaves a half-written file: a temporary file in the destination directory,
//! renamed over the destination only on success and removed otherwise; and a stdout writer that
//! flushes every line for live use in a pipe.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// An output file could not be created, written or moved into place.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write output: {error}")]
pub struct OutputError {
    /// The destination path the user asked for.
    pub path: PathBuf,
    /// The operating-system error (included in the message, so not exposed as a `source()`:
    /// printing the error chain gives one line without repetition).
    pub error: io::Error,
}

impl OutputError {
    fn new(path: &Path, error: io::Error) -> Self {
        Self {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// A reserved temporary path next to a destination, for writers that need a path rather than a
/// [`Write`] (e.g. image encoders).
///
/// The temporary file is created empty at construction (which proves the directory is
/// writable) and keeps the destination's extension so that encoders choosing the format from
/// the name still work. [`TempPath::persist`] renames it over the destination; dropping it
/// without persisting deletes it.
#[derive(Debug)]
pub struct TempPath {
    destination: PathBuf,
    temp: PathBuf,
    persisted: bool,
}

impl TempPath {
    /// Reserves a unique temporary file in the directory of `destination`.
    pub fn new(destination: &Path) -> Result<Self, OutputError> {
        let (temp, _) = create_temp(destination)?;
        Ok(Self {
            destination: destination.to_path_buf(),
            temp,
            persisted: false,
        })
    }

    /// The temporary path to write to.
    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// The destination path.
    pub fn destination(&self) -> &Path {
        &self.destination
    }

    /// Moves the temporary file over the destination (atomic on one file system).
    pub fn persist(mut self) -> Result<(), OutputError> {
        fs::rename(&self.temp, &self.destination)
            .map_err(|e| OutputError::new(&self.destination, e))?;
        self.persisted = true;
        Ok(())
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        if !self.persisted {
            // Best effort: the file may already be gone.
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Creates `<dir>/.<stem>.tmp-<pid>-<n>.<ext>` with `create_new`, retrying on a name clash.
fn create_temp(destination: &Path) -> Result<(PathBuf, File), OutputError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match destination.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let stem = destination
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let ext = destination
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!(".{stem}.tmp-{}-{n}{ext}", std::process::id());
        let temp = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(f) => return Ok((temp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(OutputError::new(destination, e)),
        }
    }
}

/// A buffered file writer that appears under its destination name only after
/// [`AtomicFile::commit`]; dropped uncommitted (an error, a panic), it removes its temporary file.
#[derive(Debug)]
pub struct AtomicFile {
    writer: BufWriter<File>,
    temp: TempPath,
}

impl AtomicFile {
    /// Starts writing a file that will replace `destination` on commit.
    pub fn create(destination: &Path) -> Result<Self, OutputError> {
        let (temp, file) = create_temp(destination)?;
        Ok(Self {
            writer: BufWriter::with_capacity(1 << 16, file),
            temp: TempPath {
                destination: destination.to_path_buf(),
                temp,
                persisted: false,
            },
        })
    }

    /// The destination path.
    pub fn destination(&self) -> &Path {
        self.temp.destination()
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let dest = self.temp.destination.clone();
        self.writer
            .flush()
            .map_err(|e| OutputError::new(&dest, e))?;
        self.writer
            .get_ref()
            .sync_all()
            .map_err(|e| OutputError::new(&dest, e))?;
        self.temp.persist()
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.writer.write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer.flush()
    }
}

/// Where line-oriented output goes: an [`AtomicFile`], or standard output flushed after every
/// line (so a downstream process sees each estimate as soon as it is computed).
#[derive(Debug)]
pub enum LineOutput {
    /// A file committed on success.
    File(AtomicFile),
    /// Standard output, flushed after every line.
    Stdout(io::Stdout),
}

impl LineOutput {
    /// Opens `path`, or standard output for `-`.
    pub fn open(path: &Path) -> Result<Self, OutputError> {
        if path.as_os_str() == "-" {
            Ok(Self::Stdout(io::stdout()))
        } else {
            AtomicFile::create(path).map(Self::File)
        }
    }

    /// A name for messages: the path, or `<stdout>`.
    pub fn name(&self) -> PathBuf {
        match self {
            Self::File(f) => f.destination().to_path_buf(),
            Self::Stdout(_) => PathBuf::from("<stdout>"),
        }
    }

    /// Writes one complete line (`line` must end with `\n`); standard output is flushed.
    pub fn write_line(&mut self, line: &[u8]) -> Result<(), OutputError> {
        let result = match self {
            Self::File(f) => f.write_all(line),
            Self::Stdout(s) => {
                let mut lock = s.lock();
                lock.write_all(line).and_then(|()| lock.flush())
            }
        };
        result.map_err(|e| OutputError::new(&self.name(), e))
    }

    /// Finishes: commits a file (flush, sync, rename), flushes standard output.
    pub fn finish(self) -> Result<(), OutputError> {
        match self {
            Self::File(f) => f.commit(),
            Self::Stdout(s) => s
                .lock()
                .flush()
                .map_err(|e| OutputError::new(Path::new("<stdout>"), e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn committed_file_appears_under_its_name_only() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.csv");
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"a,b\n").unwrap();
        assert!(!dest.exists(), "destination must not exist before commit");
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&dest).unwrap(), "a,b\n");
        assert_eq!(entries(dir.path()), vec!["out.csv".to_string()]);
    }

    #[test]
    fn dropped_file_leaves_nothing_and_keeps_old_destination() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.csv");
        fs::write(&dest, "old").unwrap();
        {
            let mut f = AtomicFile::create(&dest).unwrap();
            f.write_all(b"partial").unwrap();
        }
        assert_eq!(fs::read_to_string(&dest).unwrap(), "old");
        assert_eq!(entries(dir.path()), vec!["out.csv".to_string()]);
    }

    #[test]
    fn temp_path_keeps_extension_and_is_removed_on_drop() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("fig.png");
        let t = TempPath::new(&dest).unwrap();
        assert_eq!(t.path().extension().unwrap(), "png");
        assert_eq!(t.path().parent().unwrap(), dir.path());
        drop(t);
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_destination() {
        let dest = Path::new("/nonexistent-dlkf-dir/out.csv");
        let e = AtomicFile::create(dest).unwrap_err();
        assert_eq!(e.path, dest);
        assert!(e
            .to_string()
            .starts_with("/nonexistent-dlkf-dir/out.csv: cannot write output"));
    }
}
