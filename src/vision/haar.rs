//! The Haar pipeline's faces, frame by frame: the cascades (`faces.rs`, `far.rs`) and
//! tracks (`tracker.rs`), scheduled so that no frame waits for a full pass.
//!
//! Per frame:
//! - every track follows its face one step (cheap: a window around each face);
//! - every `local_every` frames a track is re-detected in a small window around it
//!   (tracks are staggered so they do not all pay on the same frame); a track whose
//!   re-detections fail `lost_after` times in a row is dropped; a frontal miss looks
//!   side-on, with `background` on on a thread of its own (`side_looks.rs`);
//! - full passes (frontal, profiles, and the far pass when a search pass found nobody):
//!   with `background` on, every one runs on its own thread on a copy of the newest
//!   frame and joins when ready, so no frame waits for one, searching or tracking; a
//!   face it found must be found again around where it was, on the current frame, before
//!   it becomes a track. With `background` off (repeatable simulated flights) they run
//!   in line: while nothing is tracked every `search_every` frames (the first at once),
//!   the profile cascade on every `profile_every`-th, the far pass on every
//!   `far_every`-th that found nobody; while tracking, every `full_every` frames.

use super::faces::{on_face, Around, FaceDetector};
use super::side_looks::{Purpose, SideLooks};
use super::tracker::Track;
use super::{PipelineConfig, VisionError};
use crate::compose::Rect;
use opencv::core::Mat;
use opencv::prelude::*;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

/// Faces a full pass found, each with whether it had its second look (the eye check).
type Found = Result<Vec<(Rect, bool)>, VisionError>;

/// A face the worker found on an older frame, and not found again around where it was on
/// the current one, still becomes a track when it had the eye check and its frame is at
/// most this many frames old (a cartoon's or a blurred face the windowed cascade misses
/// is otherwise never followed; the track's own re-detections decide on it from then on).
const CHECKED_STALE_FRAMES: u64 = 15;

/// A followed face whose side-on look is out keeps its misses for at most this many
/// frames (on a machine too busy to answer, the track's own looks decide again).
const SIDE_LOOK_WAIT_FRAMES: u64 = 18;

/// How much nicer than the thread that starts it the detection thread runs: on a core it
/// shares with the per-frame work, a frame that comes in takes the core at once (the
/// frame thread sleeps between frames, so the scheduler puts it first), while the passes
/// still get a third of the core when both want it, and all that the frames leave.
const NICER_BY: i32 = 5;

/// Makes the calling thread `NICER_BY` nicer than it is (at most 19).
pub(super) fn lower_priority() {
    // SAFETY: getpriority, setpriority and gettid take plain integers and touch no
    // memory of ours.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        let now = libc::getpriority(libc::PRIO_PROCESS, tid);
        libc::setpriority(libc::PRIO_PROCESS, tid, (now + NICER_BY).min(19));
    }
}

/// A full pass asked of the detection thread: the frame, its grey copy, and whether
/// nothing is tracked (a pass that then finds nobody may be followed by the far pass).
struct Ask {
    bgr: Mat,
    gray: Mat,
    searching: bool,
    /// The frame's number.
    frame: u64,
}

/// The full-frame cascades on their own thread, fed one frame at a time.
struct Background {
    requests: Option<Sender<Ask>>,
    results: Receiver<Found>,
    busy: bool,
    /// The pending pass ran on footage from before a `reset`: throw its result away.
    stale: bool,
    /// The frame the pending pass runs on.
    asked_at: u64,
    worker: Option<JoinHandle<()>>,
}

impl Background {
    fn start(cfg: &PipelineConfig) -> Result<Background, VisionError> {
        let mut detector = FaceDetector::new(&cfg.cascade, cfg.faces.clone())?;
        let far_every = cfg.far_every.max(1);
        let (req_tx, req_rx) = mpsc::channel::<Ask>();
        let (res_tx, res_rx) = mpsc::channel::<Found>();
        let worker = std::thread::Builder::new()
            .name("vision-detect".into())
            .spawn(move || {
                lower_priority();
                let mut empty = 0u64;
                for ask in req_rx {
                    let mut found = detector.detect_checked(&ask.bgr, &ask.gray, true, &[]);
                    if let Ok(f) = &found {
                        if ask.searching && f.is_empty() {
                            if empty.is_multiple_of(far_every) {
                                found = detector
                                    .detect_far(&ask.gray)
                                    .map(|f| f.into_iter().map(|r| (r, false)).collect());
                            }
                            empty += 1;
                        }
                    }
                    if res_tx.send(found).is_err() {
                        break;
                    }
                }
            })
            .map_err(|source| VisionError::Spawn {
                thread: "detection",
                source,
            })?;
        Ok(Background {
            requests: Some(req_tx),
            results: res_rx,
            busy: false,
            stale: false,
            asked_at: 0,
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

/// The Haar faces of a stream.
pub(crate) struct HaarFaces {
    detector: FaceDetector,
    background: Option<Background>,
    /// With `background` on: the side-on looks, off the frames' thread.
    side: Option<SideLooks>,
    tracks: Vec<Track>,
    next_id: u64,
    /// Full passes run in line so far (the profile cascade joins some of them).
    inline_passes: u64,
    /// In-line passes that found nobody while nothing was tracked (the far pass joins
    /// some of them).
    empty_passes: u64,
    /// Frames in a row with nothing tracked, before this one.
    searching_frames: u64,
    /// Full-frame passes that ran on the worker thread.
    background_calls: u64,
}

impl HaarFaces {
    /// Loads the cascades (twice with `background`: one set per thread).
    pub fn new(cfg: &PipelineConfig) -> Result<HaarFaces, VisionError> {
        Ok(HaarFaces {
            detector: FaceDetector::new(&cfg.cascade, cfg.faces.clone())?,
            background: if cfg.background {
                Some(Background::start(cfg)?)
            } else {
                None
            },
            side: if cfg.background {
                Some(SideLooks::start(cfg)?)
            } else {
                None
            },
            tracks: Vec::new(),
            next_id: 1,
            inline_passes: 0,
            empty_passes: 0,
            searching_frames: 0,
            background_calls: 0,
        })
    }

    /// Full-frame passes and windowed re-detections run so far (in line and on the worker).
    pub fn calls(&self) -> (u64, u64) {
        (
            self.detector.full_calls + self.background_calls,
            self.detector.local_calls,
        )
    }

    /// Side-on looks around faces so far: on the frames' thread, and on their own.
    pub fn side_on_looks(&self) -> (u64, u64) {
        (
            self.detector.profile_calls,
            self.side.as_ref().map_or(0, |s| s.calls),
        )
    }

    /// Forgets every track.
    pub fn reset(&mut self) {
        self.tracks.clear();
        if let Some(side) = &mut self.side {
            side.forget();
        }
        self.searching_frames = 0;
        if let Some(bg) = &mut self.background {
            bg.stale = bg.busy;
        }
    }

    /// Every face of one still image.
    pub fn still(&mut self, bgr: &Mat, gray: &Mat) -> Result<Vec<Rect>, VisionError> {
        self.detector.detect(bgr, gray, true, &[])
    }

    /// The faces of frame number `frame` of a stream (`hsv` is the frame scaled by `ts`,
    /// for tracking), and whether a full pass finished on it.
    pub fn next(
        &mut self,
        cfg: &PipelineConfig,
        frame: u64,
        bgr: &Mat,
        gray: &Mat,
        hsv: &Mat,
        ts: f64,
    ) -> Result<(Vec<Rect>, bool), VisionError> {
        self.take_side_answers(hsv, ts)?;
        for track in &mut self.tracks {
            track.follow(hsv, ts)?;
        }
        let every = cfg.local_every.max(1);
        let lost_after = cfg.lost_after;
        let mut kept = Vec::with_capacity(self.tracks.len());
        for mut track in std::mem::take(&mut self.tracks) {
            if (frame + track.id).is_multiple_of(every) {
                self.look_again(&mut track, gray, hsv, ts, frame)?;
            }
            if track.missed < lost_after {
                kept.push(track);
            }
        }
        self.tracks = kept;

        let searching = self.tracks.is_empty();
        let due = if searching {
            self.searching_frames
                .is_multiple_of(cfg.search_every.max(1))
        } else {
            frame % cfg.full_every.max(1) == 1
        };
        self.searching_frames = if searching {
            self.searching_frames + 1
        } else {
            0
        };
        let mut full = None;
        // How many frames before this one `full` ran on (0: in line, on this one).
        let mut age = 0;
        match &mut self.background {
            Some(bg) => {
                if bg.busy {
                    if let Ok(found) = bg.results.try_recv() {
                        bg.busy = false;
                        self.background_calls += 1;
                        let found = found.map_err(|e| VisionError::Thread {
                            thread: "detection",
                            source: Box::new(e),
                        })?;
                        if !std::mem::take(&mut bg.stale) {
                            age = frame - bg.asked_at;
                            full = Some(found);
                        }
                    }
                }
                // Searching, the thread is kept busy: a pass starts as soon as the last
                // has ended. Tracking, one every `full_every` frames.
                if (searching || due) && !bg.busy {
                    if let Some(tx) = &bg.requests {
                        let ask = Ask {
                            bgr: bgr.try_clone()?,
                            gray: gray.try_clone()?,
                            searching,
                            frame,
                        };
                        bg.asked_at = ask.frame;
                        bg.busy = tx.send(ask).is_ok();
                    }
                }
            }
            None if due => {
                // The side-on pass costs about as much as the frontal: it joins every
                // `profile_every`-th full pass that runs in line.
                let profiles = self.inline_passes.is_multiple_of(cfg.profile_every.max(1));
                self.inline_passes += 1;
                let tracked: Vec<Rect> = self.tracks.iter().map(|k| k.face).collect();
                let mut found = self
                    .detector
                    .detect_checked(bgr, gray, profiles, &tracked)?;
                if searching && found.is_empty() {
                    // Nobody near: every `far_every`-th such frame, look for people
                    // too far for the frontal cascade, through their upper body.
                    if self.empty_passes.is_multiple_of(cfg.far_every.max(1)) {
                        found = self
                            .detector
                            .detect_far(gray)?
                            .into_iter()
                            .map(|r| (r, false))
                            .collect();
                    }
                    self.empty_passes += 1;
                }
                full = Some(found)
            }
            None => {}
        }
        let full_detection = full.is_some();
        if let Some(found) = full {
            self.adopt(found, age, cfg.faces.verify_eyes, gray, hsv, ts, frame)?;
        }
        Ok((self.tracks.iter().map(|k| k.face).collect(), full_detection))
    }

    /// Re-detects `track` around where it is followed. Frontal first; a miss looks
    /// side-on (the head may have turned): in line, or with `background` on, on the
    /// side-on thread, the track keeping its misses while the look is out.
    fn look_again(
        &mut self,
        track: &mut Track,
        gray: &Mat,
        hsv: &Mat,
        ts: f64,
        frame: u64,
    ) -> Result<(), VisionError> {
        let Some(side) = &mut self.side else {
            // In line: side-on only after a first miss (it costs more than a frame).
            let side_on = track.missed > 0;
            let found = self
                .detector
                .detect_around(gray, track.face, side_on, Around::Followed)?;
            match found {
                Some(face) => track.confirm(face, hsv, ts)?,
                None => track.missed += 1,
            }
            return Ok(());
        };
        let purpose = Purpose::Track(track.id);
        if side
            .out_since(purpose)
            .is_some_and(|asked| frame - asked <= SIDE_LOOK_WAIT_FRAMES)
        {
            return Ok(());
        }
        let found = self
            .detector
            .detect_around(gray, track.face, false, Around::Followed)?;
        match found {
            Some(face) => track.confirm(face, hsv, ts)?,
            None => {
                track.missed += 1;
                if side.out_since(purpose).is_none() {
                    side.ask(gray, track.face, purpose, frame)?;
                }
            }
        }
        Ok(())
    }

    /// Applies the side-on looks answered since the last frame: a followed face seen
    /// side-on has its misses forgiven (its box stays where the track has it now); a full
    /// pass's face seen side-on becomes a track.
    fn take_side_answers(&mut self, hsv: &Mat, ts: f64) -> Result<(), VisionError> {
        let Some(side) = &mut self.side else {
            return Ok(());
        };
        for answer in side.answers()? {
            let Some(face) = answer.found else {
                continue;
            };
            match answer.purpose {
                Purpose::Track(id) => {
                    if let Some(track) = self.tracks.iter_mut().find(|k| k.id == id) {
                        track.missed = 0;
                        track.confirmations += 1;
                    }
                }
                Purpose::Candidate => {
                    if !self.tracks.iter().any(|k| on_face(&face, &k.face)) {
                        let mut track = Track::new(self.next_id, face, hsv, ts)?;
                        track.confirmations += 1;
                        self.tracks.push(track);
                        self.next_id += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// Forgets the tracks and the search (the circle target is looked for instead).
    pub fn stand_by(&mut self) {
        self.tracks.clear();
        self.searching_frames = 0;
    }

    /// Matches full-frame detections to tracks: a face already tracked is left alone,
    /// the rest start new tracks. A face from this frame's own pass (`age` 0) becomes a
    /// track at once when the pass had the eye check on (`verified`: its frontal faces
    /// had their second look, and its profiles and far faces are rare enough); any other
    /// must first be found again on the current frame, or, from a recent frame
    /// (`CHECKED_STALE_FRAMES`), have had the eye check itself.
    #[allow(clippy::too_many_arguments)]
    fn adopt(
        &mut self,
        found: Vec<(Rect, bool)>,
        age: u64,
        verified: bool,
        gray: &Mat,
        hsv: &Mat,
        ts: f64,
        frame: u64,
    ) -> Result<(), VisionError> {
        for (face, checked) in found {
            let hit = self.tracks.iter().find(|k| on_face(&face, &k.face));
            match hit {
                // Already followed (and re-detected on fresh frames): a full pass, which
                // may have run on an older frame, does not move it.
                Some(_) => {}
                None => {
                    // A new face must be seen again, here and now, before it counts: this
                    // drops one-off false detections and corrects a detection that ran on
                    // an older frame.
                    let side_on = self.side.is_none();
                    let now = if age == 0 && verified {
                        Some(face)
                    } else {
                        self.detector
                            .detect_around(gray, face, side_on, Around::Found)?
                            .or_else(|| (checked && age <= CHECKED_STALE_FRAMES).then_some(face))
                    };
                    if let (None, Some(side)) = (now, &mut self.side) {
                        // Perhaps side-on: its own thread looks, and the answer makes
                        // the track (`take_side_answers`).
                        side.ask(gray, face, Purpose::Candidate, frame)?;
                    }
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
}
