//! Writing a recording as the flight goes: every line appended whole, the file flushed
//! and fsynced at least once a second, each frame written to a temporary name, fsynced
//! and renamed before the line that names it. A recording cut off by kill -9 or power
//! loss keeps everything up to its last complete second. Free disk is checked before
//! and during: when it runs low the recording stops with a warning, never the flight.

use super::format::{Header, Line, FORMAT, FRAMES_DIR, HEADER_FILE, LINES_FILE, VERSION};
use crate::drone::Image;
use crate::flight::Snapshot;
use opencv::core::Vector;
use opencv::imgcodecs;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Below this much free space a recording does not start, or stops.
pub const MIN_FREE_BYTES: u64 = 200 << 20;
/// JPEG quality of recorded frames (photos are kept at 93).
pub const JPEG_QUALITY: i32 = 80;
/// Data is made durable at least this often.
pub const SYNC_EVERY: Duration = Duration::from_secs(1);

/// Why a recording could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file or folder failed.
    #[error("recording {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The folder exists already.
    #[error("recording {} exists already; give another name", .0.display())]
    Exists(PathBuf),
    /// Not enough free disk.
    #[error("only {free_mb} MB free under {}; a recording needs at least {} MB", dir.display(), MIN_FREE_BYTES >> 20)]
    Disk {
        /// The folder.
        dir: PathBuf,
        /// Free megabytes.
        free_mb: u64,
    },
}

/// Free bytes on the file system of `dir` (None if it cannot be told).
pub fn free_bytes(dir: &Path) -> Option<u64> {
    let out = std::process::Command::new("df")
        .arg("-Pk")
        .arg(dir)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let kb: u64 = text
        .lines()
        .nth(1)?
        .split_whitespace()
        .nth(3)?
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// The default folder of recordings: the data folder's `recordings/`.
pub fn default_dir() -> PathBuf {
    directories::ProjectDirs::from("", "", "skyframe")
        .map(|p| p.data_dir().join("recordings"))
        .unwrap_or_else(|| PathBuf::from("skyframe-recordings"))
}

/// A recording being written.
pub struct Recorder {
    dir: PathBuf,
    lines: BufWriter<File>,
    last_sync: Instant,
    last_disk_check: Instant,
    frame_every_s: f64,
    last_frame_t: Option<f64>,
    last_frame: u64,
    events_seen: usize,
    /// Frames written.
    pub frames: u64,
    /// Why it stopped early, if it did.
    pub stopped: Option<String>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

impl Recorder {
    /// Starts a recording in `dir` (created; refused if it exists or the disk is low).
    pub fn create(dir: &Path, header: Header) -> Result<Recorder, RecordError> {
        if dir.exists() {
            return Err(RecordError::Exists(dir.to_path_buf()));
        }
        let parent = dir
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(io(parent))?;
        if let Some(free) = free_bytes(parent) {
            if free < MIN_FREE_BYTES {
                return Err(RecordError::Disk {
                    dir: parent.to_path_buf(),
                    free_mb: free >> 20,
                });
            }
        }
        fs::create_dir_all(dir.join(FRAMES_DIR)).map_err(io(dir))?;
        let head = Header {
            format: FORMAT.into(),
            version: VERSION,
            ..header
        };
        let path = dir.join(HEADER_FILE);
        let text =
            serde_json::to_vec_pretty(&head).map_err(|e| io(&path)(std::io::Error::other(e)))?;
        write_durably(&path, &text).map_err(io(&path))?;
        let lines_path = dir.join(LINES_FILE);
        let file = OpenOptions::new()
            .create_new(true)
            .append(true)
            .open(&lines_path)
            .map_err(io(&lines_path))?;
        file.sync_all().map_err(io(&lines_path))?;
        sync_dir(dir);
        Ok(Recorder {
            dir: dir.to_path_buf(),
            lines: BufWriter::new(file),
            last_sync: Instant::now(),
            last_disk_check: Instant::now(),
            frame_every_s: head.frame_every_s,
            last_frame_t: None,
            last_frame: 0,
            events_seen: 0,
            frames: 0,
            stopped: None,
        })
    }

    /// The recording's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn line(&mut self, line: &Line) -> std::io::Result<()> {
        let mut text = serde_json::to_vec(line).map_err(std::io::Error::other)?;
        text.push(b'\n');
        self.lines.write_all(&text)
    }

    /// Notes an intent.
    pub fn intent(&mut self, t: f64, intent: &crate::flight::Intent) {
        let line = Line::Intent {
            t,
            intent: format!("{intent:?}"),
        };
        self.guard(|r| r.line(&line));
    }

    /// Records one tick's snapshot: the tick, a new observation, a frame at the
    /// recording's rate, and the events that came since the last call.
    pub fn snapshot(&mut self, s: &Snapshot) {
        self.guard(|r| r.write_snapshot(s));
    }

    fn write_snapshot(&mut self, s: &Snapshot) -> std::io::Result<()> {
        self.line(&Line::Tick {
            t: s.t,
            mode: s.mode,
            phase: s.phase,
            stick: s.stick,
            telemetry: s.telemetry,
        })?;
        // Snapshots carry the newest 50 events: write the ones not yet written.
        let new = s
            .events_total
            .saturating_sub(self.events_seen)
            .min(s.events.len());
        for e in &s.events[s.events.len() - new..] {
            self.line(&Line::Event { event: e.clone() })?;
        }
        self.events_seen = s.events_total;
        if let Some((index, image)) = &s.frame {
            if *index != self.last_frame {
                self.last_frame = *index;
                if let Some(layout) = &s.layout {
                    self.line(&Line::Observation {
                        t: s.t,
                        frame: *index,
                        style: s.style.clone(),
                        layout: layout.clone(),
                        score: s.score,
                    })?;
                }
                let due = self
                    .last_frame_t
                    .is_none_or(|last| s.t - last >= self.frame_every_s - 1e-9);
                if due {
                    self.last_frame_t = Some(s.t);
                    let file = format!("{FRAMES_DIR}/{index:06}.jpg");
                    write_durably(&self.dir.join(&file), &jpeg(image.get())?)?;
                    self.frames += 1;
                    self.line(&Line::Frame {
                        t: s.t,
                        frame: *index,
                        file,
                    })?;
                }
            }
        }
        Ok(())
    }

    /// Runs a write; on failure stops recording with the reason (the flight goes on).
    fn guard(&mut self, f: impl FnOnce(&mut Recorder) -> std::io::Result<()>) {
        if self.stopped.is_some() {
            return;
        }
        if let Err(e) = f(self) {
            self.stopped = Some(format!("recording stopped: {e}"));
            return;
        }
        if self.last_disk_check.elapsed() >= Duration::from_secs(5) {
            self.last_disk_check = Instant::now();
            if let Some(free) = free_bytes(&self.dir) {
                if free < MIN_FREE_BYTES {
                    let _ = self.flush();
                    self.stopped = Some(format!(
                        "recording stopped: only {} MB free on the disk of {}",
                        free >> 20,
                        self.dir.display()
                    ));
                    return;
                }
            }
        }
        if self.last_sync.elapsed() >= SYNC_EVERY {
            if let Err(e) = self.flush() {
                self.stopped = Some(format!("recording stopped: {e}"));
            }
        }
    }

    /// Flushes and fsyncs what was written.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.last_sync = Instant::now();
        self.lines.flush()?;
        self.lines.get_ref().sync_data()
    }

    /// Ends the recording: flushed and fsynced.
    pub fn finish(mut self) -> std::io::Result<PathBuf> {
        self.flush()?;
        sync_dir(&self.dir.join(FRAMES_DIR));
        sync_dir(&self.dir);
        Ok(self.dir)
    }
}

fn jpeg(image: &Image) -> std::io::Result<Vec<u8>> {
    let mat = crate::vision::mat::to_mat(image).map_err(std::io::Error::other)?;
    let mut buf = Vector::<u8>::new();
    let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, JPEG_QUALITY]);
    match imgcodecs::imencode(".jpg", &mat, &mut buf, &params) {
        Ok(true) => Ok(buf.as_slice().to_vec()),
        Ok(false) => Err(std::io::Error::other("OpenCV refused to encode JPEG")),
        Err(e) => Err(std::io::Error::other(e.to_string())),
    }
}

/// Writes to a temporary name, fsyncs, renames: the file is whole or absent.
pub fn write_durably(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.part"));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}
