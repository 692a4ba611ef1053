//! Capture is an output: the core puts the frame and its report in its outbox, the
//! driver hands each to the photo sink (the photo store is one) and tells the core where
//! it went. The core never writes a file, nor calls the store.

use crate::compose::{Layout, Score, ScoreReport};
use crate::drone::{Frame, Telemetry};
use std::path::PathBuf;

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
}

/// A failure to keep a photo, in the sink's own words.
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// Where captured photos go.
pub trait PhotoSink: Send {
    /// Keeps one capture; where it was kept.
    fn keep(&mut self, capture: &Capture) -> Result<PathBuf, SinkError>;
}
