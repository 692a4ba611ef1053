//! The vehicle camera's still beside its photo: `NAME.still.jpg` next to `NAME.jpg`,
//! written as the photo is (a temporary name, fsynced, renamed), then run through the
//! same vision as the frames and scored in the photo's style, and the photo's sidecar
//! rewritten (the same way) with a `still` object: the file, its size in bytes and
//! pixels, the camera's image index, its capture time and file URL, its own score and
//! the frame's E beside it. The still is analysed at the frame photo's size (scaled down
//! with area averaging), so that the detector sees it at the scale it sees the frames;
//! E is a function of the layout's proportions, not its pixel count. Runs on the photo
//! writer's thread, never the flight core's.

use crate::compose::{score, ScoreReport};
use crate::flight::capture::{StillSaved, StillShot};
use crate::vision::{image_file, Pipeline, PipelineConfig, VisionError};
use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;
use serde_json::{json, Value};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a still could not be kept.
#[derive(Debug, thiserror::Error)]
pub enum StillError {
    /// Writing the still or the sidecar failed.
    #[error("cannot save {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The sidecar beside the photo is not JSON this store wrote.
    #[error("the sidecar {} cannot be read back: {why}", path.display())]
    Sidecar {
        /// The sidecar.
        path: PathBuf,
        /// Why.
        why: String,
    },
}

/// Why a still has no score.
#[derive(Debug, thiserror::Error)]
enum NoScore {
    /// The store was opened without the flight's vision.
    #[error("no vision configured for stills")]
    NoVision,
    /// Vision failed on it.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

/// The photo a still belongs to: where it is, its E and its size in pixels.
#[derive(Debug, Clone)]
pub struct StillFor {
    /// The frame photo.
    pub photo: PathBuf,
    /// Its E.
    pub frame_e: f64,
    /// Its width and height, px.
    pub frame_size: (u32, u32),
}

/// The still's path beside `photo`: `NAME.still.jpg` for `NAME.jpg`.
pub fn still_path(photo: &Path) -> PathBuf {
    let stem = photo
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    photo.with_file_name(format!("{stem}.still.jpg"))
}

/// Writes `bytes` to `path` through a temporary name, fsynced, then renamed.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StillError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let part = path.with_file_name(format!(".{name}.part"));
    let failed = |source| {
        let _ = fs::remove_file(&part);
        StillError::Write {
            path: path.to_path_buf(),
            source,
        }
    };
    let mut f = File::create(&part).map_err(failed)?;
    f.write_all(bytes).map_err(failed)?;
    f.sync_all().map_err(failed)?;
    fs::rename(&part, path).map_err(failed)
}

/// The still's vision: its pipeline, made on the first still (loading the detector
/// takes a while), with the configuration the flight's frames use.
pub struct StillVision {
    cfg: Option<PipelineConfig>,
    pipeline: Option<Pipeline>,
}

impl StillVision {
    /// Vision for stills with `cfg` (None: stills are kept unscored).
    pub fn new(cfg: Option<PipelineConfig>) -> StillVision {
        StillVision {
            cfg,
            pipeline: None,
        }
    }

    /// The still's score report in `shot`'s style at `frame` size, and its own size; or
    /// why there is none.
    fn score(
        &mut self,
        path: &Path,
        shot: &StillShot,
        frame: (u32, u32),
    ) -> Result<(ScoreReport, (u32, u32)), NoScore> {
        let bgr = image_file::decode(path, &shot.still.jpeg)?;
        let size = (bgr.cols() as u32, bgr.rows() as u32);
        let analysed = scaled_to(&bgr, frame)?;
        let pipeline = match &mut self.pipeline {
            Some(p) => p,
            None => {
                let mut cfg = self.cfg.clone().ok_or(NoScore::NoVision)?;
                cfg.background = false;
                self.pipeline.insert(Pipeline::new(cfg)?)
            }
        };
        pipeline.set_circles(shot.style.circles);
        let layout = pipeline.still(&analysed)?.layout();
        let s = score(&layout, &shot.style);
        Ok((ScoreReport::new(&layout, &shot.style.name, s), size))
    }
}

/// `bgr` scaled down (area averaging) to `frame`'s width, its aspect kept; as it is
/// where it is no wider.
fn scaled_to(bgr: &Mat, frame: (u32, u32)) -> Result<Mat, VisionError> {
    let w = bgr.cols().max(1) as f64;
    let s = frame.0 as f64 / w;
    if !(s.is_finite() && s > 0.0 && s < 1.0) {
        return Ok(bgr.clone());
    }
    let mut out = Mat::default();
    imgproc::resize(bgr, &mut out, Size::default(), s, s, imgproc::INTER_AREA)?;
    Ok(out)
}

/// Keeps `shot` beside `photo`: the still written, scored, and the sidecar rewritten.
pub fn keep(
    vision: &mut StillVision,
    photo: &StillFor,
    shot: &StillShot,
) -> Result<StillSaved, StillError> {
    let path = still_path(&photo.photo);
    write_atomic(&path, &shot.still.jpeg)?;
    let scored = vision.score(&path, shot, photo.frame_size);
    let side = photo.photo.with_extension("json");
    let bad = |why: String| StillError::Sidecar {
        path: side.clone(),
        why,
    };
    let text = fs::read(&side).map_err(|e| bad(e.to_string()))?;
    let mut sidecar: Value = serde_json::from_slice(&text).map_err(|e| bad(e.to_string()))?;
    let still = &shot.still;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (report, size, error) = match &scored {
        Ok((r, size)) => (Some(r), Some(*size), None),
        Err(e) => (None, None, Some(e.to_string())),
    };
    let entry = json!({
        "file": name,
        "bytes": still.jpeg.len(),
        "width": size.map(|s| s.0),
        "height": size.map(|s| s.1),
        "image_index": still.image_index,
        "time_utc_us": still.time_utc_us,
        "time_utc": crate::drone::clock::stamp((still.time_utc_us / 1000) as i64),
        "file_url": still.file_url,
        "score": report,
        "score_error": error,
        "frame_E": photo.frame_e,
    });
    let Some(obj) = sidecar.as_object_mut() else {
        return Err(bad("not a JSON object".into()));
    };
    obj.insert("still".into(), entry);
    let json = serde_json::to_vec_pretty(&sidecar).map_err(|e| bad(e.to_string()))?;
    write_atomic(&side, &json)?;
    Ok(StillSaved {
        path,
        bytes: still.jpeg.len() as u64,
        image_index: still.image_index,
        e: report.map(|r| r.score.e),
        frame_e: photo.frame_e,
    })
}
