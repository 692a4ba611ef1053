//! The photo store: each capture is a full-resolution JPEG (no overlay) and a JSON
//! sidecar, written together or not at all: both go to temporary names and are fsynced
//! first (a full card fails here, and both are removed), then the sidecar is renamed and
//! the photo last, so that a photo on the card always has its sidecar (a crash between
//! the two renames leaves at worst a sidecar alone, which the store sweeps). Temporary
//! files a crash left are swept when the store next opens. Names sort in time order:
//! `skyframe-YYYYMMDD-HHMMSS.mmm-fNNNNNN.jpg` (UTC). The store writes on its caller's
//! thread: the drivers reach it through `photo_queue`, on a thread of its own.

use super::exif::{embed, PhotoExif};
use crate::compose::ScoreReport;
use crate::drone::{clock, Image, Telemetry};
use crate::flight::capture::Capture;
use crate::vision::VisionError;
use opencv::core::Vector;
use opencv::imgcodecs;
use serde::Serialize;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a photo could not be stored.
#[derive(Debug, thiserror::Error)]
pub enum PhotoError {
    /// The folder cannot be created or written.
    #[error("cannot write photos to {}: {source}; give a writable folder with --photos DIR", dir.display())]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing one photo failed.
    #[error("cannot save {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Encoding failed.
    #[error("cannot encode the photo: {0}")]
    Encode(String),
}

/// Where photos go.
#[derive(Debug, Clone)]
pub struct PhotoStore {
    dir: PathBuf,
    /// The vision the camera's stills are scored with (the flight's frames').
    still_vision: Option<crate::vision::PipelineConfig>,
}

/// The default folder: the platform's pictures folder under `skyframe/`, else the data
/// folder's `photos/`, else `./skyframe-photos`.
pub fn default_dir() -> PathBuf {
    if let Some(p) =
        directories::UserDirs::new().and_then(|u| u.picture_dir().map(|d| d.join("skyframe")))
    {
        return p;
    }
    directories::ProjectDirs::from("", "", "skyframe")
        .map(|p| p.data_dir().join("photos"))
        .unwrap_or_else(|| PathBuf::from("skyframe-photos"))
}

impl PhotoStore {
    /// Opens (creating) the folder and proves it writable, before any flight.
    pub fn open(dir: &Path) -> Result<PhotoStore, PhotoError> {
        let folder = |source| PhotoError::Folder {
            dir: dir.to_path_buf(),
            source,
        };
        fs::create_dir_all(dir).map_err(folder)?;
        let probe = dir.join(format!(".skyframe-probe-{}", std::process::id()));
        File::create(&probe)
            .and_then(|mut f| f.write_all(b"ok"))
            .map_err(folder)?;
        fs::remove_file(&probe).map_err(folder)?;
        sweep_partial(dir);
        Ok(PhotoStore {
            dir: dir.to_path_buf(),
            still_vision: None,
        })
    }

    /// The store, scoring the camera's stills with `cfg` (the vision the frames use).
    pub fn scoring_stills_with(mut self, cfg: crate::vision::PipelineConfig) -> PhotoStore {
        self.still_vision = Some(cfg);
        self
    }

    /// The vision stills are scored with, if any.
    pub fn still_vision(&self) -> Option<&crate::vision::PipelineConfig> {
        self.still_vision.as_ref()
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Saves `image` as JPEG carrying `exif`, with `sidecar` as JSON beside it, both or
    /// neither; returns the photo's path.
    pub fn save(
        &self,
        image: &Image,
        frame: u64,
        sidecar: &impl Serialize,
        exif: &PhotoExif,
    ) -> Result<PathBuf, PhotoError> {
        let stem = format!("skyframe-{}-f{frame:06}", clock::stamp(clock::now_ms()));
        let mut path = self.dir.join(format!("{stem}.jpg"));
        let mut n = 1;
        while path.exists() {
            path = self.dir.join(format!("{stem}-{n}.jpg"));
            n += 1;
        }
        let mat = crate::vision::mat::to_mat(image)
            .map_err(|e: VisionError| PhotoError::Encode(e.to_string()))?;
        let mut buf = Vector::<u8>::new();
        let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, 93]);
        let ok = imgcodecs::imencode(".jpg", &mat, &mut buf, &params)
            .map_err(|e| PhotoError::Encode(e.to_string()))?;
        if !ok {
            return Err(PhotoError::Encode("OpenCV refused to encode JPEG".into()));
        }
        let mut jpeg = buf.as_slice().to_vec();
        embed(&mut jpeg, exif).map_err(|e| PhotoError::Encode(format!("EXIF: {e}")))?;
        let json =
            serde_json::to_vec_pretty(sidecar).map_err(|e| PhotoError::Encode(e.to_string()))?;
        let side = path.with_extension("json");
        write_pair((&path, &jpeg), (&side, &json))?;
        if let Ok(d) = File::open(&self.dir) {
            let _ = d.sync_all();
        }
        Ok(path)
    }
}

/// The temporary name of `path` while it is written.
fn part_of(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.part"))
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Writes `photo` and `sidecar` (path, bytes) together or not at all.
fn write_pair(photo: (&Path, &[u8]), sidecar: (&Path, &[u8])) -> Result<(), PhotoError> {
    let (photo_part, side_part) = (part_of(photo.0), part_of(sidecar.0));
    let failed = |path: &Path, source| {
        let _ = fs::remove_file(&photo_part);
        let _ = fs::remove_file(&side_part);
        PhotoError::Write {
            path: path.to_path_buf(),
            source,
        }
    };
    write_synced(&photo_part, photo.1).map_err(|e| failed(photo.0, e))?;
    write_synced(&side_part, sidecar.1).map_err(|e| failed(sidecar.0, e))?;
    fs::rename(&side_part, sidecar.0).map_err(|e| failed(sidecar.0, e))?;
    fs::rename(&photo_part, photo.0).map_err(|e| {
        let _ = fs::remove_file(sidecar.0);
        failed(photo.0, e)
    })
}

/// Removes what a crash (or kill -9) cut off mid-write: only ours, the temporary
/// `.skyframe-*.part` files, and a `skyframe-*.json` sidecar whose photo never came.
fn sweep_partial(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let temporary = name.starts_with(".skyframe-") && name.ends_with(".part");
        let orphan = name.starts_with("skyframe-")
            && name.ends_with(".json")
            && !e.path().with_extension("jpg").exists();
        if temporary || orphan {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// The sidecar written beside each photo.
#[derive(Serialize)]
struct Sidecar<'a> {
    score: &'a ScoreReport,
    style: &'a str,
    strategy: &'a str,
    detector: &'a str,
    pose: [f64; 4],
    telemetry: Option<Telemetry>,
    link: &'a str,
    /// Seconds since take-off.
    flight_time_s: f64,
    /// The link's own clock (simulated seconds under the simulator).
    link_time_s: f64,
    wall_time: String,
    frame: u64,
}

impl PhotoStore {
    /// Keeps one capture as a photo with its sidecar; where it was kept.
    pub fn keep(&self, c: &Capture) -> Result<PathBuf, PhotoError> {
        let sidecar = Sidecar {
            score: &c.report,
            style: &c.style,
            strategy: c.strategy,
            detector: c.detector.name(),
            pose: c.pose.to_array(),
            telemetry: c.telemetry,
            link: &c.link,
            flight_time_s: c.flight_time_s,
            link_time_s: c.link_time_s,
            wall_time: clock::stamp(c.taken_ms),
            frame: c.frame.index,
        };
        let exif = PhotoExif {
            taken_ms: c.taken_ms,
            link: c.link.clone(),
            description: format!(
                "skyframe: style {}, strategy {}, E {:.3}",
                c.style, c.strategy, c.report.score.e
            ),
            gps: c.telemetry.and_then(|t| t.gps),
        };
        self.save(c.frame.image.get(), c.frame.index, &sidecar, &exif)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_photo_whose_sidecar_cannot_be_written_leaves_neither_file() {
        let dir = tempfile::tempdir().unwrap();
        let photo = dir.path().join("skyframe-x.jpg");
        let side = dir.path().join("skyframe-x.json");
        // The sidecar's temporary name is taken by a folder: its write fails after the
        // photo's has succeeded.
        std::fs::create_dir(part_of(&side)).unwrap();
        let e = write_pair((&photo, b"jpeg bytes"), (&side, b"{}")).unwrap_err();
        assert!(
            matches!(e, PhotoError::Write { ref path, .. } if *path == side),
            "{e}"
        );
        assert!(!photo.exists() && !side.exists());
        assert!(
            !part_of(&photo).exists(),
            "the photo's temporary file is gone too"
        );
        std::fs::remove_dir(part_of(&side)).unwrap();
        write_pair((&photo, b"jpeg bytes"), (&side, b"{}")).unwrap();
        assert_eq!(std::fs::read(&photo).unwrap(), b"jpeg bytes");
        assert_eq!(std::fs::read(&side).unwrap(), b"{}");
    }

    #[test]
    fn opening_the_store_sweeps_what_a_crash_left_and_keeps_whole_photos() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join(".skyframe-a.jpg.part"), b"cut").unwrap();
        std::fs::write(d.join("skyframe-b.json"), b"{}").unwrap();
        std::fs::write(d.join("skyframe-c.jpg"), b"whole").unwrap();
        std::fs::write(d.join("skyframe-c.json"), b"{}").unwrap();
        std::fs::write(d.join("notes.json"), b"{}").unwrap();
        PhotoStore::open(d).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["notes.json", "skyframe-c.jpg", "skyframe-c.json"]);
    }
}
