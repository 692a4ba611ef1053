//! The recording format, version 1 (docs/recording-format.md): a folder holding
//! `recording.json` (what was flown), `events.jsonl` (one timestamped JSON object per
//! line, appended) and `frames/NNNNNN.jpg`.

use crate::compose::{Layout, Score};
use crate::drone::{Stick, Telemetry};
use crate::flight::{Event, Mode, Phase};
use serde::{Deserialize, Serialize};

/// The `format` value of `recording.json`.
pub(crate) const FORMAT: &str = "skyframe-recording";
/// The version this build writes, and the newest it reads fully.
pub(crate) const VERSION: u32 = 1;
/// The header file.
pub const HEADER_FILE: &str = "recording.json";
/// The line file.
pub const LINES_FILE: &str = "events.jsonl";
/// The frames folder.
pub(crate) const FRAMES_DIR: &str = "frames";

/// `recording.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always `skyframe-recording`.
    pub format: String,
    /// The format version.
    pub version: u32,
    /// UTC wall time when recording started.
    pub started: String,
    /// The link, as the status bar names it.
    pub link: String,
    /// The style at the start.
    pub style: String,
    /// The strategy at the start.
    pub strategy: String,
    /// Seconds between two recorded frames, at least.
    pub frame_every_s: f64,
}

/// One line of `events.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Line {
    /// Every control tick: what the core did.
    Tick {
        /// Flight seconds.
        t: f64,
        /// Mode.
        mode: Mode,
        /// Phase.
        phase: Phase,
        /// The stick sent.
        stick: Stick,
        /// The newest telemetry.
        telemetry: Option<Telemetry>,
    },
    /// A frame's observation and score, as the flight computed them.
    Observation {
        /// Flight seconds.
        t: f64,
        /// The frame's number.
        frame: u64,
        /// The style it was scored with.
        style: String,
        /// Subjects and lines.
        layout: Layout,
        /// The score.
        score: Score,
    },
    /// A frame kept in `frames/` (written before this line).
    Frame {
        /// Flight seconds.
        t: f64,
        /// The frame's number.
        frame: u64,
        /// Its file, relative to the recording.
        file: String,
    },
    /// An event of the log (photos taken, link events, mode changes, warnings).
    Event {
        /// The event (its own `t` is flight seconds).
        event: Event,
    },
    /// An intent the core was given.
    Intent {
        /// Flight seconds.
        t: f64,
        /// What was asked, in words.
        intent: String,
    },
}

impl Line {
    /// Flight seconds of the line.
    pub fn t(&self) -> f64 {
        match self {
            Line::Tick { t, .. }
            | Line::Observation { t, .. }
            | Line::Frame { t, .. }
            | Line::Intent { t, .. } => *t,
            Line::Event { event } => event.t,
        }
    }
}
