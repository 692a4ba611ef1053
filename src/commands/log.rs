//! The log: `tracing` to the state folder's `skyframe.log`, never to the terminal (the
//! ground station's screen is the terminal). Lines are handed to a writer thread
//! (`tracing-appender`'s non-blocking writer, which drops lines rather than wait when
//! the disk is stuck), so that no thread that flies ever waits on the log's disk. Every
//! line begins with the process that wrote it (`pid 1234 fly:`), since every skyframe
//! process (a ground station, an emulator, a script's headless flights) appends to the
//! same file. The file is kept from growing without bound: past `MAX_BYTES` it is
//! renamed `skyframe.log.1` (one older log is kept) and a new one begun, under a lock
//! that all processes share, so that two processes never both rotate.

use super::{Context, Failure};
use crate::cli::LogLevel;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The largest the log grows before it is rotated.
pub(crate) const MAX_BYTES: u64 = 8 * 1024 * 1024;

static PATH: OnceLock<PathBuf> = OnceLock::new();
/// Keeps the log's writer thread for the life of the process; `flush` drops it.
static GUARD: std::sync::Mutex<Option<tracing_appender::non_blocking::WorkerGuard>> =
    std::sync::Mutex::new(None);

/// A log file shared by every process that appends to it: each line begins with the
/// writer's `prefix`, and past `max` bytes it is rotated, once, by whichever process
/// gets there first.
pub(crate) struct RotatingFile {
    path: PathBuf,
    file: File,
    max: u64,
    prefix: String,
    /// Whether the next byte written begins a line.
    at_line_start: bool,
}

/// Holds an exclusive lock on the rotation's lock file while it lives.
struct RotationLock(File);

impl RotationLock {
    fn take(path: &Path) -> std::io::Result<RotationLock> {
        let f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path.with_extension("log.lock"))?;
        // SAFETY: flock on a descriptor this File owns; it is released when the File
        // is closed.
        if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(RotationLock(f))
    }
}

impl Drop for RotationLock {
    fn drop(&mut self) {
        // SAFETY: as in `take`; unlocking a descriptor we hold.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}

impl RotatingFile {
    /// Opens (appending) `path` for lines that begin with `prefix`, rotating it first if
    /// it is already past `max`.
    pub fn open(path: &Path, max: u64, prefix: &str) -> std::io::Result<RotatingFile> {
        let mut f = RotatingFile {
            path: path.to_path_buf(),
            file: Self::append(path)?,
            max,
            prefix: prefix.to_string(),
            at_line_start: true,
        };
        f.rotate_if_due(0)?;
        Ok(f)
    }

    fn append(path: &Path) -> std::io::Result<File> {
        OpenOptions::new().create(true).append(true).open(path)
    }

    /// Rotates when `more` bytes would take the file past its limit. Under the shared
    /// lock: if another process has rotated already (the path is a new file), this one
    /// only reopens it.
    fn rotate_if_due(&mut self, more: u64) -> std::io::Result<()> {
        let size = self.file.metadata()?.len();
        if size == 0 || size + more <= self.max {
            return Ok(());
        }
        let _lock = RotationLock::take(&self.path)?;
        let ours = self.file.metadata()?;
        match std::fs::metadata(&self.path) {
            Ok(now) if now.ino() == ours.ino() && now.dev() == ours.dev() => {
                std::fs::rename(&self.path, self.path.with_extension("log.1"))?;
            }
            // Rotated by another process (or removed): append to what is there now.
            _ => {}
        }
        self.file = Self::append(&self.path)?;
        Ok(())
    }
}

impl Write for RotatingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        // A line is never split between two files: the file turns only between lines.
        if self.at_line_start {
            self.rotate_if_due(buf.len() as u64)?;
        }
        let mut out = Vec::with_capacity(buf.len() + self.prefix.len() * 2);
        for &b in buf {
            if self.at_line_start {
                out.extend_from_slice(self.prefix.as_bytes());
            }
            out.push(b);
            self.at_line_start = b == b'\n';
        }
        // One write, appended whole: lines of other processes never cut into it.
        self.file.write_all(&out)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Starts logging at `level` to `skyframe.log` in `dir` (the state folder when `None`),
/// each line saying it came from this process running `command`. Returns the log's
/// path.
pub fn init(level: LogLevel, dir: Option<&Path>, command: &str) -> Result<PathBuf, Failure> {
    let dir = match dir {
        Some(d) => d.to_path_buf(),
        None => crate::config::paths::state_dir()
            .ok_or_else(|| Failure::runtime("this platform has no state folder for the log"))?,
    };
    let path = dir.join("skyframe.log");
    let prefix = format!("pid {} {command}: ", std::process::id());
    std::fs::create_dir_all(&dir)
        .and_then(|_| RotatingFile::open(&path, MAX_BYTES, &prefix))
        .and_then(|file| {
            let (writer, guard) = tracing_appender::non_blocking::NonBlockingBuilder::default()
                .lossy(true)
                .thread_name("log-writer")
                .finish(file);
            tracing_subscriber::fmt()
                .with_writer(writer)
                .with_ansi(false)
                .with_thread_names(true)
                .with_max_level(level.filter())
                .try_init()
                .map_err(std::io::Error::other)?;
            *GUARD.lock().unwrap_or_else(|e| e.into_inner()) = Some(guard);
            Ok(())
        })
        .with_runtime(|| {
            format!(
                "cannot write the log {}; check that the folder is writable",
                path.display()
            )
        })?;
    let _ = PATH.set(path.clone());
    tracing::info!(
        version = env!("CARGO_PKG_VERSION"),
        pid = std::process::id(),
        args = ?std::env::args().collect::<Vec<_>>(),
        "skyframe starts"
    );
    Ok(path)
}

/// Writes out the lines still queued for the log, waiting at most a second (the writer
/// thread's own limit): for the end of the process. Lines logged after it are lost.
pub fn flush() {
    let guard = GUARD.lock().unwrap_or_else(|e| e.into_inner()).take();
    drop(guard);
}

/// The log's path, once `init` has run.
pub fn path() -> Option<&'static Path> {
    PATH.get().map(PathBuf::as_path)
}

/// Writes `message`, then where the log is, to stderr. Errors are ignored: after a
/// hangup stderr is a dead terminal, and a failed write must not panic.
pub fn tell_where(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{message}");
    tell_log_path();
}

/// Writes where the log is to stderr (once it has been started), ignoring errors.
pub fn tell_log_path() {
    if let Some(p) = path() {
        let _ = writeln!(
            std::io::stderr().lock(),
            "skyframe: the log is {}",
            p.display()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_rotates_past_its_limit_and_keeps_one_old_log() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("skyframe.log");
        let mut f = RotatingFile::open(&path, 100, "p: ").unwrap();
        for i in 0..30 {
            writeln!(f, "line {i:04}").unwrap();
        }
        let now = std::fs::metadata(&path).unwrap().len();
        let old = std::fs::metadata(path.with_extension("log.1"))
            .unwrap()
            .len();
        // A line is never split, so a file may pass its limit by the line that crosses it.
        let line = "p: line 0000\n".len() as u64;
        assert!(now <= 100 + line && old <= 100 + line, "{now} {old}");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with("p: line 0029\n"), "{text}");
        assert!(text.lines().all(|l| l.starts_with("p: ")), "{text}");
        // Reopening a file past its limit rotates it first.
        drop(f);
        std::fs::write(&path, vec![b'x'; 200]).unwrap();
        let _f = RotatingFile::open(&path, 100, "p: ").unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 0);
    }

    #[test]
    fn two_writers_rotate_once_between_them_and_lose_no_old_log() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("skyframe.log");
        let mut a = RotatingFile::open(&path, 1000, "a: ").unwrap();
        let mut b = RotatingFile::open(&path, 1000, "b: ").unwrap();
        // Both fill the file; whoever crosses the limit first rotates, the other
        // follows it to the new file instead of rotating again.
        for i in 0..40 {
            writeln!(a, "first {i:03}").unwrap();
            writeln!(b, "first {i:03}").unwrap();
        }
        let old = std::fs::read_to_string(path.with_extension("log.1")).unwrap();
        let now = std::fs::read_to_string(&path).unwrap();
        let all: Vec<&str> = old.lines().chain(now.lines()).collect();
        assert_eq!(all.len(), 80, "every line is in one of the two files");
        for who in ["a: ", "b: "] {
            assert_eq!(
                all.iter().filter(|l| l.starts_with(who)).count(),
                40,
                "{who}"
            );
        }
    }
}
