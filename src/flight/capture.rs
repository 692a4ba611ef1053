//! Capture is an output: the core puts the frame and its report in its outbox, the
//! driver hands each to the photo sink (the photo queue is one) and tells the core what
//! became of it. The core never writes a file, nor waits on the disk.

use crate::compose::{Layout, Score, ScoreReport, Style};
use crate::drone::{Frame, Still, StillFailure, Telemetry};
use std::path::PathBuf;
use std::time::Duration;

/// One photo taken, with everything its sidecar and EXIF say.
#[derive(Debug, Clone)]
pub struct Capture {
    /// The frame, as the camera gave it.
    pub frame: Frame,
    /// Its score, as the composition report prints it.
    pub report: ScoreReport,
    /// The score itself.
    pub score: Score,
    /// The layout it was scored on.
    pub layout: Layout,
    /// Why it was taken ("converged", "capture key"), for the event log.
    pub why: &'static str,
    /// The style's name.
    pub style: String,
    /// The strategy's name.
    pub strategy: &'static str,
    /// Where its subjects came from.
    pub detector: crate::vision::Detector,
    /// Where the drone was.
    pub pose: crate::drone::Pose,
    /// The newest telemetry.
    pub telemetry: Option<Telemetry>,
    /// The link that took it (`sim:portrait`, `tello 127.0.0.1`).
    pub link: String,
    /// Seconds since take-off.
    pub flight_time_s: f64,
    /// The link's own clock (simulated seconds under the simulator).
    pub link_time_s: f64,
    /// Wall time of the capture, ms since the Unix epoch.
    pub taken_ms: i64,
    /// The ticket of the still the vehicle's camera was asked for with it (None: no
    /// camera, or it could not be asked).
    pub still: Option<u32>,
}

/// A still from the vehicle's camera, come for the photo whose `Capture::still` is
/// `ticket`, to be kept beside it.
#[derive(Debug, Clone)]
pub struct StillShot {
    /// The ticket of the capture it belongs to.
    pub ticket: u32,
    /// The still.
    pub still: Still,
    /// The style its score is given in (the capture's).
    pub style: Style,
}

/// A still kept beside its photo: the file, its size and its own score.
#[derive(Debug, Clone, PartialEq)]
pub struct StillSaved {
    /// The still's path (`NAME.still.jpg` beside `NAME.jpg`).
    pub path: PathBuf,
    /// Its bytes.
    pub bytes: u64,
    /// The camera's index of the image.
    pub image_index: i32,
    /// Its own E, from the still run through the same vision (None where vision found
    /// no score: it could not be decoded or analysed; the sidecar says why).
    pub e: Option<f64>,
    /// The frame photo's E, for comparison.
    pub frame_e: f64,
}

/// What became of a still handed to the photo sink.
#[derive(Debug, Clone, PartialEq)]
pub struct StillKept {
    /// Its ticket.
    pub ticket: u32,
    /// Kept, or why not.
    pub outcome: Result<StillSaved, StillFailure>,
}

/// What became of a photo handed to the photo sink.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Kept, the photo and its sidecar together, at the `tries`-th attempt.
    Saved {
        /// The photo's path (the sidecar is beside it).
        path: PathBuf,
        /// Attempts it took.
        tries: u32,
    },
    /// Not saved (`why`): the sink holds it in memory and tries again.
    Held {
        /// Why the save failed.
        why: String,
    },
    /// Given up on: the flight ended with it still unsaved.
    Lost {
        /// Why the last attempt failed.
        why: String,
        /// Attempts made.
        tries: u32,
    },
}

/// A photo and what became of it.
#[derive(Debug, Clone)]
pub struct Kept {
    /// The photo.
    pub capture: Capture,
    /// What became of it.
    pub outcome: Outcome,
}

/// Where captured photos go. Nothing here waits on the disk, unless the sink was made
/// for a repeatable run (the simulator's clock, where no drone waits).
pub trait PhotoSink: Send {
    /// Takes a photo to keep; a refusal (the queue is full) hands it back with why.
    fn submit(&mut self, capture: Capture) -> Result<(), (Box<Capture>, String)>;
    /// What became of photos since the last call.
    fn outcomes(&mut self) -> Vec<Kept>;
    /// How long the disk has been inside one write, while it is.
    fn busy_for(&self) -> Option<Duration>;
    /// The folder photos go to, for what the operator is told.
    fn folder(&self) -> PathBuf;
    /// The flight is over: waits at most `wait` for the photos still held to get a last
    /// try; what became of them.
    fn close(&mut self, wait: Duration) -> Vec<Kept>;
    /// Takes a still from the vehicle's camera to keep beside its photo; a sink that
    /// keeps none hands it back with why.
    fn submit_still(&mut self, shot: StillShot) -> Result<(), (Box<StillShot>, String)> {
        Err((Box::new(shot), "this photo sink keeps no stills".into()))
    }
    /// What became of stills since the last call (after `close`, of all of them).
    fn still_outcomes(&mut self) -> Vec<StillKept> {
        Vec::new()
    }
}
