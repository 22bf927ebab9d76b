//! Output that never leaves a half-written file: a temporary file in the destination directory,
//! renamed over the destination only on success and removed otherwise; and a stdout writer that
//! flushes every line for live use in a pipe.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// The temporary files of this process that are not yet renamed into place or removed, so that
/// an interrupted command can remove them ([`remove_temporary_files`]).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Removes every temporary file this process has created and not yet renamed into place, for a
/// signal handler (Ctrl-C) that then exits. Destinations are never touched.
pub fn remove_temporary_files() {
    for temp in pending().drain(..) {
        let _ = fs::remove_file(temp);
    }
}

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
    /// The path the user gave (for messages).
    destination: PathBuf,
    /// The file that is replaced: `destination` with symbolic links followed.
    target: PathBuf,
    temp: PathBuf,
    persisted: bool,
}

impl TempPath {
    /// Reserves a unique temporary file in the directory of `destination` (see
    /// [`AtomicFile::create`] for which destinations are accepted).
    pub fn new(destination: &Path) -> Result<Self, OutputError> {
        let target = replaceable(destination)?;
        let (temp, _) = create_temp(destination, &target)?;
        Ok(Self {
            destination: destination.to_path_buf(),
            target,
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
        fs::rename(&self.temp, &self.target).map_err(|e| OutputError::new(&self.destination, e))?;
        self.persisted = true;
        Ok(())
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        pending().retain(|p| *p != self.temp);
        if !self.persisted {
            // Best effort: the file may already be gone.
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// The file to replace for `destination`: the path itself when nothing is there yet, the final
/// target of a symbolic link (so the link is kept and its target replaced), and an error for what
/// must not be replaced by a new file: a directory, something other than a regular file (a
/// device such as `/dev/null`, a pipe, a socket), a read-only file, or `-` (standard output
/// elsewhere: not a file named `-`).
fn replaceable(destination: &Path) -> Result<PathBuf, OutputError> {
    let refuse = |why: &str| Err(OutputError::new(destination, io::Error::other(why)));
    if destination.as_os_str() == "-" {
        // commands that can write to standard output handle `-` before they get here
        return refuse("standard output is not offered for this output, expected a file name");
    }
    match fs::metadata(destination) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(dangling_target(destination)),
        Err(e) => Err(OutputError::new(destination, e)),
        Ok(m) if m.is_dir() => refuse("is a directory, expected a file name"),
        Ok(m) if !m.is_file() => refuse(
            "is not a regular file (a device, pipe or socket), expected a file name, or `-` for standard output where the command offers it",
        ),
        Ok(m) if m.permissions().readonly() => refuse("the file is read-only"),
        Ok(_) => fs::canonicalize(destination).map_err(|e| OutputError::new(destination, e)),
    }
}

/// The file a dangling symbolic link points to (to be created, the link kept), or `path` itself
/// when it is not a link.
fn dangling_target(path: &Path) -> PathBuf {
    match fs::read_link(path) {
        Ok(link) if link.is_absolute() => link,
        Ok(link) => path.parent().unwrap_or(Path::new("")).join(link),
        Err(_) => path.to_path_buf(),
    }
}

/// An error when `output` names the same file as `input` (writing would destroy the input),
/// through symbolic links and, on Unix, hard links too. `-` (a standard stream) is never the
/// same file, nor is an output that does not exist yet.
pub fn check_not_input(output: &Path, input: &Path) -> Result<(), OutputError> {
    if output.as_os_str() == "-" || input.as_os_str() == "-" {
        return Ok(());
    }
    let (Ok(o), Ok(i)) = (fs::metadata(output), fs::metadata(input)) else {
        return Ok(());
    };
    #[cfg(unix)]
    let same = {
        use std::os::unix::fs::MetadataExt;
        o.dev() == i.dev() && o.ino() == i.ino()
    };
    #[cfg(not(unix))]
    let same = {
        let _ = (o, i);
        fs::canonicalize(output).ok() == fs::canonicalize(input).ok()
    };
    if same {
        let why = format!(
            "is the input file {}, expected a different output file",
            input.display()
        );
        return Err(OutputError::new(output, io::Error::other(why)));
    }
    Ok(())
}

/// Creates `<dir>/.<stem>.tmp-<pid>-<n>.<ext>` with `create_new` in the directory of `target`,
/// retrying on a name clash (the name comes from `destination`, which errors name).
fn create_temp(destination: &Path, target: &Path) -> Result<(PathBuf, File), OutputError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // the temporary name adds about 30 bytes: the stem is shortened so that a destination name
    // near the usual limit of 255 bytes still has a temporary one
    let stem = destination
        .file_stem()
        .map(|s| prefix(&s.to_string_lossy(), 160))
        .unwrap_or_else(|| "output".into());
    let ext = destination
        .extension()
        .map(|e| format!(".{}", prefix(&e.to_string_lossy(), 32)))
        .unwrap_or_default();
    // a file replaced keeps its permissions (a private file stays private), where the file
    // system allows
    let permissions = fs::metadata(target).ok().map(|m| m.permissions());
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!(".{stem}.tmp-{}-{n}{ext}", std::process::id());
        let temp = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(f) => {
                if let Some(p) = &permissions {
                    // best effort: some file systems (FAT, some network mounts) refuse it
                    let _ = f.set_permissions(p.clone());
                }
                pending().push(temp.clone());
                return Ok((temp, f));
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(OutputError::new(destination, e)),
        }
    }
}

/// The longest start of `s` of at most `bytes` bytes that ends on a character boundary.
fn prefix(s: &str, bytes: usize) -> String {
    let mut end = s.len().min(bytes);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    s[..end].to_string()
}

/// A buffered file writer that appears under its destination name only after
/// [`AtomicFile::commit`]; dropped uncommitted (an error, a panic), it removes its temporary file.
/// A CSV output ([`AtomicFile::create_csv`]) whose name ends in `.gz` (any case) is written
/// gzip-compressed, as the CSV reader recognises it.
#[derive(Debug)]
pub struct AtomicFile {
    writer: Sink,
    temp: TempPath,
}

/// The bytes' way into the temporary file.
#[derive(Debug)]
enum Sink {
    Plain(BufWriter<File>),
    Gzip(Box<flate2::write::GzEncoder<BufWriter<File>>>),
}

impl Sink {
    fn of(file: File, gzip: bool) -> Self {
        let buffered = BufWriter::with_capacity(1 << 16, file);
        if gzip {
            Self::Gzip(Box::new(flate2::write::GzEncoder::new(
                buffered,
                flate2::Compression::default(),
            )))
        } else {
            Self::Plain(buffered)
        }
    }

    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Self::Plain(w) => w,
            Self::Gzip(w) => w,
        }
    }

    /// Ends the stream (gzip's trailer), flushes and syncs the file.
    fn finish(self) -> io::Result<()> {
        let mut file = match self {
            Self::Plain(w) => w,
            Self::Gzip(w) => (*w).finish()?,
        };
        file.flush()?;
        file.get_ref().sync_all()
    }
}

impl AtomicFile {
    /// Starts writing a file that will replace `destination` on commit. A symbolic link is
    /// followed (its target is replaced); a directory, a device, a pipe, a socket or a read-only
    /// file is refused.
    pub fn create(destination: &Path) -> Result<Self, OutputError> {
        Self::with_compression(destination, false)
    }

    /// [`AtomicFile::create`] for a CSV table: gzip-compressed when the name ends in `.gz`.
    pub fn create_csv(destination: &Path) -> Result<Self, OutputError> {
        let gzip = destination
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
        Self::with_compression(destination, gzip)
    }

    fn with_compression(destination: &Path, gzip: bool) -> Result<Self, OutputError> {
        let target = replaceable(destination)?;
        let (temp, file) = create_temp(destination, &target)?;
        Ok(Self {
            writer: Sink::of(file, gzip),
            temp: TempPath {
                destination: destination.to_path_buf(),
                target,
                temp,
                persisted: false,
            },
        })
    }

    /// The destination path.
    pub fn destination(&self) -> &Path {
        self.temp.destination()
    }

    /// Flushes (ending a gzip stream), syncs and renames the file into place.
    pub fn commit(self) -> Result<(), OutputError> {
        self.finish()?.persist()
    }

    /// Flushes (ending a gzip stream) and syncs the file, and returns its temporary path, still
    /// to be moved into place: a command with several outputs finishes them all before it
    /// persists any, so that one that cannot be written leaves none behind.
    pub fn finish(self) -> Result<TempPath, OutputError> {
        let Self { writer, temp } = self;
        writer
            .finish()
            .map_err(|e| OutputError::new(&temp.destination, e))?;
        Ok(temp)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.writer().write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.writer.writer().write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer.writer().flush()
    }
}

/// Writes `bytes` as the whole content of `destination` through an [`AtomicFile`]: complete or
/// not at all.
pub fn write_file(destination: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    staged_file(destination, bytes)?.persist()
}

/// `bytes` written to a temporary file for `destination`, not yet moved into place (see
/// [`AtomicFile::finish`]).
pub fn staged_file(destination: &Path, bytes: &[u8]) -> Result<TempPath, OutputError> {
    let mut f = AtomicFile::create(destination)?;
    f.write_all(bytes)
        .map_err(|e| OutputError::new(destination, e))?;
    f.finish()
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
            AtomicFile::create_csv(path).map(Self::File)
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

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_keeps_pointing_to_the_replaced_file() {
        let dir = tempfile::tempdir().unwrap();
        let (target, link) = (dir.path().join("target.csv"), dir.path().join("link.csv"));
        fs::write(&target, "old").unwrap();
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let mut f = AtomicFile::create(&link).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read_to_string(&target).unwrap(), "new");
        // a dangling link: its target is created
        let (absent, dangling) = (dir.path().join("absent.csv"), dir.path().join("d.csv"));
        std::os::unix::fs::symlink("absent.csv", &dangling).unwrap();
        let mut f = AtomicFile::create(&dangling).unwrap();
        f.write_all(b"created").unwrap();
        f.commit().unwrap();
        let kind = fs::symlink_metadata(&dangling).unwrap().file_type();
        assert!(kind.is_symlink());
        assert_eq!(fs::read_to_string(&absent).unwrap(), "created");
    }

    #[test]
    fn directories_devices_and_read_only_files_are_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let read_only = dir.path().join("ro.csv");
        fs::write(&read_only, "keep").unwrap();
        let mut perms = fs::metadata(&read_only).unwrap().permissions();
        perms.set_readonly(true);
        fs::set_permissions(&read_only, perms).unwrap();
        let mut refused = vec![
            (dir.path().to_path_buf(), "is a directory"),
            (read_only.clone(), "read-only"),
            (PathBuf::from("-"), "standard output is not offered"),
        ];
        if cfg!(unix) && fs::metadata("/dev/null").is_ok_and(|m| !m.is_file()) {
            // a device: refused before any temporary file is created in /dev
            refused.push((PathBuf::from("/dev/null"), "not a regular file"));
        }
        for (path, why) in refused {
            let e = AtomicFile::create(&path).unwrap_err().to_string();
            assert!(e.contains(why), "{}: {e}", path.display());
            let e = TempPath::new(&path).unwrap_err().to_string();
            assert!(e.contains(why), "{}: {e}", path.display());
        }
        assert_eq!(fs::read_to_string(&read_only).unwrap(), "keep");
        assert_eq!(entries(dir.path()), vec!["ro.csv".to_string()]);
    }

    #[test]
    fn the_input_file_is_not_an_output() {
        let dir = tempfile::tempdir().unwrap();
        let (input, other) = (dir.path().join("in.csv"), dir.path().join("out.csv"));
        fs::write(&input, "t\n").unwrap();
        let e = check_not_input(&input, &input).unwrap_err().to_string();
        assert!(e.contains("is the input file"), "{e}");
        let dotted = dir.path().join(".").join("in.csv");
        assert!(check_not_input(&dotted, &input).is_err());
        #[cfg(unix)]
        {
            let hard = dir.path().join("hard.csv");
            fs::hard_link(&input, &hard).unwrap();
            assert!(check_not_input(&hard, &input).is_err());
        }
        assert!(check_not_input(&other, &input).is_ok()); // does not exist yet
        fs::write(&other, "x").unwrap();
        assert!(check_not_input(&other, &input).is_ok());
        assert!(check_not_input(Path::new("-"), &input).is_ok());
    }

    #[cfg(unix)]
    #[test]
    fn a_replaced_file_keeps_its_permissions_and_long_names_work() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let private = dir.path().join("private.csv");
        fs::write(&private, "old").unwrap();
        fs::set_permissions(&private, fs::Permissions::from_mode(0o600)).unwrap();
        write_file(&private, b"new").unwrap();
        let mode = fs::metadata(&private).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        // a 254-byte name (the limit is 255): its temporary name must fit too
        let long = dir.path().join(format!("{}é.csv", "a".repeat(248)));
        write_file(&long, b"x").unwrap();
        assert_eq!(fs::read(&long).unwrap(), b"x");
        assert_eq!(prefix("aé", 2), "a");
    }

    #[test]
    fn a_gz_csv_is_written_compressed_and_any_other_file_plain() {
        let dir = tempfile::tempdir().unwrap();
        let text = "t,qw\n0,1\n".repeat(1000);
        for name in ["o.csv.gz", "o.CSV.GZ"] {
            let p = dir.path().join(name);
            let mut f = AtomicFile::create_csv(&p).unwrap();
            f.write_all(text.as_bytes()).unwrap();
            f.commit().unwrap();
            let bytes = fs::read(&p).unwrap();
            assert_eq!(&bytes[..2], &[0x1f, 0x8b], "{name}");
            assert!(bytes.len() < text.len() / 10);
            let mut back = String::new();
            io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut back)
                .unwrap();
            assert_eq!(back, text);
        }
        // a settings file named .gz is not a CSV table: written as it is
        write_file(&dir.path().join("cal.toml.gz"), b"plain").unwrap();
        assert_eq!(fs::read(dir.path().join("cal.toml.gz")).unwrap(), b"plain");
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
