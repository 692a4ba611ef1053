//! Writing a recording, on the recording's own writer thread (`sinks` feeds it; the
//! control thread never waits on it): every line appended whole, the file flushed and
//! fsynced at least once a second, each frame written to a temporary name, fsynced and
//! renamed before the line that names it. A recording cut off by kill -9 or power loss
//! keeps everything up to its last complete second. Free disk is checked before and
//! during: when it runs low the recording stops with a warning, never the flight.

use super::disk::DiskWork;
use super::format::{Header, Line, FORMAT, FRAMES_DIR, HEADER_FILE, LINES_FILE, VERSION};
use crate::drone::{Image, Pixels};
use opencv::core::Vector;
use opencv::imgcodecs;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Below this much free space a recording does not start, or stops.
pub(crate) const MIN_FREE_BYTES: u64 = 200 << 20;
/// JPEG quality of recorded frames (photos are kept at 93).
pub(crate) const JPEG_QUALITY: i32 = 80;
/// Data is made durable at least this often.
pub(crate) const SYNC_EVERY: Duration = Duration::from_secs(1);

/// Why a recording could not start or go on.
#[derive(Debug, thiserror::Error)]
pub(crate) enum RecordError {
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

/// Free bytes on the file system of `dir`, for an unprivileged writer (None if it
/// cannot be told).
pub(crate) fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let path = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: `path` is a NUL-terminated string and `st` a zeroed statvfs that the call
    // fills in; nothing is kept past the call.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(path.as_ptr(), &mut st) } != 0 {
        return None;
    }
    Some((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

/// The default folder of recordings: the data folder's `recordings/`.
pub fn default_dir() -> PathBuf {
    directories::ProjectDirs::from("", "", "skyframe")
        .map(|p| p.data_dir().join("recordings"))
        .unwrap_or_else(|| PathBuf::from("skyframe-recordings"))
}

/// A recording being written.
pub(crate) struct Recorder {
    dir: PathBuf,
    lines: BufWriter<File>,
    last_sync: Instant,
    last_disk_check: Instant,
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

    /// Appends `lines`.
    pub fn append(&mut self, lines: &[Line]) {
        self.guard(|r| lines.iter().try_for_each(|l| r.line(l)));
    }

    /// Keeps frame `index` of flight time `t`, then the line that names it.
    pub fn frame(&mut self, t: f64, index: u64, image: &Pixels) {
        self.guard(|r| {
            let file = format!("{FRAMES_DIR}/{index:06}.jpg");
            write_durably(&r.dir.join(&file), &jpeg(image.get())?)?;
            r.frames += 1;
            r.line(&Line::Frame {
                t,
                frame: index,
                file,
            })
        });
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

/// What a recording's writer thread is handed.
pub(crate) enum RecJob {
    /// Start the recording in this folder, with this header.
    Create(PathBuf, Box<Header>),
    /// Lines to append.
    Lines(Vec<Line>),
    /// A frame to keep: flight time, number, pixels.
    Frame(f64, u64, Pixels),
    /// The end: flushed and fsynced.
    Finish,
}

/// How a recording stands, as its writer thread tells it.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct RecState {
    /// The folder, once made.
    pub dir: Option<PathBuf>,
    /// Frames written.
    pub frames: u64,
    /// Why it could not start, or stopped.
    pub failed: Option<String>,
    /// Whether it ended whole (flushed and fsynced).
    pub finished: bool,
}

/// The shared view of a recording's state.
pub(crate) type SharedRecState = std::sync::Arc<parking_lot::Mutex<RecState>>;

/// A recording on its writer thread.
pub(crate) struct RecordingWork {
    rec: Option<Recorder>,
    state: SharedRecState,
}

impl RecordingWork {
    /// Work that tells its state through `state`.
    pub fn new(state: SharedRecState) -> RecordingWork {
        RecordingWork { rec: None, state }
    }

    fn tell(&self, f: impl FnOnce(&mut RecState)) {
        f(&mut self.state.lock());
    }
}

impl DiskWork for RecordingWork {
    type Job = RecJob;

    fn take(&mut self, job: RecJob) {
        if self.state.lock().failed.is_some() {
            return;
        }
        match job {
            RecJob::Create(dir, header) => match Recorder::create(&dir, *header) {
                Ok(r) => {
                    self.tell(|s| s.dir = Some(r.dir().to_path_buf()));
                    self.rec = Some(r);
                }
                Err(e) => self.tell(|s| s.failed = Some(format!("recording not started: {e}"))),
            },
            RecJob::Lines(lines) => {
                if let Some(r) = self.rec.as_mut() {
                    r.append(&lines);
                }
            }
            RecJob::Frame(t, index, image) => {
                if let Some(r) = self.rec.as_mut() {
                    r.frame(t, index, &image);
                    let frames = r.frames;
                    self.tell(|s| s.frames = frames);
                }
            }
            RecJob::Finish => {
                if let Some(r) = self.rec.take() {
                    let frames = r.frames;
                    match r.finish() {
                        Ok(_) => self.tell(|s| {
                            s.finished = true;
                            s.frames = frames;
                        }),
                        Err(e) => self.tell(|s| s.failed = Some(format!("recording: {e}"))),
                    }
                }
            }
        }
        if let Some(why) = self.rec.as_ref().and_then(|r| r.stopped.clone()) {
            self.rec = None;
            self.tell(|s| s.failed = Some(why));
        }
    }

    fn idle(&mut self) {
        // Lines reach the disk within a second even when the flight is quiet.
        if let Some(r) = self.rec.as_mut() {
            if r.last_sync.elapsed() >= SYNC_EVERY {
                if let Err(e) = r.flush() {
                    r.stopped = Some(format!("recording stopped: {e}"));
                }
            }
        }
    }

    fn finish(&mut self) {
        self.take(RecJob::Finish);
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
pub(crate) fn write_durably(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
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
