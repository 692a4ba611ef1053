//! `skyframe bench vision --video FILE [--labels FILE]`: the per-frame pipeline on real
//! footage, timed, and with labels, its precision and recall on the labelled frames.
//!
//! Frames are decoded outside the clock, then handed to the pipeline at the clip's own
//! frame rate, as a camera hands them to the ground station (a frame that overruns its
//! time delays the next); only `Pipeline::process` is timed, run as the ground station
//! runs it (OpenCV single-threaded; Haar's full passes on their own thread, which takes
//! the time the frames leave).
//! Each detector runs the clip twice: at its own resolution, and letterboxed into
//! 1280x720 (scaled to fit, the rest black), the camera resolution the search flies at.
//!
//! The labels file (TOML) holds one `[[frame]]` table per labelled frame: `index` (from
//! 0), and lists of `[x, y, w, h]` boxes in the clip's own pixels: `faces`, `profiles`
//! (side-on) and `ignore` (faces cut by the edge, or too blurred to call). A labelled
//! frame with no boxes has no face. Faces are matched as on the photos
//! (`photos::matches`); recall counts faces at least `photos::MIN_FACE_PX` tall, and
//! smaller labelled faces found are counted apart.

use super::photos::{bad_box, count, matches, rect, MIN_FACE_PX};
use super::vision::{percentile, Latency};
use crate::compose::Rect;
use crate::config::toml_file;
use crate::vision::video_file::VideoFile;
use crate::vision::{Detector, Pipeline, PipelineConfig, VisionError};
use opencv::core::{Mat, Rect as CvRect, Scalar, Size, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// The camera resolution every clip is also run at.
pub(crate) const HD: (i32, i32) = (1280, 720);

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LabelFile {
    frame: Vec<LabelledFrame>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LabelledFrame {
    index: u64,
    #[serde(default)]
    faces: Vec<[f64; 4]>,
    #[serde(default)]
    profiles: Vec<[f64; 4]>,
    #[serde(default)]
    ignore: Vec<[f64; 4]>,
}

/// The faces of one labelled frame.
#[derive(Debug, Clone)]
struct Truth {
    known: Vec<Rect>,
    ignored: Vec<Rect>,
}

/// Reads a labels file: the labelled frames by index. Errors name the file and the fix.
fn load_labels(path: &Path) -> Result<BTreeMap<u64, Truth>, FootageError> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|source| FootageError::LabelsUnread {
        path: path.to_path_buf(),
        source,
    })?;
    let parsed: LabelFile = toml_file::parse(&shown.to_string(), &text)?;
    let mut out = BTreeMap::new();
    for f in parsed.frame {
        if let Some(b) = bad_box([&f.faces, &f.profiles, &f.ignore]) {
            return Err(FootageError::Labels(format!(
                "{shown}: frame {}: the box {b:?} needs a positive width and height",
                f.index
            )));
        }
        let truth = Truth {
            known: f.faces.iter().chain(&f.profiles).map(rect).collect(),
            ignored: f.ignore.iter().map(rect).collect(),
        };
        if out.insert(f.index, truth).is_some() {
            return Err(FootageError::Labels(format!(
                "{shown}: frame {} is labelled twice",
                f.index
            )));
        }
    }
    Ok(out)
}

/// Timing and subjects of one run over the clip.
#[derive(Debug, Clone, Serialize)]
pub struct ClipRun {
    /// Frame width the pipeline saw.
    pub width: u32,
    /// Frame height the pipeline saw.
    pub height: u32,
    /// Frames the pipeline could process per second of its own time (frames over the
    /// time spent in `process`).
    pub fps: f64,
    /// Per-frame latency.
    pub latency_ms: Latency,
    /// Frames with at least one subject.
    pub frames_with_subjects: u64,
    /// Subjects per frame, on average.
    pub mean_subjects: f64,
}

/// Precision and recall on the labelled frames (at the clip's own resolution).
#[derive(Debug, Clone, Serialize)]
pub struct LabelFigures {
    /// Frames labelled.
    pub frames: usize,
    /// Labelled faces at least `MIN_FACE_PX` tall.
    pub labelled: usize,
    /// Of those, found.
    pub found: usize,
    /// Labelled faces under `MIN_FACE_PX`, and of those found.
    pub small: (usize, usize),
    /// Reported faces matching a label.
    pub true_faces: usize,
    /// Reported faces matching none.
    pub false_faces: usize,
    /// true / (true + false).
    pub precision: f64,
    /// found / labelled.
    pub recall: f64,
}

/// One detector on one clip.
#[derive(Debug, Clone, Serialize)]
pub struct FootageReport {
    /// The detector.
    pub detector: Detector,
    /// The file.
    pub video: String,
    /// Frames run.
    pub frames: u64,
    /// The video's own frame rate.
    pub video_fps: f64,
    /// At the clip's own resolution.
    pub native: ClipRun,
    /// Letterboxed into 1280x720.
    pub hd: ClipRun,
    /// Against the labels, when given.
    pub labels: Option<LabelFigures>,
}

/// `frame` scaled to fit `HD` and centred on black.
fn letterbox(frame: &Mat) -> Result<Mat, VisionError> {
    let (w, h) = (frame.cols().max(1) as f64, frame.rows().max(1) as f64);
    let s = (HD.0 as f64 / w).min(HD.1 as f64 / h);
    let size = Size::new((w * s).round() as i32, (h * s).round() as i32);
    let mut scaled = Mat::default();
    let how = if s > 1.0 {
        imgproc::INTER_LINEAR
    } else {
        imgproc::INTER_AREA
    };
    imgproc::resize(frame, &mut scaled, size, 0.0, 0.0, how)?;
    let mut out = Mat::new_rows_cols_with_default(HD.1, HD.0, CV_8UC3, Scalar::all(0.0))?;
    let at = CvRect::new(
        (HD.0 - size.width) / 2,
        (HD.1 - size.height) / 2,
        size.width,
        size.height,
    );
    let mut dst = Mat::roi_mut(&mut out, at)?;
    scaled.copy_to(&mut dst)?;
    Ok(out)
}

/// Runs `cfg`'s pipeline over `frames`, one every `every`; the faces it reported on each.
fn run_clip(
    frames: &[Mat],
    cfg: &PipelineConfig,
    every: Duration,
) -> Result<(ClipRun, Vec<Vec<Rect>>), VisionError> {
    let mut pipeline = Pipeline::new(cfg.clone())?;
    let mut lat = Vec::with_capacity(frames.len());
    let mut faces = Vec::with_capacity(frames.len());
    let (mut width, mut height, mut with, mut subjects) = (0, 0, 0u64, 0usize);
    let start = Instant::now();
    for (i, frame) in frames.iter().enumerate() {
        let due = start + every * i as u32;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let t = Instant::now();
        let seen = pipeline.process(frame)?;
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        (width, height) = (seen.width, seen.height);
        with += u64::from(!seen.subjects.is_empty());
        subjects += seen.subjects.len();
        faces.push(seen.subjects.iter().filter_map(|s| s.face).collect());
    }
    let busy: f64 = lat.iter().sum::<f64>() / 1e3;
    let n = lat.len();
    lat.sort_by(f64::total_cmp);
    Ok((
        ClipRun {
            width,
            height,
            fps: n as f64 / busy.max(1e-9),
            latency_ms: Latency {
                median: percentile(&lat, 0.5),
                p95: percentile(&lat, 0.95),
                p99: percentile(&lat, 0.99),
            },
            frames_with_subjects: with,
            mean_subjects: subjects as f64 / n.max(1) as f64,
        },
        faces,
    ))
}

fn figures(labels: &BTreeMap<u64, Truth>, seen: &[Vec<Rect>]) -> LabelFigures {
    let (mut labelled, mut found, mut tp, mut fp) = (0, 0, 0, 0);
    let (mut small, mut small_found) = (0, 0);
    for (&i, truth) in labels {
        let Some(reported) = seen.get(i as usize) else {
            continue;
        };
        let (l, f, t, x) = count(reported, &truth.known, &truth.ignored);
        labelled += l;
        found += f;
        tp += t;
        fp += x;
        for k in truth.known.iter().filter(|k| k.h < MIN_FACE_PX) {
            small += 1;
            small_found += usize::from(reported.iter().any(|r| matches(r, k)));
        }
    }
    let ratio = |a: usize, b: usize| if b > 0 { a as f64 / b as f64 } else { 1.0 };
    LabelFigures {
        frames: labels.len(),
        labelled,
        found,
        small: (small, small_found),
        true_faces: tp,
        false_faces: fp,
        precision: ratio(tp, tp + fp),
        recall: ratio(found, labelled),
    }
}

/// A bad clip or labels file.
#[derive(Debug, thiserror::Error)]
pub enum FootageError {
    /// The labels file cannot be read.
    #[error(
        "{}: cannot read the labels file; it holds one [[frame]] table per labelled frame: \
         index = 0, faces = [[x, y, w, h], ...]",
        path.display()
    )]
    LabelsUnread {
        /// The labels file.
        path: std::path::PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The labels file is not TOML of the labels' shape.
    #[error(transparent)]
    LabelsFile(#[from] crate::config::ConfigError),
    /// The labels do not make sense, or do not fit the clip.
    #[error("{0}")]
    Labels(String),
    /// The clip could not be run.
    #[error(transparent)]
    Vision(#[from] VisionError),
}

/// Runs each of `cfgs` (one per detector) over every frame of `path`, at its own
/// resolution and at 1280x720, and against `labels` when given.
pub fn run(
    path: &Path,
    labels: Option<&Path>,
    cfgs: &[PipelineConfig],
) -> Result<Vec<FootageReport>, FootageError> {
    crate::vision::use_single_threaded_opencv()?;
    let truth = labels.map(load_labels).transpose()?;
    let mut video = VideoFile::open(path)?;
    let mut frames = Vec::new();
    while let Some(frame) = video.next_frame()? {
        frames.push(frame);
    }
    if let (Some(t), Some(l)) = (&truth, labels) {
        if let Some((&last, _)) = t.iter().next_back() {
            if last as usize >= frames.len() {
                return Err(FootageError::Labels(format!(
                    "{}: frame {last} is labelled, but {} has {} frames (numbered from 0)",
                    l.display(),
                    path.display(),
                    frames.len()
                )));
            }
        }
    }
    let hd: Vec<Mat> = frames.iter().map(letterbox).collect::<Result<_, _>>()?;
    let fps = if video.fps.is_finite() && video.fps > 0.0 {
        video.fps.clamp(1.0, 120.0)
    } else {
        30.0
    };
    let every = Duration::from_secs_f64(1.0 / fps);
    let mut out = Vec::with_capacity(cfgs.len());
    for cfg in cfgs {
        let (native, seen) = run_clip(&frames, cfg, every)?;
        let (hd, _) = run_clip(&hd, cfg, every)?;
        out.push(FootageReport {
            detector: cfg.source_detector(),
            video: path.display().to_string(),
            frames: frames.len() as u64,
            video_fps: video.fps,
            labels: truth.as_ref().map(|t| figures(t, &seen)),
            native,
            hd,
        });
    }
    Ok(out)
}

/// The reports as a table.
pub fn table(reports: &[FootageReport]) -> String {
    let mut out = String::new();
    if let Some(r) = reports.first() {
        out.push_str(&format!(
            "vision on {}: {} frames, {}x{}, {:.1} fps video\n",
            r.video, r.frames, r.native.width, r.native.height, r.video_fps
        ));
    }
    out.push_str(&format!(
        "{:<6} {:>9} {:>7} {:>7} {:>7} {:>7} {:>9} {:>9} {:>7}",
        "", "size", "fps", "median", "p95", "p99", "w/subject", "precision", "recall"
    ));
    for r in reports {
        for (run, labels) in [(&r.native, r.labels.as_ref()), (&r.hd, None)] {
            let (p, rc) = labels.map_or(("-".to_string(), "-".to_string()), |l| {
                (format!("{:.3}", l.precision), format!("{:.3}", l.recall))
            });
            out.push_str(&format!(
                "\n{:<6} {:>9} {:>7.1} {:>7.2} {:>7.2} {:>7.2} {:>9} {:>9} {:>7}",
                r.detector.name(),
                format!("{}x{}", run.width, run.height),
                run.fps,
                run.latency_ms.median,
                run.latency_ms.p95,
                run.latency_ms.p99,
                run.frames_with_subjects,
                p,
                rc
            ));
        }
    }
    for r in reports {
        if let Some(l) = &r.labels {
            out.push_str(&format!(
                "\n{}: {} labelled frames, {} of {} faces >= {MIN_FACE_PX} px found, {} true and {} false reported; {} of {} smaller faces found",
                r.detector.name(),
                l.frames,
                l.found,
                l.labelled,
                l.true_faces,
                l.false_faces,
                l.small.1,
                l.small.0
            ));
        }
    }
    out
}
