//! Headless flights: the same flight core with no terminal, driven by a script of
//! intents (arm, take off, auto view finding, land) on the link's clock. Under the
//! simulator this runs faster than real time and repeats exactly per seed.

mod mission;
mod summary;

use super::capture::PhotoSink;
use super::drive::Driver;
use super::headless_error::HeadlessError;
use super::sink::FlightSink;
use super::{FlightCore, Intent, Mode, Phase, Snapshot};
use crate::compose::{Layout, Score, ScoreReport};
use mission::{Ending, Mission};
use serde::Serialize;
use std::path::PathBuf;
use summary::Summary;

/// Control ticks per second.
pub const TICK_HZ: f64 = 30.0;
/// Most seconds allowed for the take-off (the landing gets `failsafe.landing_give_up_s`).
const TAKEOFF_S: f64 = 15.0;
/// Most seconds to wait for a real drone's first telemetry.
const HELLO_S: f64 = 10.0;

/// How a headless flight runs.
#[derive(Debug, Clone)]
pub struct HeadlessOptions {
    /// Give up on the search after this many seconds of auto view finding.
    pub max_time: f64,
    /// Write one JSON line per tick here.
    pub trace: Option<PathBuf>,
    /// Land after this many photos (at least 1; the search goes on from `holding`
    /// between them, as it does when the view changes).
    pub captures: u32,
    /// Keep looking (vision on every frame) after the search has ended, while landing.
    /// The benches turn it off: nothing they report comes from the landing.
    pub look_while_landing: bool,
}

/// One photo of a headless flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CaptureNote {
    /// Flight seconds from auto start.
    pub t_s: f64,
    /// Its E.
    #[serde(rename = "E")]
    pub e: f64,
    /// How many subjects it shows.
    pub subjects: usize,
}

/// The JSON object `fly --headless --json` prints (`cli.md`).
#[derive(Debug, Clone, Serialize)]
pub struct FlightReport {
    /// Scene (or link) name.
    pub scene: String,
    /// Style.
    pub style: String,
    /// Strategy.
    pub strategy: String,
    /// The profile flown with.
    pub profile: String,
    /// Detector.
    pub detector: String,
    /// Seed.
    pub seed: u64,
    /// The phase reached.
    pub phase: String,
    /// Whether a photo was captured (saved, with its sidecar).
    pub captured: bool,
    /// Whether the drone was seen on the ground at the end (false: the landing was
    /// never confirmed, and the drone may still be in the air).
    pub landed: bool,
    /// Flight seconds from auto start to capture.
    pub time_to_capture_s: Option<f64>,
    /// Control ticks.
    pub ticks: u64,
    /// Path flown, m.
    pub path_m: f64,
    /// The score when auto view finding started.
    pub start_score: Option<ScoreReport>,
    /// The score at capture (or at the end).
    #[serde(rename = "final")]
    pub final_score: Option<ScoreReport>,
    /// The best score seen in the search.
    pub best: Option<ScoreReport>,
    /// The photo's path.
    pub photo: Option<String>,
    /// Pose at auto start: x, y, z, yaw_deg.
    pub start: [f64; 4],
    /// Pose at capture (or at the end of the search).
    pub end: [f64; 4],
    /// Every photo, in order.
    pub captures: Vec<CaptureNote>,
    /// Sign changes per stick axis (throttle, roll, yaw, pitch) after E first exceeded tau.
    pub sign_changes_after_tau: [u32; 4],
    /// Everything the event log showed.
    pub events: Vec<super::Event>,
    /// The recording's folder, when the flight was recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recording: Option<String>,
}

/// What the report should call the flight.
#[derive(Debug, Clone)]
pub struct FlightLabel {
    /// Scene or link name.
    pub scene: String,
    /// Detector name.
    pub detector: String,
    /// Seed.
    pub seed: u64,
}

fn report(layout: Option<&Layout>, style: &str, score: Score) -> Option<ScoreReport> {
    layout.map(|l| ScoreReport::new(l, style, score))
}

/// The score at capture, else the newest one.
fn final_report(snap: &Snapshot) -> Option<ScoreReport> {
    match &snap.captured {
        Some((score, layout)) => report(Some(layout), &snap.style, *score),
        None => report(snap.layout.as_ref(), &snap.style, snap.score),
    }
}

/// Flies: arm, take off, auto view finding until capture or `max_time`, land, keeping
/// the photo in `photos`. When a failsafe leaves auto, it lands at once.
pub fn run(
    core: &mut FlightCore,
    photos: Option<&mut dyn PhotoSink>,
    opts: &HeadlessOptions,
    label: FlightLabel,
) -> Result<FlightReport, HeadlessError> {
    run_recorded(core, photos, opts, label, None)
}

/// Waits for a real drone's first telemetry (the simulator is there at once).
fn wait_for_link(core: &mut FlightCore, dt: f64) -> Result<(), HeadlessError> {
    let hello_by = core.now() + HELLO_S;
    while !core.link_mut().ready() {
        if core.now() > hello_by {
            return Err(HeadlessError::NoTelemetry {
                link: core.link_mut().describe(),
                seconds: HELLO_S,
            });
        }
        core.link_mut().advance(dt)?;
    }
    Ok(())
}

/// `run`, with every tick, intent, frame and event kept in `rec`. Every decision is
/// taken from the Snapshots the core publishes.
pub fn run_recorded(
    core: &mut FlightCore,
    photos: Option<&mut dyn PhotoSink>,
    opts: &HeadlessOptions,
    label: FlightLabel,
    rec: Option<&mut dyn FlightSink>,
) -> Result<FlightReport, HeadlessError> {
    let dt = 1.0 / TICK_HZ;
    wait_for_link(core, dt)?;
    let reader = core.event_log().reader();
    let mut summary = Summary::new(core.search().tau, opts.trace.as_ref(), reader)
        .map_err(|e| HeadlessError::trace(opts.trace.as_ref(), e))?;
    let mut sinks: Vec<&mut dyn FlightSink> = Vec::new();
    if let Some(r) = rec {
        sinks.push(r);
    }
    sinks.push(&mut summary);
    // Shortened to this call's borrows (an `Option` does not coerce by itself).
    let photos = photos.map(|p| p as &mut dyn PhotoSink);
    let mut driver = Driver::new(core, photos, sinks);
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    let mut mission = Mission::new(opts, &mut driver);
    let last = loop {
        let snap = driver.step(dt)?;
        if mission.after(&mut driver, &snap) {
            break snap;
        }
    };
    // The photos still being written get their last chance; the report reads the end.
    driver.finish();
    let last = Snapshot {
        mode: last.mode,
        ..(*driver.snapshot()).clone()
    };
    drop(driver);
    summary.take_events();
    summary
        .close()
        .map_err(|e| HeadlessError::trace(opts.trace.as_ref(), e))?;
    Ok(flight_report(&last, label, mission, summary))
}

/// The report of a flight that ended at `last`.
fn flight_report(
    last: &Snapshot,
    label: FlightLabel,
    mission: Mission<'_>,
    summary: Summary,
) -> FlightReport {
    let best = last
        .best
        .as_ref()
        .and_then(|b| report(Some(&b.layout), &last.style, b.score));
    let ending = mission.ending.unwrap_or(Ending {
        phase: Phase::Idle,
        pose: last.pose,
        score: None,
    });
    FlightReport {
        scene: label.scene,
        style: last.style.clone(),
        strategy: last.strategy.name().to_string(),
        profile: last.profile.clone(),
        detector: label.detector,
        seed: label.seed,
        phase: ending.phase.name().to_string(),
        captured: last.first_photo.is_some(),
        landed: matches!(last.mode, Mode::Armed | Mode::Disarmed),
        time_to_capture_s: last
            .first_photo
            .as_ref()
            .zip(last.auto_started)
            .map(|((t, _), s)| t - s),
        ticks: last.ticks,
        path_m: last.path_m,
        start_score: mission.start_score,
        final_score: ending.score,
        best,
        photo: last
            .first_photo
            .as_ref()
            .map(|(_, p)| p.display().to_string()),
        start: mission.start,
        end: ending.pose.to_array(),
        captures: mission.captures,
        sign_changes_after_tau: summary.sign_changes,
        events: summary.events,
        recording: None,
    }
}
