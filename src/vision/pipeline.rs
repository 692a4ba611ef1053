//! The per-frame pipeline: Frame -> Observation, and when to detect versus track.
//!
//! Scheduling, per frame:
//! - every track takes one CamShift step (cheap: a window around each face);
//! - every `local_every` frames a track is re-detected in a small window around it
//!   (tracks are staggered so they do not all pay on the same frame); a track whose
//!   re-detections fail `lost_after` times in a row is dropped, so a subject that left
//!   is gone within a fraction of a second and not kept forever;
//! - while nothing is tracked, a full down-scaled cascade pass runs in line every
//!   `search_every` frames, the first at once (there is nothing else to do until a
//!   face is found, and a pass costs more than a frame's time). The profile cascade
//!   joins every `profile_every`-th pass that runs in line, and every pass on the worker.
//!   When such a pass finds nobody, every `far_every`-th time the far pass looks for
//!   people too far for the frontal cascade (`far.rs`);
//! - while tracking, a full pass every `full_every` frames looks for new faces. With
//!   `background` on it runs on its own thread on a copy of the newest frame and joins
//!   when ready, so no frame waits for it; with it off (for repeatable simulated
//!   flights) it runs in line. A new face must be found again around where it was seen,
//!   on the current frame, before it becomes a track;
//! - lines every frame; lines wholly inside a subject's box (its own outline) are
//!   dropped;
//! - with the circle target asked for (the validation style) the target is the only
//!   subject: no face pass runs and nothing is tracked.

use super::body::person_from_face;
use super::circles::{self, CircleParams};
use super::faces::{on_face, Around, FaceDetector, FaceParams};
use super::lines::{self, LineParams};
use super::tracker::Track;
use super::{Observation, StageTimings, VisionError};
use crate::compose::Rect;
use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;
use std::time::Instant;

/// Everything the pipeline can be tuned by.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineConfig {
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

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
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

type Found = Result<Vec<Rect>, String>;

/// The full-frame cascade on its own thread, fed one frame at a time.
struct Background {
    requests: Option<Sender<(Mat, Mat)>>,
    results: Receiver<Found>,
    busy: bool,
    /// The pending pass ran on footage from before a `reset`: throw its result away.
    stale: bool,
    worker: Option<JoinHandle<()>>,
}

impl Background {
    fn start(cfg: &PipelineConfig) -> Result<Background, VisionError> {
        let mut detector = FaceDetector::new(&cfg.cascade, cfg.faces.clone())?;
        let (req_tx, req_rx) = mpsc::channel::<(Mat, Mat)>();
        let (res_tx, res_rx) = mpsc::channel::<Found>();
        let worker = std::thread::Builder::new()
            .name("vision-detect".into())
            .spawn(move || {
                for (bgr, gray) in req_rx {
                    let found = detector
                        .detect(&bgr, &gray, true, &[])
                        .map_err(|e| e.to_string());
                    if res_tx.send(found).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| VisionError::Image {
                path: PathBuf::from("<vision worker>"),
                why: format!("cannot start the detection thread: {e}"),
            })?;
        Ok(Background {
            requests: Some(req_tx),
            results: res_rx,
            busy: false,
            stale: false,
            worker: Some(worker),
        })
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        self.requests.take();
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

/// Turns frames into observations, keeping tracks from frame to frame.
pub struct Pipeline {
    cfg: PipelineConfig,
    detector: FaceDetector,
    background: Option<Background>,
    tracks: Vec<Track>,
    next_id: u64,
    frame: u64,
    /// Full passes run in line so far (the profile cascade joins some of them).
    inline_passes: u64,
    /// In-line passes that found nobody while nothing was tracked (the far pass joins
    /// some of them).
    empty_passes: u64,
    /// Frames in a row with nothing tracked, before this one.
    searching_frames: u64,
    /// Full-frame passes that ran on the worker thread.
    pub background_calls: u64,
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

impl Pipeline {
    /// Loads the cascade (twice with `background`: one per thread) and starts empty.
    pub fn new(cfg: PipelineConfig) -> Result<Pipeline, VisionError> {
        let detector = FaceDetector::new(&cfg.cascade, cfg.faces.clone())?;
        let background = if cfg.background {
            Some(Background::start(&cfg)?)
        } else {
            None
        };
        Ok(Pipeline {
            cfg,
            detector,
            background,
            tracks: Vec::new(),
            next_id: 1,
            frame: 0,
            inline_passes: 0,
            empty_passes: 0,
            searching_frames: 0,
            background_calls: 0,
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

    /// Full-frame passes and windowed re-detections run so far (in line and on the worker).
    pub fn detector_calls(&self) -> (u64, u64) {
        (
            self.detector.full_calls + self.background_calls,
            self.detector.local_calls,
        )
    }

    /// Forgets every track (the camera jumped, or a new sequence starts).
    pub fn reset(&mut self) {
        self.tracks.clear();
        self.searching_frames = 0;
        if let Some(bg) = &mut self.background {
            bg.stale = bg.busy;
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
            self.detector.detect(bgr, &gray, true, &[])?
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
            self.tracks.clear();
            self.searching_frames = 0;
            let t = StageTimings {
                convert_ms: ms(start),
                ..StageTimings::default()
            };
            return self.finish(bgr, &gray, Vec::new(), false, t, start);
        }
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
        for track in &mut self.tracks {
            track.follow(&hsv, ts)?;
        }
        t.track_ms = ms(s);

        let s = Instant::now();
        let every = self.cfg.local_every.max(1);
        let frame = self.frame;
        let lost_after = self.cfg.lost_after;
        let mut kept = Vec::with_capacity(self.tracks.len());
        for mut track in std::mem::take(&mut self.tracks) {
            if (frame + track.id).is_multiple_of(every) {
                // A face missed frontally once may have turned: look side-on as well.
                let side_on = track.missed > 0;
                let found =
                    self.detector
                        .detect_around(&gray, track.face, side_on, Around::Followed)?;
                match found {
                    Some(face) => track.confirm(face, &hsv, ts)?,
                    None => track.missed += 1,
                }
            }
            if track.missed < lost_after {
                kept.push(track);
            }
        }
        self.tracks = kept;

        // With nothing tracked there is nothing else to do: look for faces in line, every
        // `search_every` frames. While tracking, look for new faces every `full_every`
        // frames, on the worker if any.
        let searching = self.tracks.is_empty();
        let due = if searching {
            self.searching_frames
                .is_multiple_of(self.cfg.search_every.max(1))
        } else {
            frame % self.cfg.full_every.max(1) == 1
        };
        self.searching_frames = if searching {
            self.searching_frames + 1
        } else {
            0
        };
        let mut full = None;
        // Whether `full` ran on this very frame (in line) rather than on an older one.
        let mut fresh = false;
        match &mut self.background {
            Some(bg) if !searching => {
                if bg.busy {
                    if let Ok(found) = bg.results.try_recv() {
                        bg.busy = false;
                        self.background_calls += 1;
                        let found = found.map_err(|why| VisionError::Image {
                            path: PathBuf::from("<vision worker>"),
                            why,
                        })?;
                        if !std::mem::take(&mut bg.stale) {
                            full = Some(found);
                        }
                    }
                }
                if due && !bg.busy {
                    if let Some(tx) = &bg.requests {
                        bg.busy = tx.send((bgr.try_clone()?, gray.try_clone()?)).is_ok();
                    }
                }
            }
            _ if due => {
                // The side-on pass costs about as much as the frontal: it joins every
                // `profile_every`-th full pass that runs in line.
                let profiles = self
                    .inline_passes
                    .is_multiple_of(self.cfg.profile_every.max(1));
                self.inline_passes += 1;
                let tracked: Vec<Rect> = self.tracks.iter().map(|k| k.face).collect();
                let mut found = self.detector.detect(bgr, &gray, profiles, &tracked)?;
                if searching && found.is_empty() {
                    // Nobody near: every `far_every`-th such frame, look for people
                    // too far for the frontal cascade, through their upper body.
                    if self.empty_passes.is_multiple_of(self.cfg.far_every.max(1)) {
                        found = self.detector.detect_far(&gray)?;
                    }
                    self.empty_passes += 1;
                }
                fresh = true;
                full = Some(found)
            }
            _ => {}
        }
        let full_detection = full.is_some();
        if let Some(found) = full {
            self.adopt(found, fresh, &gray, &hsv, ts)?;
        }
        t.faces_ms = ms(s);
        let faces: Vec<Rect> = self.tracks.iter().map(|k| k.face).collect();
        self.finish(bgr, &gray, faces, full_detection, t, start)
    }

    /// Matches full-frame detections to tracks: a face already tracked is left alone,
    /// the rest start new tracks. A face from a pass on an older frame (the worker's),
    /// or one no second look has checked (the eye check off), must first be found again
    /// on the current frame; a face from this frame's own pass has had its second look.
    fn adopt(
        &mut self,
        found: Vec<Rect>,
        fresh: bool,
        gray: &Mat,
        hsv: &Mat,
        ts: f64,
    ) -> Result<(), VisionError> {
        for face in found {
            let hit = self.tracks.iter().find(|k| on_face(&face, &k.face));
            match hit {
                // Already followed (and re-detected on fresh frames): a full pass, which
                // may have run on an older frame, does not move it.
                Some(_) => {}
                None => {
                    // A new face must be seen again, here and now, before it counts: this
                    // drops one-off false detections and corrects a detection that ran on
                    // an older frame.
                    let now = if fresh && self.cfg.faces.verify_eyes {
                        Some(face)
                    } else {
                        self.detector
                            .detect_around(gray, face, true, Around::Found)?
                    };
                    if let Some(now) = now {
                        let mut track = Track::new(self.next_id, now, hsv, ts)?;
                        track.confirmations += 1;
                        self.tracks.push(track);
                        self.next_id += 1;
                    }
                }
            }
        }
        // Two tracks that slid onto one face: keep the older.
        let mut unique: Vec<Track> = Vec::with_capacity(self.tracks.len());
        for track in std::mem::take(&mut self.tracks) {
            if !unique.iter().any(|u| u.face.iou(&track.face) > 0.4) {
                unique.push(track);
            }
        }
        self.tracks = unique;
        Ok(())
    }

    fn finish(
        &mut self,
        bgr: &Mat,
        gray: &Mat,
        faces: Vec<Rect>,
        full_detection: bool,
        mut t: StageTimings,
        start: Instant,
    ) -> Result<Observation, VisionError> {
        let (w, h) = (bgr.cols() as f64, bgr.rows() as f64);
        let mut subjects: Vec<_> = faces
            .into_iter()
            .filter_map(|f| person_from_face(f, w, h))
            .collect();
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
            lines,
            full_detection,
            timings: t,
        })
    }
}

/// The grey copy every detector works on.
pub fn to_gray(bgr: &Mat) -> Result<Mat, VisionError> {
    let mut gray = Mat::default();
    imgproc::cvt_color_def(bgr, &mut gray, imgproc::COLOR_BGR2GRAY)?;
    Ok(gray)
}
