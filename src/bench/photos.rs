//! `skyframe bench vision --photos DIR`: precision and recall of face detection on real,
//! hand-labelled photos.
//!
//! DIR holds the photos and `faces.toml`, one `[[photo]]` table per photo: `file`, and
//! lists of `[x, y, w, h]` boxes in the photo's pixels: `faces` (frontal or three-quarter),
//! `profiles` (side-on) and `ignore` (faces cut by the frame edge, which count neither
//! way). A photo with no boxes has no face. Each photo goes through the pipeline as
//! `skyframe score` runs it (`Pipeline::still`). A reported face matches a labelled one
//! when its centre lies inside the labelled box and its height is within half to twice
//! the label's (hand boxes and cascade boxes frame a face differently). Recall counts
//! labelled faces at least `MIN_FACE_PX` tall; a reported face that matches no label is
//! false.

use crate::compose::Rect;
use crate::config::input_file;
use crate::config::toml_file;
use crate::vision::{image_file, Pipeline, PipelineConfig, VisionError};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Labelled faces at least this tall (px) count toward recall: the set holds faces from
/// 20 px up (`small_faces.jpg`), the size of a person 7 m away at 1280x720 and 80 degrees.
pub(crate) const MIN_FACE_PX: f64 = 20.0;

/// The labels file a photo folder must hold.
pub(crate) const LABELS: &str = "faces.toml";

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LabelFile {
    photo: Vec<Labelled>,
}

// The face lists are `bench/footage.rs`'s labels too: each file keeps its own struct,
// since a shared one through `#[serde(flatten)]` would lose `deny_unknown_fields`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Labelled {
    file: String,
    #[serde(default)]
    faces: Vec<[f64; 4]>,
    #[serde(default)]
    profiles: Vec<[f64; 4]>,
    #[serde(default)]
    ignore: Vec<[f64; 4]>,
}

/// What one photo gave.
#[derive(Debug, Clone, Serialize)]
pub struct PhotoResult {
    /// The file, relative to the folder.
    pub file: String,
    /// Labelled faces at least `MIN_FACE_PX` tall.
    pub labelled: usize,
    /// Of those, found.
    pub found: usize,
    /// Reported faces that match no label.
    pub false_faces: usize,
    /// Every reported face, `[x, y, w, h]`.
    pub reported: Vec<[f64; 4]>,
    /// Time in the pipeline, milliseconds.
    pub ms: f64,
}

/// The report of `bench vision --photos DIR --json`.
#[derive(Debug, Clone, Serialize)]
pub struct PhotoReport {
    /// The detector.
    pub detector: crate::vision::Detector,
    /// The folder.
    pub dir: String,
    /// Photos run.
    pub photos: usize,
    /// Labelled faces at least `MIN_FACE_PX` tall.
    pub labelled: usize,
    /// Of those, found.
    pub found: usize,
    /// Reported faces that match a label (of any size).
    pub true_faces: usize,
    /// Reported faces that match no label.
    pub false_faces: usize,
    /// true / (true + false).
    pub precision: f64,
    /// found / labelled.
    pub recall: f64,
    /// Each photo.
    pub each: Vec<PhotoResult>,
}

/// A bad labels file or folder, named with the fix.
#[derive(Debug, thiserror::Error)]
pub enum PhotoSetError {
    /// The folder has no labels file, or it cannot be read or parsed.
    #[error("{0}")]
    Labels(String),
    /// A photo could not be run.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

/// A labelled `[x, y, w, h]` box as a rectangle.
pub fn rect(b: &[f64; 4]) -> Rect {
    Rect::new(b[0], b[1], b[2], b[3])
}

/// The first of the labelled boxes without a finite position and a positive size.
pub(crate) fn bad_box(lists: [&Vec<[f64; 4]>; 3]) -> Option<&[f64; 4]> {
    lists
        .into_iter()
        .flatten()
        .find(|b| !(b.iter().all(|v| v.is_finite()) && b[2] > 0.0 && b[3] > 0.0))
}

/// Whether a reported face `seen` is the labelled face `label`.
pub fn matches(seen: &Rect, label: &Rect) -> bool {
    let c = seen.center();
    c.x >= label.x
        && c.x <= label.x + label.w
        && c.y >= label.y
        && c.y <= label.y + label.h
        && (0.5..=2.0).contains(&(seen.h / label.h))
}

/// Counts a reported face set against the labels of one picture: (labelled faces at least
/// `MIN_FACE_PX` tall, of those found, reported faces matching a label, reported faces
/// matching none). `ignore` boxes count neither way.
pub fn count(reported: &[Rect], known: &[Rect], ignored: &[Rect]) -> (usize, usize, usize, usize) {
    let counted: Vec<&Rect> = known.iter().filter(|k| k.h >= MIN_FACE_PX).collect();
    let found = counted
        .iter()
        .filter(|k| reported.iter().any(|r| matches(r, k)))
        .count();
    let true_faces = reported
        .iter()
        .filter(|r| known.iter().any(|k| matches(r, k)))
        .count();
    let false_faces = reported
        .iter()
        .filter(|r| !known.iter().chain(ignored).any(|k| matches(r, k)))
        .count();
    (counted.len(), found, true_faces, false_faces)
}

fn load_labels(dir: &Path) -> Result<Vec<Labelled>, PhotoSetError> {
    let path = dir.join(LABELS);
    let text = input_file::read_text(&path, input_file::DATA_MAX).map_err(|e| {
        PhotoSetError::Labels(format!(
            "{}: cannot read the labels file ({e}); a photo folder holds `{LABELS}` with one \
             [[photo]] table per photo: file = \"x.jpg\", faces = [[x, y, w, h], ...]",
            path.display()
        ))
    })?;
    let parsed: LabelFile = toml_file::parse(&path.display().to_string(), &text)
        .map_err(|e| PhotoSetError::Labels(e.to_string()))?;
    for (i, p) in parsed.photo.iter().enumerate() {
        if let Some(b) = bad_box([&p.faces, &p.profiles, &p.ignore]) {
            return Err(PhotoSetError::Labels(format!(
                "{}: photo {} ({}): the box {b:?} needs a positive width and height",
                path.display(),
                i + 1,
                p.file
            )));
        }
    }
    Ok(parsed.photo)
}

/// Runs every labelled photo in `dir` through a still pipeline built from `cfg`.
pub fn run(dir: &Path, mut cfg: PipelineConfig) -> Result<PhotoReport, PhotoSetError> {
    let labels = load_labels(dir)?;
    cfg.background = false;
    let mut pipeline = Pipeline::new(cfg)?;
    let mut each = Vec::with_capacity(labels.len());
    for l in &labels {
        let path: PathBuf = dir.join(&l.file);
        let image = image_file::load(&path)?;
        let t = Instant::now();
        let seen = pipeline.still(&image)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let reported: Vec<Rect> = seen.subjects.iter().filter_map(|s| s.face).collect();
        let known: Vec<Rect> = l.faces.iter().chain(&l.profiles).map(rect).collect();
        let ignored: Vec<Rect> = l.ignore.iter().map(rect).collect();
        let (labelled, found, true_faces, false_faces) = count(&reported, &known, &ignored);
        each.push((
            PhotoResult {
                file: l.file.clone(),
                labelled,
                found,
                false_faces,
                reported: reported.iter().map(|r| r.to_array()).collect(),
                ms,
            },
            true_faces,
        ));
    }
    let labelled = each.iter().map(|(p, _)| p.labelled).sum();
    let found = each.iter().map(|(p, _)| p.found).sum();
    let true_faces: usize = each.iter().map(|(_, t)| t).sum();
    let false_faces = each.iter().map(|(p, _)| p.false_faces).sum();
    let ratio = |a: usize, b: usize| if b > 0 { a as f64 / b as f64 } else { 1.0 };
    Ok(PhotoReport {
        detector: pipeline.config().source_detector(),
        dir: dir.display().to_string(),
        photos: each.len(),
        labelled,
        found,
        true_faces,
        false_faces,
        precision: ratio(true_faces, true_faces + false_faces),
        recall: ratio(found, labelled),
        each: each.into_iter().map(|(p, _)| p).collect(),
    })
}

/// The report as a table.
pub fn table(r: &PhotoReport) -> String {
    let mut out = format!(
        "face detection ({}) on {} real photos in {}\n{:<22} {:>8} {:>6} {:>6} {:>8}\n",
        r.detector.name(),
        r.photos,
        r.dir,
        "photo",
        "labelled",
        "found",
        "false",
        "ms"
    );
    for p in &r.each {
        out.push_str(&format!(
            "{:<22} {:>8} {:>6} {:>6} {:>8.1}\n",
            p.file, p.labelled, p.found, p.false_faces, p.ms
        ));
    }
    out.push_str(&format!(
        "precision {:.3} ({} true, {} false)   recall {:.3} ({} of {} faces >= {MIN_FACE_PX} px)",
        r.precision, r.true_faces, r.false_faces, r.recall, r.found, r.labelled
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_match_needs_the_centre_inside_and_a_like_size() {
        let label = Rect::new(100.0, 100.0, 60.0, 60.0);
        assert!(matches(&Rect::new(110.0, 105.0, 50.0, 50.0), &label));
        assert!(!matches(&Rect::new(110.0, 105.0, 20.0, 20.0), &label));
        assert!(!matches(&Rect::new(150.0, 150.0, 60.0, 60.0), &label));
    }
}
