//! The flight core: one tick reads the link, runs vision on the newest frame, scores
//! it, lets the mode machine and the strategy decide, clamps the stick, sends it, and
//! publishes a Snapshot. It is the only writer of commands.
//!
//! Priority, highest first: emergency, abort and manual input, the view finder. An
//! abort or manual stick during auto leaves auto in the same tick with a hover.

mod config;
mod finding;
mod intents;
mod publish;
mod safety;
mod vehicle;

pub use config::CoreConfig;

use super::capture::Capture;
use super::detilt::Detilt;
use super::events::{Event, EventKind};
use super::failsafes::BatteryLevel;
use super::failsafes::{FailsafeAction, Failsafes};
use super::intent::Intent;
use super::mode::{Mode, Phase};
use super::snapshot::Snapshot;
use super::viewfinder::{Seen, Shot, ViewFinder};
use crate::compose::{score, Layout, Score, ScoreReport, Style};
use crate::config::settings::{FailsafeSettings, SearchParams};
use crate::drone::{Fence, FlightState, Frame, Mount, Pose, Stick, StickRates, Telemetry};
use crate::finder::View;
use crate::link::{Link, LinkNote};
use crate::vision::worker::{Outcome, VisionWorker};
use std::path::PathBuf;
use tokio::sync::watch;

/// The flight core.
pub struct FlightCore {
    cfg: CoreConfig,
    link: Box<dyn Link>,
    link_name: String,
    vision: VisionWorker,
    finder: ViewFinder,
    style: Style,
    mode: Mode,
    events: Vec<Event>,
    /// Photos taken and not yet handed to the photo sink.
    outbox: Vec<Capture>,
    /// Frames offered to vision, and the body's pitch and roll when each was taken.
    tilts: std::collections::VecDeque<(u64, [f64; 2])>,
    /// The newest observation was made on a level frame.
    level: bool,
    snapshot: watch::Sender<Snapshot>,
    telemetry: Option<Telemetry>,
    layout: Option<Layout>,
    score: Score,
    /// The newest observation as the search sees it: de-tilted for a body-mounted
    /// camera (`search.detilt`), else the same as `layout` and `score`.
    search_view: Option<(Layout, Score)>,
    frame: Option<Frame>,
    latest_frame: Option<Frame>,
    /// New frames go to vision; off once a bench flight's search has ended.
    looking: bool,
    pose: Pose,
    manual: Option<(Stick, f64)>,
    stick: Stick,
    ticks: u64,
    path_m: f64,
    subject_count: usize,
    /// Seconds the newest subject count has held.
    count_held_s: f64,
    /// The subject count the search knows: a new one replaces it once it has held for
    /// `COUNT_CHANGE_AFTER_S`.
    settled_count: usize,
    no_subject_for: f64,
    /// Photos saved, with the flight time of each.
    photos_taken: Vec<(f64, PathBuf)>,
    /// Photos taken (handed to the photo sink), saved or not.
    shots: usize,
    /// Whether the photo folder's stall has been told.
    photo_stall_told: bool,
    /// The score and layout of the last photo taken.
    captured_view: Option<(Score, Layout)>,
    /// When auto view finding last started, flight seconds.
    auto_started: Option<f64>,
    home: Option<[f64; 3]>,
    took_off_at: Option<f64>,
    /// `f` during the take-off climb: auto starts at the first steady hover.
    auto_queued: bool,
    /// Why the vehicle is not flying the station's sticks, when its autopilot took
    /// control back (until the next take-off): auto is refused meanwhile.
    control_lost: Option<String>,
    /// The link health the log last recorded.
    logged_health: Option<crate::drone::LinkHealth>,
    recording: Option<String>,
    fence: Fence,
    fence_reported_at: Option<f64>,
    failsafes: Failsafes,
    /// The battery's rate of drain in the air, for the flight time left.
    drain: super::battery_drain::BatteryDrain,
    /// What the core has made of the vehicle's reports.
    vehicle: vehicle::VehicleWatch,
}

/// A body-mounted camera's frame taken with the body pitched or rolled more than this,
/// degrees, is not level: the search still uses it, but the photo is never one of them.
const LEVEL_DEG: f64 = 3.0;
/// Seconds a new number of subjects must hold before it counts as the subjects changing.
const COUNT_CHANGE_AFTER_S: f64 = 0.5;
/// Frames offered to vision whose tilt is remembered until their answer comes.
const TILTS_KEPT: usize = 16;

/// Seconds between two geofence events while the fence keeps cutting.
const FENCE_REPORT_EVERY_S: f64 = 3.0;

impl FlightCore {
    /// A core on `link`, with vision `vision` (its photos go to the driver's photo sink).
    pub fn new(link: Box<dyn Link>, vision: VisionWorker, cfg: CoreConfig) -> FlightCore {
        let link_name = link.describe();
        let style = cfg.style.clone();
        let finder = ViewFinder::new(cfg.strategy, cfg.search);
        let (snapshot, _) = watch::channel(Snapshot::default());
        let mut core = FlightCore {
            link,
            link_name,
            vision,
            finder,
            style,
            mode: Mode::Disarmed,
            events: Vec::new(),
            outbox: Vec::new(),
            tilts: Default::default(),
            level: true,
            snapshot,
            telemetry: None,
            layout: None,
            score: Score::default(),
            search_view: None,
            frame: None,
            latest_frame: None,
            looking: true,
            pose: Pose::default(),
            manual: None,
            stick: Stick::HOVER,
            ticks: 0,
            path_m: 0.0,
            subject_count: 0,
            count_held_s: 0.0,
            settled_count: 0,
            no_subject_for: 0.0,
            photos_taken: Vec::new(),
            shots: 0,
            photo_stall_told: false,
            captured_view: None,
            auto_started: None,
            home: None,
            took_off_at: None,
            auto_queued: false,
            control_lost: None,
            logged_health: None,
            recording: None,
            fence: Fence::new(
                cfg.volume,
                cfg.fence.max_altitude_m,
                cfg.fence.max_distance_m,
            ),
            fence_reported_at: None,
            failsafes: Failsafes::new(cfg.failsafe),
            drain: Default::default(),
            vehicle: Default::default(),
            cfg,
        };
        core.publish();
        core
    }

    /// A receiver of the snapshots published after each tick.
    pub fn subscribe(&self) -> watch::Receiver<Snapshot> {
        self.snapshot.subscribe()
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The whole event log (a Snapshot carries the newest 50).
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.finder.phase()
    }

    /// The pose estimate.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// The stick sent on the last tick.
    pub fn last_stick(&self) -> Stick {
        self.stick
    }

    /// The link (to let time pass on it).
    pub fn link_mut(&mut self) -> &mut dyn Link {
        self.link.as_mut()
    }

    /// The failsafe thresholds.
    pub fn failsafe(&self) -> FailsafeSettings {
        self.cfg.failsafe
    }

    /// The search settings this core flies with (the profile's `[search]`).
    pub fn search(&self) -> SearchParams {
        self.finder.search()
    }

    /// Seconds since the link last delivered telemetry (infinite before any).
    pub fn link_silent_s(&self) -> f64 {
        self.telemetry
            .map_or(f64::INFINITY, |t| t.health.since_telemetry_s)
    }

    /// The link's clock.
    pub fn now(&self) -> f64 {
        self.link.now()
    }

    /// Says where the flight is being recorded (None: not recorded), for the screen.
    pub fn set_recording(&mut self, to: Option<String>) {
        self.recording = to;
    }

    /// Logs an error event (for the code that drives the core).
    pub fn report_error(&mut self, message: &str) {
        self.event(EventKind::Error, message);
    }

    /// Logs a warning event (for the code that drives the core).
    pub fn report_warning(&mut self, message: &str) {
        self.event(EventKind::Warning, message);
    }

    /// Logs where a recording goes (its name and folder), once its folder is made.
    pub fn note_recording(&mut self, note: &str) {
        self.event(EventKind::Recording, note);
    }

    /// Logs which detector finds the subjects, and why (`--detector auto`'s choice).
    pub fn note_detector(&mut self, note: &str) {
        self.event(EventKind::Detector, note);
    }

    fn event(&mut self, kind: EventKind, detail: impl Into<String>) {
        let detail = detail.into();
        let t = self.link.now();
        match kind {
            EventKind::Error | EventKind::Emergency => tracing::error!(t, ?kind, "{detail}"),
            EventKind::LinkLost
            | EventKind::BatteryLow
            | EventKind::BatteryCritical
            | EventKind::Geofence
            | EventKind::OperatorLost
            | EventKind::Warning
            | EventKind::VisionStalled => tracing::warn!(t, ?kind, "{detail}"),
            _ => tracing::info!(t, ?kind, "{detail}"),
        }
        self.events.push(Event { t, kind, detail });
    }

    fn leave_auto(&mut self, why: &str) {
        if self.mode == Mode::Auto {
            self.mode = Mode::Manual;
            self.finder.stand_down(Phase::Manual);
            self.event(EventKind::Manual, why.to_string());
        }
    }

    fn hover_now(&mut self) {
        self.stick = Stick::HOVER;
        if self.mode.airborne() {
            if let Err(e) = self.link.send(Stick::HOVER) {
                self.event(EventKind::Error, format!("hover not sent: {e}"));
            }
        }
    }

    /// One control tick of `dt` seconds.
    pub fn tick(&mut self, dt: f64) {
        self.ticks += 1;
        let now = self.link.now();
        let actions = self.failsafes.operator(now);
        self.apply(actions);
        while let Some(note) = self.link.take_note() {
            match note {
                LinkNote::Error(e) => self.event(EventKind::Error, format!("link: {e}")),
                LinkNote::Warning(w) => self.event(EventKind::Warning, format!("link: {w}")),
                LinkNote::Restarted(why) => self.restarted(&why),
                LinkNote::ControlLost(why) => {
                    let why = format!("the vehicle took control: {why}");
                    self.control_lost = Some(why.clone());
                    self.auto_queued = false;
                    if self.mode == Mode::Auto {
                        self.leave_auto(&why);
                    } else {
                        self.event(EventKind::Error, why);
                    }
                }
            }
        }
        if let Some(t) = self.link.telemetry() {
            self.take_telemetry(t, dt);
        }
        let fresh = self.see();
        let actions = self.failsafes.vision(now, self.mode == Mode::Auto);
        self.apply(actions);
        let count = self.layout.as_ref().map_or(0, |l| l.subjects.len());
        if fresh {
            if count > 0 && self.subject_count == 0 {
                self.event(
                    EventKind::SubjectFound,
                    format!("{count} subject(s) in view"),
                );
            }
            self.no_subject_for = if count == 0 {
                self.no_subject_for + dt
            } else {
                0.0
            };
        }
        if fresh {
            self.count_held_s = if count == self.subject_count {
                self.count_held_s + dt
            } else {
                0.0
            };
            self.subject_count = count;
        }
        // A new number of subjects is a change once it has held for a while: a face the
        // cascade loses or doubles for a frame is not the group changing.
        let changed = fresh
            && count > 0
            && self.settled_count > 0
            && count != self.settled_count
            && self.count_held_s >= COUNT_CHANGE_AFTER_S;
        if fresh && count > 0 && (self.settled_count == 0 || changed) {
            self.settled_count = count;
        }
        let stick = match self.mode {
            Mode::Auto => self.auto_stick(dt, fresh, changed),
            Mode::Manual => match self.manual {
                Some((s, until)) if now < until => s,
                _ => {
                    self.manual = None;
                    Stick::HOVER
                }
            },
            _ => Stick::HOVER,
        };
        self.fly(stick);
        self.publish();
    }

    /// How a frame taken now is tilted by the body, [pitch, roll] in degrees: zero on a
    /// gimbal, the telemetry's attitude on a body-mounted camera.
    fn tilt_now(&self) -> [f64; 2] {
        match (self.cfg.mount, self.telemetry) {
            (Mount::Body, Some(t)) => [t.pitch_deg, t.roll_deg],
            _ => [0.0; 2],
        }
    }

    /// Takes a new observation made with the body tilted by `tilt`: the layout and score
    /// the frame shows, and the view the search scores.
    fn observed(&mut self, layout: Layout, tilt: [f64; 2]) {
        self.level = tilt.iter().all(|a| a.abs() <= LEVEL_DEG);
        self.score = score(&layout, &self.style);
        self.search_view = (self.cfg.search.detilt && tilt != [0.0; 2]).then(|| {
            let level = Detilt::new(&self.cfg.camera, tilt[0], tilt[1]).layout(&layout);
            let s = score(&level, &self.style);
            (level, s)
        });
        self.layout = Some(layout);
    }

    /// Stops handing frames to vision, for good: a bench flight whose search has ended
    /// lands without anyone looking (the frames are then never drawn, and no vision
    /// failsafe waits on a frame that was not asked for). The last observation stays.
    pub fn stop_looking(&mut self) {
        self.looking = false;
    }

    /// Hands the newest frame to vision and takes what it saw; true when a new
    /// observation came (`level` says whether the body tilted its frame).
    fn see(&mut self) -> bool {
        if let Some(frame) = self.link.frame().filter(|_| self.looking) {
            if self.tilts.len() == TILTS_KEPT {
                self.tilts.pop_front();
            }
            self.tilts.push_back((frame.index, self.tilt_now()));
            if let Some(at) = self.took_off_at {
                self.vision.took_off(at);
            }
            self.vision.offer(frame.clone());
            self.latest_frame = Some(frame);
            self.failsafes.vision_asked(self.link.now());
        }
        match self.vision.collect() {
            Some(Outcome::Seen(frame, Ok(layout))) => {
                let tilt = self
                    .tilts
                    .iter()
                    .find(|(i, _)| *i == frame.index)
                    .map_or([0.0; 2], |(_, t)| *t);
                self.observed(layout, tilt);
                self.frame = Some(frame);
                self.failsafes.vision_answered();
                true
            }
            Some(Outcome::Seen(frame, Err(e))) => {
                self.frame = Some(frame);
                self.failsafes.vision_answered();
                self.event(EventKind::Error, format!("vision: {e}"));
                false
            }
            Some(Outcome::Failed(why)) => {
                let actions = self.failsafes.vision_failed(why);
                self.apply(actions);
                false
            }
            None => false,
        }
    }
}
