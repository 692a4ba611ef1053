//! The per-frame pipeline: Frame -> Observation. The faces come from the detector the
//! configuration names, scheduled frame by frame as its own module says (`haar.rs`,
//! `yunet/mod.rs`); each face becomes a person (`body.rs`); lines every frame, those
//! wholly inside a subject's box (its own outline) dropped; with the circle target asked
//! for (the validation style) the target is the only subject: no face is looked for.

use super::body::person;
use super::circles::{self, CircleParams};
use super::face::Face;
use super::faces::FaceParams;
use super::haar::HaarFaces;
use super::lines::{self, LineParams};
use super::mat::to_mat;
use super::source::{Detector, MakeSource, SubjectSource};
use super::yunet::{YunetFaces, YunetParams};
use super::{Observation, StageTimings, VisionError};
use crate::compose::Layout;
use crate::drone::Frame;
use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Which detector finds the pipeline's faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceDetectorKind {
    /// The Haar cascades, with tracks between detections (the face's picture, then
    /// CamShift).
    Haar,
    /// The learned YuNet detector.
    Yunet,
}

/// Everything the pipeline can be tuned by.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
    /// Which detector finds faces.
    pub detector: FaceDetectorKind,
    /// The YuNet model file (`--model`); `None` for the one `scripts/setup` installs in
    /// the data folder's `models/`, which the code that sets vision up fills in (this
    /// room does not know the data folder).
    pub model: Option<PathBuf>,
    /// How YuNet runs.
    pub yunet: YunetParams,
    /// The Haar frontal-face cascade file.
    pub cascade: PathBuf,
    /// How the cascade runs.
    pub faces: FaceParams,
    /// How lines are found and merged.
    pub lines: LineParams,
    /// Look for the concentric-circle target (the validation style) with these settings.
    pub circles: Option<CircleParams>,
    /// A full-frame face pass every this many frames while something is tracked.
    pub full_every: u64,
    /// Each track is re-detected around itself every this many frames.
    pub local_every: u64,
    /// While nothing is tracked, a full-frame pass every this many frames (the first on
    /// the first frame with nothing tracked).
    pub search_every: u64,
    /// Consecutive failed re-detections before a track is dropped.
    pub lost_after: u32,
    /// The profile cascade joins every this many full passes that run in line (on the
    /// worker thread, every pass).
    pub profile_every: u64,
    /// While nothing is tracked, every this many full passes that find nobody, the far
    /// pass (`far.rs`) runs.
    pub far_every: u64,
    /// Tracking runs on the frame scaled by this factor.
    pub track_scale: f64,
    /// Run full-frame passes on a worker thread.
    pub background: bool,
}

/// The model's file name, for a configuration whose model nobody placed (its error then
/// names the file).
const MODEL_FILE: &str = "face_detection_yunet_2023mar.onnx";

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            detector: FaceDetectorKind::Haar,
            model: None,
            yunet: YunetParams::default(),
            cascade: super::cascade::default_path(),
            faces: FaceParams::default(),
            lines: LineParams::default(),
            circles: None,
            full_every: 30,
            local_every: 3,
            search_every: 3,
            lost_after: 3,
            profile_every: 3,
            far_every: 3,
            track_scale: 0.5,
            background: true,
        }
    }
}

/// The faces of a stream, from the detector the configuration names.
enum Faces {
    Haar(HaarFaces),
    Yunet(YunetFaces),
}

/// Turns frames into observations, keeping tracks from frame to frame.
pub struct Pipeline {
    cfg: PipelineConfig,
    faces: Faces,
    frame: u64,
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

impl Pipeline {
    /// Loads the detector (the cascades, twice with `background`: one set per thread; or
    /// the YuNet model) and starts empty.
    pub fn new(cfg: PipelineConfig) -> Result<Pipeline, VisionError> {
        let faces = match cfg.detector {
            FaceDetectorKind::Haar => Faces::Haar(HaarFaces::new(&cfg)?),
            FaceDetectorKind::Yunet => {
                let model = cfg
                    .model
                    .clone()
                    .unwrap_or_else(|| PathBuf::from(MODEL_FILE));
                Faces::Yunet(YunetFaces::new(&model, cfg.yunet.clone())?)
            }
        };
        Ok(Pipeline {
            cfg,
            faces,
            frame: 0,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &PipelineConfig {
        &self.cfg
    }

    /// Turns on or off the search for the circle target.
    pub fn set_circles(&mut self, on: bool) {
        self.cfg.circles = on.then(|| self.cfg.circles.clone().unwrap_or_default());
    }

    /// Full-frame passes and windowed re-detections run so far (in line and on the
    /// worker; YuNet's tiles count as full passes).
    pub fn detector_calls(&self) -> (u64, u64) {
        match &self.faces {
            Faces::Haar(h) => h.calls(),
            Faces::Yunet(y) => (y.calls.0 + y.calls.1, y.calls.2),
        }
    }

    /// Haar's windowed side-on looks so far: on the frames' thread, and on their own
    /// thread (with `background` on, all of them). None for YuNet, which has no such look.
    pub fn side_on_looks(&self) -> Option<(u64, u64)> {
        match &self.faces {
            Faces::Haar(h) => Some(h.side_on_looks()),
            Faces::Yunet(_) => None,
        }
    }

    /// Forgets every track (the camera jumped, or a new sequence starts).
    pub fn reset(&mut self) {
        match &mut self.faces {
            Faces::Haar(h) => h.reset(),
            Faces::Yunet(y) => y.reset(),
        }
    }

    /// Scores nothing, remembers nothing: faces, lines and circles of one still image.
    pub fn still(&mut self, bgr: &Mat) -> Result<Observation, VisionError> {
        let start = Instant::now();
        let gray = to_gray(bgr)?;
        let mut t = StageTimings {
            convert_ms: ms(start),
            ..StageTimings::default()
        };
        let s = Instant::now();
        let faces = if self.cfg.circles.is_some() {
            Vec::new()
        } else {
            match &mut self.faces {
                Faces::Haar(h) => h.still(bgr, &gray)?.into_iter().map(Face::boxed).collect(),
                Faces::Yunet(y) => y.still(bgr)?,
            }
        };
        t.faces_ms = ms(s);
        self.finish(bgr, &gray, faces, true, t, start)
    }

    /// Processes the next frame of a stream (BGR, 8 bits per channel).
    pub fn process(&mut self, bgr: &Mat) -> Result<Observation, VisionError> {
        let start = Instant::now();
        self.frame += 1;
        let gray = to_gray(bgr)?;
        if self.cfg.circles.is_some() {
            // The validation run: the target is the only subject, so faces are not
            // looked for (a passer-by must not move the drone off the board).
            match &mut self.faces {
                Faces::Haar(h) => h.stand_by(),
                Faces::Yunet(y) => y.reset(),
            }
            let t = StageTimings {
                convert_ms: ms(start),
                ..StageTimings::default()
            };
            return self.finish(bgr, &gray, Vec::new(), false, t, start);
        }
        let (faces, full_detection, t) = match &mut self.faces {
            Faces::Haar(h) => {
                let ts = self.cfg.track_scale.clamp(0.1, 1.0);
                let mut small = Mat::default();
                imgproc::resize(
                    bgr,
                    &mut small,
                    Size::default(),
                    ts,
                    ts,
                    imgproc::INTER_AREA,
                )?;
                let mut hsv = Mat::default();
                imgproc::cvt_color_def(&small, &mut hsv, imgproc::COLOR_BGR2HSV)?;
                let mut t = StageTimings {
                    convert_ms: ms(start),
                    ..StageTimings::default()
                };
                let s = Instant::now();
                let (faces, full) = h.next(&self.cfg, self.frame, bgr, &gray, &hsv, ts)?;
                t.faces_ms = ms(s);
                (faces.into_iter().map(Face::boxed).collect(), full, t)
            }
            Faces::Yunet(y) => {
                let mut t = StageTimings {
                    convert_ms: ms(start),
                    ..StageTimings::default()
                };
                let s = Instant::now();
                let (faces, full) = y.next(bgr)?;
                t.faces_ms = ms(s);
                (faces, full, t)
            }
        };
        self.finish(bgr, &gray, faces, full_detection, t, start)
    }

    fn finish(
        &mut self,
        bgr: &Mat,
        gray: &Mat,
        faces: Vec<Face>,
        full_detection: bool,
        mut t: StageTimings,
        start: Instant,
    ) -> Result<Observation, VisionError> {
        let (w, h) = (bgr.cols() as f64, bgr.rows() as f64);
        let mut subjects: Vec<_> = faces.iter().filter_map(|f| person(f, w, h)).collect();
        let s = Instant::now();
        let lines = lines::detect(gray, &self.cfg.lines)?;
        t.lines_ms = ms(s);
        if let Some(p) = &self.cfg.circles {
            let s = Instant::now();
            if let Some(target) = circles::detect(gray, p)? {
                subjects.push(target.subject());
            }
            t.circles_ms = ms(s);
        }
        let lines = lines::outside_subjects(lines, &subjects);
        t.total_ms = ms(start);
        Ok(Observation {
            frame: self.frame,
            width: bgr.cols() as u32,
            height: bgr.rows() as u32,
            subjects,
            faces,
            lines,
            full_detection,
            timings: t,
        })
    }
}

impl PipelineConfig {
    /// The detector this configuration finds faces with.
    pub fn source_detector(&self) -> Detector {
        match self.detector {
            FaceDetectorKind::Haar => Detector::Haar,
            FaceDetectorKind::Yunet => Detector::Yunet,
        }
    }

    /// A maker of pipelines on this configuration, for the vision worker.
    pub fn maker(self) -> MakeSource {
        std::sync::Arc::new(move || {
            Ok(Box::new(Pipeline::new(self.clone())?) as Box<dyn SubjectSource>)
        })
    }
}

impl SubjectSource for Pipeline {
    fn detector(&self) -> Detector {
        self.cfg.source_detector()
    }

    fn look(&mut self, frame: &Frame) -> Result<Layout, VisionError> {
        Ok(self.process(&to_mat(frame.image.get())?)?.layout())
    }

    fn set_circles(&mut self, on: bool) {
        Pipeline::set_circles(self, on)
    }

    fn reset(&mut self) {
        Pipeline::reset(self)
    }
}

/// The grey copy every detector works on.
pub fn to_gray(bgr: &Mat) -> Result<Mat, VisionError> {
    let mut gray = Mat::default();
    imgproc::cvt_color_def(bgr, &mut gray, imgproc::COLOR_BGR2GRAY)?;
    Ok(gray)
}
