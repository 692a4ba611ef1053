//! The recordings in a folder, each summed up from its own files: when it started, over
//! which link, with which style and strategy, how long, how many frames and photos, and
//! its size (`skyframe list recordings`).

use super::format::{Line, FRAMES_DIR};
use super::reader::{self, ReadError};
use crate::flight::EventKind;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One recording, as its files tell it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingEntry {
    /// The name it was saved and logged under (`replay NAME` takes it).
    pub name: String,
    /// Its folder.
    pub path: PathBuf,
    /// UTC wall time when it started (its header's; else its name's).
    pub started: String,
    /// The link, as the status bar named it (None when its header is missing).
    pub link: Option<String>,
    /// The style at the start.
    pub style: Option<String>,
    /// The strategy at the start.
    pub strategy: Option<String>,
    /// Flight seconds from its first line to its last.
    pub duration_s: f64,
    /// Frames kept.
    pub frames: usize,
    /// Photos taken while it ran.
    pub photos: usize,
    /// Bytes on disk, frames included.
    pub bytes: u64,
    /// What could not be read of it, if anything (it still replays what is readable).
    pub warning: Option<String>,
}

/// A folder's recordings, newest first, and the folders in it that are not recordings.
#[derive(Debug, Clone, Default)]
pub struct Shelf {
    /// The recordings, newest first.
    pub recordings: Vec<RecordingEntry>,
    /// Folders that could not be read as recordings, with why.
    pub unreadable: Vec<(PathBuf, String)>,
}

/// Why the folder itself could not be listed.
#[derive(Debug, thiserror::Error)]
#[error("cannot read the recordings folder {}: {source}", dir.display())]
pub struct ShelfError {
    /// The folder.
    pub dir: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// The recordings in `dir`, newest first; a folder that does not exist has none. Files
/// and hidden folders beside them are passed over.
pub fn list(dir: &Path) -> Result<Shelf, ShelfError> {
    let mut shelf = Shelf::default();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(shelf),
        Err(source) => {
            return Err(ShelfError {
                dir: dir.to_path_buf(),
                source,
            })
        }
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let hidden = entry.file_name().to_string_lossy().starts_with('.');
        if hidden || !path.is_dir() {
            continue;
        }
        match reader::open(&path) {
            Ok(rec) => shelf.recordings.push(entry_of(rec)),
            Err(ReadError::NotRecording(_)) => {}
            Err(e) => shelf.unreadable.push((path, e.to_string())),
        }
    }
    shelf
        .recordings
        .sort_by(|a, b| (&b.started, &b.name).cmp(&(&a.started, &a.name)));
    shelf.unreadable.sort();
    Ok(shelf)
}

fn entry_of(rec: reader::Recording) -> RecordingEntry {
    let name = rec
        .dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let times = rec.lines.iter().map(Line::t);
    let first = times.clone().fold(f64::INFINITY, f64::min);
    let last = times.fold(f64::NEG_INFINITY, f64::max);
    let photos = rec
        .lines
        .iter()
        .filter(|l| matches!(l, Line::Event { event } if event.kind == EventKind::Captured))
        .count();
    let h = rec.header.as_ref();
    RecordingEntry {
        started: h
            .map(|h| h.started.clone())
            .unwrap_or_else(|| name.strip_prefix("flight-").unwrap_or(&name).to_string()),
        link: h.map(|h| h.link.clone()),
        style: h.map(|h| h.style.clone()),
        strategy: h.map(|h| h.strategy.clone()),
        duration_s: if last >= first { last - first } else { 0.0 },
        frames: rec.frames().len(),
        photos,
        bytes: size_of(&rec.dir),
        warning: rec.warning.clone(),
        path: rec.dir,
        name,
    }
}

/// The bytes of a recording's files and of its frames.
fn size_of(dir: &Path) -> u64 {
    let files = |d: &Path| -> u64 {
        std::fs::read_dir(d).map_or(0, |es| {
            es.flatten()
                .filter_map(|e| e.metadata().ok())
                .filter(|m| m.is_file())
                .map(|m| m.len())
                .sum()
        })
    };
    files(dir) + files(&dir.join(FRAMES_DIR))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::format::{HEADER_FILE, LINES_FILE};

    fn header(started: &str) -> String {
        format!(
            r#"{{"format": "skyframe-recording", "version": 1, "started": "{started}",
                "link": "sim:portrait", "style": "single-thirds", "strategy": "servo",
                "frame_every_s": 0.5}}"#
        )
    }

    #[test]
    fn recordings_come_newest_first_with_what_their_files_say() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let old = d.join("flight-20261217-101500.000");
        std::fs::create_dir_all(old.join(FRAMES_DIR)).unwrap();
        std::fs::write(old.join(HEADER_FILE), header("2026-12-17T10:15:00Z")).unwrap();
        std::fs::write(old.join("frames/000001.jpg"), [0u8; 100]).unwrap();
        std::fs::write(
            old.join(LINES_FILE),
            concat!(
                r#"{"type": "frame", "t": 1.5, "frame": 1, "file": "frames/000001.jpg"}"#,
                "\n",
                r#"{"type": "event", "event": {"t": 9.25, "kind": "captured", "detail": "photo 1"}}"#,
                "\n",
                r#"{"type": "frame", "t": 2.0, "frame": 2, "file": "frames/000002.jpg"}"#,
                "\n",
            ),
        )
        .unwrap();
        // Cut off mid-write, with no header: still listed, with what was skipped.
        let new = d.join("flight-20261218-090000.000");
        std::fs::create_dir_all(&new).unwrap();
        std::fs::write(new.join(LINES_FILE), "{\"type\": \"ev").unwrap();
        // Not recordings: a file, a hidden folder, a folder of something else.
        std::fs::write(d.join("notes.txt"), "hi").unwrap();
        std::fs::create_dir_all(d.join(".cache")).unwrap();
        std::fs::create_dir_all(d.join("holiday")).unwrap();
        let shelf = list(d).unwrap();
        let names: Vec<&str> = shelf.recordings.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(
            names,
            ["flight-20261218-090000.000", "flight-20261217-101500.000"]
        );
        let (cut, whole) = (&shelf.recordings[0], &shelf.recordings[1]);
        assert_eq!(cut.started, "20261218-090000.000", "from the name");
        assert_eq!(
            (cut.link.as_deref(), cut.frames, cut.duration_s),
            (None, 0, 0.0)
        );
        let why = cut.warning.as_deref().unwrap();
        assert!(why.contains("cut off") && why.contains("missing"), "{why}");
        assert_eq!(whole.started, "2026-12-17T10:15:00Z");
        assert_eq!(whole.link.as_deref(), Some("sim:portrait"));
        assert_eq!(
            whole.frames, 1,
            "the frame whose file is missing is not counted"
        );
        assert_eq!(whole.photos, 1);
        assert!(
            (whole.duration_s - 7.75).abs() < 1e-9,
            "{}",
            whole.duration_s
        );
        assert!(whole.bytes >= 100, "{}", whole.bytes);
        assert!(shelf.unreadable.is_empty(), "{:?}", shelf.unreadable);
    }

    #[test]
    fn a_folder_that_is_not_there_has_no_recordings() {
        let dir = tempfile::tempdir().unwrap();
        let shelf = list(&dir.path().join("none")).unwrap();
        assert!(shelf.recordings.is_empty() && shelf.unreadable.is_empty());
    }
}
