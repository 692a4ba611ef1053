//! Reading a recording back: whatever is readable is kept, and one warning says what
//! was skipped (a line cut off by a crash, corrupt lines, frames whose file is missing,
//! a header that is missing, corrupt or from a newer version). A folder that is not a
//! recording at all is an error.

use super::format::{Header, Line, FORMAT, FRAMES_DIR, HEADER_FILE, LINES_FILE, VERSION};
use crate::config::input_file;
use std::path::{Path, PathBuf};

/// A recording as read.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Its folder.
    pub dir: PathBuf,
    /// The header (None when missing or unreadable).
    pub header: Option<Header>,
    /// The lines that parsed, in order, without frame lines whose file is missing.
    pub lines: Vec<Line>,
    /// One sentence on what was skipped, if anything was.
    pub warning: Option<String>,
}

/// Why a recording could not be read at all.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// Not there (nor, for a bare name, in the recordings folder `.1`).
    #[error("{}: no such recording{} (a recording is a folder made by `skyframe fly --record`; `skyframe list paths` shows the recordings folder)", .0.display(), .1.as_ref().map(|f| format!(" here or in {}", f.display())).unwrap_or_default())]
    Missing(PathBuf, Option<PathBuf>),
    /// A folder (or file) that is not a recording.
    #[error("{}: not a skyframe recording: it has neither {HEADER_FILE} nor {LINES_FILE}", .0.display())]
    NotRecording(PathBuf),
    /// The lines could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Opens the recording `given`: a folder, or a bare name (as `fly --record` logs it,
/// `flight-20261217-224118.357`) that is not a folder here but is in `recordings`.
pub fn open_named(given: &Path, recordings: &Path) -> Result<Recording, ReadError> {
    let bare = given.components().count() == 1 && !given.is_absolute();
    if given.exists() || !bare {
        return open(given);
    }
    let there = recordings.join(given);
    if there.exists() {
        return open(&there);
    }
    Err(ReadError::Missing(
        given.to_path_buf(),
        Some(recordings.to_path_buf()),
    ))
}

/// Opens the recording in `dir`.
pub fn open(dir: &Path) -> Result<Recording, ReadError> {
    if !dir.exists() {
        return Err(ReadError::Missing(dir.to_path_buf(), None));
    }
    let head_path = dir.join(HEADER_FILE);
    let lines_path = dir.join(LINES_FILE);
    if !dir.is_dir() || (!head_path.is_file() && !lines_path.is_file()) {
        return Err(ReadError::NotRecording(dir.to_path_buf()));
    }
    let mut skipped: Vec<String> = Vec::new();
    let header = match input_file::read(&head_path, input_file::CONFIG_MAX) {
        Err(_) => {
            skipped.push(format!("its {HEADER_FILE} is missing"));
            None
        }
        Ok(bytes) => match serde_json::from_slice::<serde_json::Value>(&bytes) {
            Err(_) => {
                skipped.push(format!("its {HEADER_FILE} is not JSON"));
                None
            }
            Ok(v) => {
                let version = v.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
                let format = v.get("format").and_then(|v| v.as_str()).unwrap_or("");
                if format != FORMAT {
                    skipped.push(format!("its {HEADER_FILE} is not a skyframe recording's"));
                    None
                } else if version > VERSION as u64 {
                    skipped.push(format!(
                        "it is format version {version}, newer than this skyframe reads ({VERSION}): lines it does not know were skipped"
                    ));
                    serde_json::from_value::<Header>(v).ok()
                } else {
                    match serde_json::from_value::<Header>(v) {
                        Ok(h) => Some(h),
                        Err(e) => {
                            skipped.push(format!("its {HEADER_FILE} is incomplete ({e})"));
                            None
                        }
                    }
                }
            }
        },
    };
    let bytes = match input_file::read(&lines_path, input_file::LINES_MAX) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            skipped.push(format!("its {LINES_FILE} is missing"));
            Vec::new()
        }
        Err(source) => {
            return Err(ReadError::Io {
                path: lines_path,
                source,
            })
        }
    };
    let mut lines = Vec::new();
    let (mut corrupt, mut cut, mut missing_frames) = (0, 0, 0);
    let mut rest: &[u8] = &bytes;
    while !rest.is_empty() {
        let (line, tail) = match rest.iter().position(|b| *b == b'\n') {
            Some(i) => (&rest[..i], &rest[i + 1..]),
            None => {
                // No newline: the write was cut off.
                cut += 1;
                break;
            }
        };
        rest = tail;
        if line.iter().all(|b| b.is_ascii_whitespace()) {
            continue;
        }
        match serde_json::from_slice::<Line>(line) {
            Ok(Line::Frame { t, frame, file }) => {
                let path = dir.join(&file);
                let inside = file.starts_with(&format!("{FRAMES_DIR}/")) && !file.contains("..");
                if inside && path.is_file() {
                    lines.push(Line::Frame { t, frame, file });
                } else {
                    missing_frames += 1;
                }
            }
            Ok(l) => lines.push(l),
            Err(_) => corrupt += 1,
        }
    }
    if cut > 0 {
        skipped.push("its last line was cut off (the recording ended mid-write)".into());
    }
    if corrupt > 0 {
        skipped.push(format!("{corrupt} line(s) that are not recording lines"));
    }
    if missing_frames > 0 {
        skipped.push(format!("{missing_frames} frame(s) whose file is missing"));
    }
    let warning = (!skipped.is_empty()).then(|| {
        format!(
            "{}: replaying what is readable; skipped: {}",
            dir.display(),
            skipped.join("; ")
        )
    });
    Ok(Recording {
        dir: dir.to_path_buf(),
        header,
        lines,
        warning,
    })
}

impl Recording {
    /// The frame lines: (t, frame number, path).
    pub fn frames(&self) -> Vec<(f64, u64, PathBuf)> {
        self.lines
            .iter()
            .filter_map(|l| match l {
                Line::Frame { t, frame, file } => Some((*t, *frame, self.dir.join(file))),
                _ => None,
            })
            .collect()
    }
}
