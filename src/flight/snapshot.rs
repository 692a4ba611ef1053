//! Everything the screen shows, published by the flight core after every tick.

use super::viewfinder::BestView;
use super::{Event, Mode, Phase};
use crate::compose::{Layout, Score, Target};
use crate::config::settings::StrategyKind;
use crate::drone::Pose;
use crate::drone::{Pixels, Stick, Telemetry};
use crate::finder::coach::Advice;
use crate::finder::StrategyDisplay;
use std::path::PathBuf;
use std::sync::Arc;

/// The flight core's state after one tick.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// Flight seconds.
    pub t: f64,
    /// Control ticks so far.
    pub ticks: u64,
    /// The link, as the status bar names it.
    pub link: String,
    /// The profile flown with.
    pub profile: String,
    /// The mode.
    pub mode: Mode,
    /// The view finder's phase.
    pub phase: Phase,
    /// The newest telemetry.
    pub telemetry: Option<Telemetry>,
    /// The newest observation's geometry.
    pub layout: Option<Layout>,
    /// Its score.
    pub score: Score,
    /// The active style's name.
    pub style: String,
    /// The active strategy.
    pub strategy: StrategyKind,
    /// Where subjects come from (none on a replay of a recording made before it was kept).
    pub detector: Option<crate::vision::Detector>,
    /// The strategy's state.
    pub display: StrategyDisplay,
    /// The stick sent this tick.
    pub stick: Stick,
    /// The last photo saved.
    pub last_photo: Option<PathBuf>,
    /// The first photo saved: when (flight seconds) and where.
    pub first_photo: Option<(f64, PathBuf)>,
    /// Photos saved this flight.
    pub photos: usize,
    /// Photos taken this flight (saved, or still being saved, or lost).
    pub shots: usize,
    /// The score and layout of the last photo taken.
    pub captured: Option<(Score, Layout)>,
    /// The best view of the current search.
    pub best: Option<BestView>,
    /// When auto view finding last started, flight seconds.
    pub auto_started: Option<f64>,
    /// Metres flown.
    pub path_m: f64,
    /// The events a reader has taken from the event log's stream for the screen (the
    /// core publishes none here: every reader reads the stream itself, whole; a replay
    /// fills in those up to its time).
    pub events: Vec<Event>,
    /// Events logged since the core started.
    pub events_total: usize,
    /// The recording's folder, while the flight is recorded.
    pub recording: Option<String>,
    /// The newest frame: its number and pixels.
    pub frame: Option<(u64, Pixels)>,
    /// The pose estimate.
    pub pose: Pose,
    /// Where the drone took off, if it has.
    pub home: Option<[f64; 3]>,
    /// The search's convergence threshold on E.
    pub tau: f64,
    /// Seconds since take-off while in the air, else 0.
    pub flight_time_s: f64,
    /// After the operator was lost: seconds until the drone lands by itself.
    pub operator_lost_landing_in: Option<f64>,
    /// The battery's warning and landing thresholds, percent (the profile's).
    pub battery_thresholds: [f64; 2],
    /// Seconds of flight left until the battery reaches the landing threshold, at its
    /// rate of drain over the last minute in the air (none until it has one).
    pub battery_left_s: Option<f64>,
    /// Auto view finding was asked for during the take-off climb: it starts at the
    /// first steady hover.
    pub auto_queued: bool,
    /// Where the active style wants its subjects (the preview's target mark).
    pub target: Target,
    /// Where the drone may fly (none on a replay).
    pub fence: Option<crate::drone::Fence>,
    /// The newest frame's subjects on the ground, (east, north) m, placed along their
    /// bearing at the distance their size gives.
    pub placed: Arc<[[f64; 2]]>,
    /// Whether coaching is on.
    pub coaching: bool,
    /// The view finder's advice, while coaching is on and the operator flies by hand.
    pub advice: Option<Arc<Advice>>,
    /// The camera's gimbal tilt, where the vehicle reports a gimbal.
    pub tilt: Option<TiltShown>,
}

/// The gimbal's tilt as the Search panel shows it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TiltShown {
    /// The pitch last asked of it, degrees, positive up.
    pub asked_deg: Option<f64>,
    /// The pitch it reports, degrees, positive up.
    pub pitch_deg: Option<f64>,
    /// Whether it answers (else the servo places the view by throttle only).
    pub answering: bool,
}

impl Snapshot {
    /// Horizontal distance from the take-off point, m.
    pub fn distance_from_home(&self) -> Option<f64> {
        self.home
            .map(|h| (self.pose.x - h[0]).hypot(self.pose.y - h[1]))
    }
}
