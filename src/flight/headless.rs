//! Headless flights: the same flight core with no terminal, driven by a script of
//! intents (arm, take off, auto view finding, land) on the link's clock. Under the
//! simulator this runs faster than real time and repeats exactly per seed.

use super::sink::FlightSink;
use super::{FlightCore, Intent, Mode, Phase};
use crate::compose::{Layout, ScoreReport};
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

/// Control ticks per second.
pub const TICK_HZ: f64 = 30.0;
/// Most seconds allowed for take-off and for landing.
const GROUND_S: f64 = 15.0;
/// Most seconds to wait for a real drone's first telemetry.
const HELLO_S: f64 = 10.0;

/// How a headless flight runs.
#[derive(Debug, Clone)]
pub struct HeadlessOptions {
    /// Give up on the search after this many seconds of auto view finding.
    pub max_time: f64,
    /// Write one JSON line per tick here.
    pub trace: Option<PathBuf>,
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
    /// Detector.
    pub detector: String,
    /// Seed.
    pub seed: u64,
    /// The phase reached.
    pub phase: String,
    /// Whether a photo was captured.
    pub captured: bool,
    /// Flight seconds from auto start to capture.
    pub time_to_capture_s: Option<f64>,
    /// Control ticks.
    pub ticks: u64,
    /// Path flown, m.
    pub path_m: f64,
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

#[derive(Serialize)]
struct TraceLine<'a> {
    t: f64,
    mode: Mode,
    phase: &'a str,
    pose: [f64; 4],
    stick: crate::drone::Stick,
    #[serde(rename = "E")]
    e: f64,
    subjects: usize,
}

fn report(
    layout: Option<&Layout>,
    style: &str,
    score: crate::compose::Score,
) -> Option<ScoreReport> {
    layout.map(|l| ScoreReport::new(l, style, score))
}

/// The score at capture, else the newest one.
fn final_report(core: &FlightCore) -> Option<ScoreReport> {
    let style = core.style().name.clone();
    match &core.captured_view {
        Some((score, layout)) => report(Some(layout), &style, *score),
        None => {
            let (score, layout) = core.current();
            report(layout, &style, score)
        }
    }
}

/// Flies: arm, take off, auto view finding until capture or `max_time`, land. When a
/// failsafe leaves auto, it lands at once.
pub fn run(
    core: &mut FlightCore,
    opts: &HeadlessOptions,
    label: FlightLabel,
) -> std::io::Result<FlightReport> {
    run_recorded(core, opts, label, None)
}

/// Gives an intent to the core, and notes it in the recording.
fn give(core: &mut FlightCore, rec: &mut Option<&mut dyn FlightSink>, intent: Intent) {
    tracing::info!(t = core.now(), ?intent, "intent");
    if let Some(r) = rec.as_deref_mut() {
        r.intent(core, &intent);
    }
    core.handle(intent);
}

/// `run`, with every tick, intent, frame and event kept in `rec`.
pub fn run_recorded(
    core: &mut FlightCore,
    opts: &HeadlessOptions,
    label: FlightLabel,
    mut rec: Option<&mut dyn FlightSink>,
) -> std::io::Result<FlightReport> {
    let snapshots = core.subscribe();
    let dt = 1.0 / TICK_HZ;
    let mut trace = match &opts.trace {
        Some(p) => Some(std::io::BufWriter::new(std::fs::File::create(p)?)),
        None => None,
    };
    let hello_by = core.now() + HELLO_S;
    while !core.link_mut().ready() {
        if core.now() > hello_by {
            return Err(std::io::Error::other(format!(
                "no telemetry from {} within {HELLO_S:.0} s: is the drone (or `skyframe emulate`) there?",
                core.link_mut().describe()
            )));
        }
        core.link_mut()
            .advance(dt)
            .map_err(|e| std::io::Error::other(e.to_string()))?;
    }
    give(core, &mut rec, Intent::Arm);
    give(core, &mut rec, Intent::TakeOff);
    let mut start = [0.0; 4];
    let mut end = None;
    let mut final_score = None;
    let mut phase_reached = Phase::Idle;
    let mut tau_seen = false;
    let mut last_sign = [0i8; 4];
    let mut sign_changes = [0u32; 4];
    let tau = core.search().tau;
    let deadline_takeoff = core.now() + GROUND_S;
    let mut landing_deadline = None;
    loop {
        if let Err(e) = core.link_mut().advance(dt) {
            return Err(std::io::Error::other(e.to_string()));
        }
        core.tick(dt);
        if let Some(r) = rec.as_deref_mut() {
            let snapshot = snapshots.borrow().clone();
            r.tick(core, &snapshot);
        }
        let now = core.now();
        if let Some(w) = trace.as_mut() {
            let line = TraceLine {
                t: now,
                mode: core.mode(),
                phase: core.phase().name(),
                pose: core.pose(),
                stick: core.last_stick(),
                e: core.current().0.e,
                subjects: core.current().1.map_or(0, |l| l.subjects.len()),
            };
            serde_json::to_writer(&mut *w, &line)?;
            w.write_all(b"\n")?;
        }
        match core.mode() {
            Mode::Manual if core.auto_started.is_none() => {
                start = core.pose();
                give(core, &mut rec, Intent::StartAuto);
            }
            Mode::Auto => {
                let (score, _) = core.current();
                tau_seen |= score.e > tau;
                if tau_seen {
                    let s = core.last_stick();
                    for (i, v) in [s.throttle, s.roll, s.yaw, s.pitch].into_iter().enumerate() {
                        let sign = if v > 1e-6 {
                            1
                        } else if v < -1e-6 {
                            -1
                        } else {
                            0
                        };
                        if sign != 0 && last_sign[i] != 0 && sign != last_sign[i] {
                            sign_changes[i] += 1;
                        }
                        if sign != 0 {
                            last_sign[i] = sign;
                        }
                    }
                }
                let started = core.auto_started.unwrap_or(now);
                let captured = !core.photos_taken.is_empty();
                if captured || now - started >= opts.max_time {
                    phase_reached = if captured {
                        Phase::Converged
                    } else {
                        core.phase()
                    };
                    end = Some(core.pose());
                    final_score = final_report(core);
                    give(core, &mut rec, Intent::Land);
                    landing_deadline = Some(now + GROUND_S);
                }
            }
            // A failsafe took auto away (link, vision, battery, geofence): no operator is
            // here to take over, so the mission ends with a landing.
            m if core.auto_started.is_some() && landing_deadline.is_none() && m.airborne() => {
                phase_reached = core.phase();
                end = Some(core.pose());
                final_score = final_report(core);
                if m != Mode::Landing {
                    give(core, &mut rec, Intent::Land);
                }
                landing_deadline = Some(now + GROUND_S);
            }
            Mode::Armed | Mode::Disarmed | Mode::Emergency if core.auto_started.is_some() => break,
            _ => {}
        }
        if landing_deadline.is_some_and(|d| now > d)
            || (core.auto_started.is_none() && now > deadline_takeoff)
        {
            break;
        }
    }
    if let Some(w) = trace.as_mut() {
        w.flush()?;
    }
    let style = core.style().name.clone();
    let best = core
        .best
        .as_ref()
        .and_then(|b| report(Some(&b.layout), &style, b.score));
    let captured = core.photos_taken.first().cloned();
    let events = core.events().to_vec();
    Ok(FlightReport {
        scene: label.scene,
        style,
        strategy: core.snapshot_strategy().name().to_string(),
        detector: label.detector,
        seed: label.seed,
        phase: phase_reached.name().to_string(),
        captured: captured.is_some(),
        time_to_capture_s: captured
            .as_ref()
            .zip(core.auto_started)
            .map(|((t, _), s)| t - s),
        ticks: core.ticks(),
        path_m: core.path_m(),
        final_score,
        best,
        photo: captured.map(|(_, p)| p.display().to_string()),
        start,
        end: end.unwrap_or(core.pose()),
        sign_changes_after_tau: sign_changes,
        events,
        recording: None,
    })
}
