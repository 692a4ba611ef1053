//! Headless flights: the same flight core with no terminal, driven by a script of
//! intents (arm, take off, auto view finding, land) on the link's clock. Under the
//! simulator this runs faster than real time and repeats exactly per seed.

use super::capture::PhotoSink;
use super::drive::Driver;
use super::headless_error::HeadlessError;
use super::sink::FlightSink;
use super::trace::TraceLine;
use super::{Event, FlightCore, Intent, Mode, Phase, Snapshot};
use crate::compose::{Layout, Score, ScoreReport};
use crate::drone::Pose;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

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

/// The headless summary: a sink of every tick's Snapshot that keeps the whole event
/// log, counts stick sign changes after E first passed tau, and writes the trace.
struct Summary {
    tau: f64,
    trace: Option<std::io::BufWriter<std::fs::File>>,
    trace_error: Option<std::io::Error>,
    events: Vec<Event>,
    tau_seen: bool,
    last_sign: [i8; 4],
    sign_changes: [u32; 4],
}

impl Summary {
    fn new(tau: f64, trace: Option<&PathBuf>) -> std::io::Result<Summary> {
        Ok(Summary {
            tau,
            trace: match trace {
                Some(p) => Some(std::io::BufWriter::new(std::fs::File::create(p)?)),
                None => None,
            },
            trace_error: None,
            events: Vec::new(),
            tau_seen: false,
            last_sign: [0; 4],
            sign_changes: [0; 4],
        })
    }

    fn write_trace(&mut self, snap: &Snapshot, events: &[Event]) -> std::io::Result<()> {
        let Some(w) = self.trace.as_mut() else {
            return Ok(());
        };
        let line = TraceLine::of(snap, events.iter().map(|e| e.kind).collect());
        serde_json::to_writer(&mut *w, &line)?;
        w.write_all(b"\n")
    }

    fn count_signs(&mut self, snap: &Snapshot) {
        self.tau_seen |= snap.score.e > self.tau;
        if !self.tau_seen {
            return;
        }
        let s = snap.stick;
        for (i, v) in [s.throttle, s.roll, s.yaw, s.pitch].into_iter().enumerate() {
            let sign = if v > 1e-6 {
                1
            } else if v < -1e-6 {
                -1
            } else {
                0
            };
            if sign != 0 && self.last_sign[i] != 0 && sign != self.last_sign[i] {
                self.sign_changes[i] += 1;
            }
            if sign != 0 {
                self.last_sign[i] = sign;
            }
        }
    }

    /// Keeps the events `snap` carries that are not yet kept, and returns where they
    /// begin in its list. The Snapshot carries the newest 50 events; the ones since the
    /// last are its last `events_total - seen`.
    fn take_events(&mut self, snap: &Snapshot) -> usize {
        let new = snap.events_total.saturating_sub(self.events.len());
        let from = snap.events.len().saturating_sub(new);
        self.events.extend_from_slice(&snap.events[from..]);
        from
    }

    /// The trace, flushed; the first error writing it.
    fn close(&mut self) -> std::io::Result<()> {
        if let Some(e) = self.trace_error.take() {
            return Err(e);
        }
        match self.trace.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl FlightSink for Summary {
    fn intent(&mut self, _core: &mut FlightCore, _intent: &Intent) {}

    fn tick(&mut self, _core: &mut FlightCore, snap: &Snapshot) {
        let from = self.take_events(snap);
        if self.trace_error.is_none() {
            if let Err(e) = self.write_trace(snap, &snap.events[from..]) {
                self.trace_error = Some(e);
            }
        }
        if snap.mode == Mode::Auto {
            self.count_signs(snap);
        }
    }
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

/// Where the search ended: its phase, the pose and the score then.
struct Ending {
    phase: Phase,
    pose: Pose,
    score: Option<ScoreReport>,
}

impl Ending {
    fn of(snap: &Snapshot, phase: Phase) -> Ending {
        Ending {
            phase,
            pose: snap.pose,
            score: final_report(snap),
        }
    }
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
    let mut summary = Summary::new(core.search().tau, opts.trace.as_ref())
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
    let mut start = [0.0; 4];
    let mut start_score = None;
    let mut captures: Vec<CaptureNote> = Vec::new();
    let mut ending: Option<Ending> = None;
    let takeoff_by = driver.snapshot().t + TAKEOFF_S;
    let landing_s = driver.core().failsafe().landing_give_up_s;
    let mut landing_by = None;
    // When auto was asked for (once): refused, the mission lands.
    let mut auto_asked: Option<f64> = None;
    let last = loop {
        let snap = driver.step(dt)?;
        let now = snap.t;
        match snap.mode {
            Mode::Manual if snap.auto_started.is_none() && auto_asked.is_none() => {
                start = snap.pose.to_array();
                start_score = report(snap.layout.as_ref(), &snap.style, snap.score);
                driver.give(Intent::StartAuto);
                auto_asked = Some(now);
            }
            // Auto was refused (the link is lost, the battery critical, the vehicle's
            // autopilot has control): nobody is here to fly, so the mission lands.
            Mode::Manual if snap.auto_started.is_none() && landing_by.is_none() => {
                ending = Some(Ending::of(&snap, snap.phase));
                driver.give(Intent::Land);
                landing_by = Some(now + landing_s);
            }
            Mode::Auto => {
                let started = snap.auto_started.unwrap_or(now);
                if snap.shots > captures.len() {
                    captures.push(CaptureNote {
                        t_s: now - started,
                        e: snap.captured.as_ref().map_or(snap.score.e, |c| c.0.e),
                        subjects: snap.captured.as_ref().map_or(0, |c| c.1.subjects.len()),
                    });
                }
                let captured = snap.shots >= opts.captures.max(1) as usize;
                if captured || now - started >= opts.max_time {
                    let phase = if captured {
                        Phase::Converged
                    } else {
                        snap.phase
                    };
                    ending = Some(Ending::of(&snap, phase));
                    driver.give(Intent::Land);
                    landing_by = Some(now + landing_s);
                }
            }
            // A failsafe took auto away (link, vision, battery, geofence): no operator is
            // here to take over, so the mission ends with a landing.
            m if snap.auto_started.is_some() && landing_by.is_none() && m.airborne() => {
                ending = Some(Ending::of(&snap, snap.phase));
                if m != Mode::Landing {
                    driver.give(Intent::Land);
                }
                landing_by = Some(now + landing_s);
            }
            Mode::Armed | Mode::Disarmed | Mode::Emergency
                if snap.auto_started.is_some() || landing_by.is_some() =>
            {
                break snap
            }
            _ => {}
        }
        if landing_by.is_some() && !opts.look_while_landing {
            driver.stop_looking();
        }
        if landing_by.is_some_and(|d| now > d) {
            break snap;
        }
        if snap.auto_started.is_none() && now > takeoff_by && landing_by.is_none() {
            // Never got to auto: land if it is up at all, else stop here.
            if !snap.mode.airborne() {
                break snap;
            }
            ending = Some(Ending::of(&snap, snap.phase));
            driver.give(Intent::Land);
            landing_by = Some(now + landing_s);
        }
    };
    // The photos still being written get their last chance; the report reads the end.
    driver.finish();
    let last = Snapshot {
        mode: last.mode,
        ..driver.snapshot()
    };
    drop(driver);
    summary.take_events(&last);
    summary
        .close()
        .map_err(|e| HeadlessError::trace(opts.trace.as_ref(), e))?;
    let best = last
        .best
        .as_ref()
        .and_then(|b| report(Some(&b.layout), &last.style, b.score));
    let ending = ending.unwrap_or(Ending {
        phase: Phase::Idle,
        pose: last.pose,
        score: None,
    });
    Ok(FlightReport {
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
        start_score,
        final_score: ending.score,
        best,
        photo: last
            .first_photo
            .as_ref()
            .map(|(_, p)| p.display().to_string()),
        start,
        end: ending.pose.to_array(),
        captures,
        sign_changes_after_tau: summary.sign_changes,
        events: summary.events,
        recording: None,
    })
}
