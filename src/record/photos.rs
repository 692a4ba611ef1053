//! The photo store: each capture is a full-resolution JPEG (no overlay) and a JSON
//! sidecar, each written to a temporary name, fsynced, then renamed, the photo first, so
//! that a crash leaves the whole photo or nothing (and at worst a photo without its
//! sidecar). Temporary files a crash left are swept when the store next opens. Names
//! sort in time order:
//! `skyframe-YYYYMMDD-HHMMSS.mmm-fNNNNNN.jpg` (UTC).

use super::exif::{embed, PhotoExif};
use crate::compose::ScoreReport;
use crate::drone::{clock, Image, Telemetry};
use crate::flight::capture::{Capture, PhotoSink, SinkError};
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
        })
    }

    /// Saves `image` as JPEG carrying `exif`, with `sidecar` as JSON beside it; returns
    /// the photo's path.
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
        super::writer::write_durably(&path, &jpeg).map_err(|source| PhotoError::Write {
            path: path.clone(),
            source,
        })?;
        super::writer::write_durably(&side, &json).map_err(|source| PhotoError::Write {
            path: side.clone(),
            source,
        })?;
        if let Ok(d) = File::open(&self.dir) {
            let _ = d.sync_all();
        }
        Ok(path)
    }
}

/// Removes the temporary files of photos a crash (or kill -9) cut off mid-write: only
/// ours, `.skyframe-*.part`.
fn sweep_partial(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(".skyframe-") && name.ends_with(".part") {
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

impl PhotoSink for PhotoStore {
    fn keep(&mut self, c: &Capture) -> Result<PathBuf, SinkError> {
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
        Ok(self.save(c.frame.image.get(), c.frame.index, &sidecar, &exif)?)
    }
}
