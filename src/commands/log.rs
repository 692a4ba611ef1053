//! The log: `tracing` to the state folder's `skyframe.log`, never to the terminal (the
//! ground station's screen is the terminal). The file is kept from growing without
//! bound: past `MAX_BYTES` it is renamed `skyframe.log.1` (one older log is kept) and a
//! new one begun.

use super::Failure;
use crate::cli::LogLevel;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// The largest the log grows before it is rotated.
pub const MAX_BYTES: u64 = 8 * 1024 * 1024;

static PATH: OnceLock<PathBuf> = OnceLock::new();

/// A log file that rotates itself past `max` bytes.
pub struct RotatingFile {
    path: PathBuf,
    file: File,
    written: u64,
    max: u64,
}

impl RotatingFile {
    /// Opens (appending) `path`, rotating it first if it is already past `max`.
    pub fn open(path: &Path, max: u64) -> std::io::Result<RotatingFile> {
        let mut f = RotatingFile {
            path: path.to_path_buf(),
            file: Self::append(path)?,
            written: std::fs::metadata(path).map(|m| m.len()).unwrap_or(0),
            max,
        };
        if f.written >= max {
            f.rotate()?;
        }
        Ok(f)
    }

    fn append(path: &Path) -> std::io::Result<File> {
        OpenOptions::new().create(true).append(true).open(path)
    }

    fn rotate(&mut self) -> std::io::Result<()> {
        let old = self.path.with_extension("log.1");
        std::fs::rename(&self.path, old)?;
        self.file = Self::append(&self.path)?;
        self.written = 0;
        Ok(())
    }
}

impl Write for RotatingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.written + buf.len() as u64 > self.max && self.written > 0 {
            self.rotate()?;
        }
        let n = self.file.write(buf)?;
        self.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Starts logging at `level` to `skyframe.log` in `dir` (the state folder when `None`).
/// Returns the log's path.
pub fn init(level: LogLevel, dir: Option<&Path>) -> Result<PathBuf, Failure> {
    let dir = match dir {
        Some(d) => d.to_path_buf(),
        None => crate::config::paths::state_dir().ok_or_else(|| {
            Failure::Runtime("this platform has no state folder for the log".into())
        })?,
    };
    let path = dir.join("skyframe.log");
    std::fs::create_dir_all(&dir)
        .and_then(|_| RotatingFile::open(&path, MAX_BYTES))
        .and_then(|file| {
            tracing_subscriber::fmt()
                .with_writer(Mutex::new(file))
                .with_ansi(false)
                .with_thread_names(true)
                .with_max_level(level.filter())
                .try_init()
                .map_err(std::io::Error::other)
        })
        .map_err(|e| {
            Failure::Runtime(format!(
                "cannot write the log {}: {e}; check that the folder is writable",
                path.display()
            ))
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
        let mut f = RotatingFile::open(&path, 100).unwrap();
        for i in 0..30 {
            writeln!(f, "line {i:04}").unwrap();
        }
        let now = std::fs::metadata(&path).unwrap().len();
        let old = std::fs::metadata(path.with_extension("log.1"))
            .unwrap()
            .len();
        assert!(now <= 100 && old <= 100, "{now} {old}");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with("line 0029\n"), "{text}");
        // Reopening a file past its limit rotates it first.
        drop(f);
        std::fs::write(&path, vec![b'x'; 200]).unwrap();
        let _f = RotatingFile::open(&path, 100).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), 0);
    }
}
