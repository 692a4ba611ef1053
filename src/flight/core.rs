//! The flight core: one tick reads the link, runs vision on the newest frame, scores
//! it, lets the mode machine and the strategy decide, clamps the stick, sends it, and
//! publishes a Snapshot. It is the only writer of commands.
//!
//! Priority, highest first: emergency, abort and manual input, the view finder. An
//! abort or manual stick during auto leaves auto in the same tick with a hover.

use super::capture::{Capture, PhotoSink};
use super::events::{Event, EventKind};
use super::failsafe::BatteryLevel;
use super::failsafes::{FailsafeAction, Failsafes};
use super::intent::Intent;
use super::mode::{Mode, Phase};
use super::snapshot::Snapshot;
use super::vision_worker::{Outcome, VisionWorker};
use crate::compose::{score, Layout, Score, ScoreReport, Style};
use crate::config::settings::{FailsafeSettings, FenceLimits, Limits, SearchParams, StrategyKind};
use crate::drone::{Fence, FlightState, Frame, Stick, StickRates, Telemetry};
use crate::finder::fly_to::FlyTo;
use crate::finder::{self, CameraModel, PoseEstimate, Strategy, View};
use crate::link::Link;
use serde::Serialize;
use std::path::PathBuf;
use tokio::sync::watch;

/// Where subjects come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    /// OpenCV's Haar cascade (the paper's detector).
    Haar,
    /// The simulator's geometry (simulator only): separates detector from search errors.
    Truth,
}

impl Detector {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Detector::Haar => "haar",
            Detector::Truth => "truth",
        }
    }
}

/// What the flight core is set up with.
#[derive(Debug, Clone)]
pub struct CoreConfig {
    /// The starting style.
    pub style: Style,
    /// The starting strategy.
    pub strategy: StrategyKind,
    /// The search's settings.
    pub search: SearchParams,
    /// Stick limits.
    pub limits: Limits,
    /// The camera.
    pub camera: CameraModel,
    /// The flight volume (min, max corners), if known: the scene's.
    pub volume: Option<([f64; 3], [f64; 3])>,
    /// The profile's geofence: maximum altitude and distance from take-off.
    pub fence: FenceLimits,
    /// The profile's failsafe thresholds.
    pub failsafe: FailsafeSettings,
    /// Where subjects come from.
    pub detector: Detector,
    /// Top horizontal speed at full stick, m/s.
    pub top_speed: f64,
    /// Top climb rate at full throttle, m/s.
    pub max_climb: f64,
    /// Top yaw rate, degrees/s.
    pub max_yaw_rate: f64,
    /// How long one manual stick press holds before returning to hover, s.
    pub manual_hold_s: f64,
}

/// The best view seen in the current search.
#[derive(Debug, Clone)]
pub struct BestView {
    /// Its score.
    pub score: Score,
    /// Its layout.
    pub layout: Layout,
    /// Where the drone was.
    pub pose: PoseEstimate,
}

/// The flight core.
pub struct FlightCore {
    cfg: CoreConfig,
    link: Box<dyn Link>,
    link_name: String,
    vision: VisionWorker,
    strategy: Box<dyn Strategy>,
    style: Style,
    mode: Mode,
    phase: Phase,
    events: Vec<Event>,
    photos: Option<Box<dyn PhotoSink>>,
    snapshot: watch::Sender<Snapshot>,
    telemetry: Option<Telemetry>,
    layout: Option<Layout>,
    score: Score,
    frame: Option<Frame>,
    latest_frame: Option<Frame>,
    pose: PoseEstimate,
    manual: Option<(Stick, f64)>,
    stick: Stick,
    ticks: u64,
    path_m: f64,
    subject_count: usize,
    no_subject_for: f64,
    hold_reference: f64,
    converged_for: f64,
    burst: Option<(Score, Layout, Frame)>,
    lost: Option<FlyTo>,
    /// The best view of the current search.
    pub best: Option<BestView>,
    /// Photos saved, with the flight time of each.
    pub photos_taken: Vec<(f64, PathBuf)>,
    /// The score and layout of the last photo saved.
    pub captured_view: Option<(Score, Layout)>,
    /// When auto view finding last started, flight seconds.
    pub auto_started: Option<f64>,
    home: Option<[f64; 3]>,
    took_off_at: Option<f64>,
    /// `f` during the take-off climb: auto starts at the first steady hover.
    auto_queued: bool,
    /// The link health the log last recorded.
    logged_health: Option<crate::drone::LinkHealth>,
    recording: Option<String>,
    fence: Fence,
    fence_reported_at: Option<f64>,
    failsafes: Failsafes,
}

/// The strategy's view of this tick, built from the core's fields one by one (so that
/// the strategy, another field, can be borrowed mutably beside it).
macro_rules! view {
    ($core:ident, $dt:expr, $fresh:expr) => {
        View {
            t: $core.link.now(),
            dt: $dt,
            layout: if $fresh { $core.layout.as_ref() } else { None },
            score: $core.score,
            style: &$core.style,
            pose: $core.pose,
            velocity: $core.telemetry.map_or([0.0; 3], |t| t.velocity),
            camera: $core.cfg.camera,
            top_speed: $core.cfg.top_speed,
            max_climb: $core.cfg.max_climb,
            max_yaw_rate: $core.cfg.max_yaw_rate,
            fence: $core.fence,
        }
    };
}

/// Seconds of frames at the converged pose from which the best is saved.
const BURST_S: f64 = 0.3;

/// Seconds without a subject before a search counts it lost.
const LOST_AFTER_S: f64 = 1.5;

/// Seconds between two geofence events while the fence keeps cutting.
const FENCE_REPORT_EVERY_S: f64 = 3.0;

impl FlightCore {
    /// A core on `link`, with vision `vision`, storing photos in `photos` (None: capture
    /// is refused with an event).
    pub fn new(
        link: Box<dyn Link>,
        vision: VisionWorker,
        photos: Option<Box<dyn PhotoSink>>,
        cfg: CoreConfig,
    ) -> FlightCore {
        let link_name = link.describe();
        let style = cfg.style.clone();
        let strategy = finder::make(cfg.strategy, cfg.search);
        let (snapshot, _) = watch::channel(Snapshot {
            t: 0.0,
            ticks: 0,
            link: link_name.clone(),
            mode: Mode::Disarmed,
            phase: Phase::Idle,
            telemetry: None,
            layout: None,
            score: Score::default(),
            style: style.name.clone(),
            strategy: cfg.strategy,
            display: strategy.display(),
            stick: Stick::HOVER,
            last_photo: None,
            photos: 0,
            events: Vec::new(),
            events_total: 0,
            recording: None,
            frame: None,
            pose: [0.0; 4],
            home: None,
            tau: cfg.search.tau,
            flight_time_s: 0.0,
            operator_lost_landing_in: None,
            battery_thresholds: [cfg.failsafe.battery_warn_pct, cfg.failsafe.battery_land_pct],
            auto_queued: false,
            target: style.target,
        });
        FlightCore {
            link,
            link_name,
            vision,
            strategy,
            style,
            mode: Mode::Disarmed,
            phase: Phase::Idle,
            events: Vec::new(),
            photos,
            snapshot,
            telemetry: None,
            layout: None,
            score: Score::default(),
            frame: None,
            latest_frame: None,
            pose: [0.0; 4],
            manual: None,
            stick: Stick::HOVER,
            ticks: 0,
            path_m: 0.0,
            subject_count: 0,
            no_subject_for: 0.0,
            hold_reference: 0.0,
            converged_for: 0.0,
            burst: None,
            lost: None,
            best: None,
            photos_taken: Vec::new(),
            captured_view: None,
            auto_started: None,
            home: None,
            took_off_at: None,
            auto_queued: false,
            logged_health: None,
            recording: None,
            fence: Fence::new(
                cfg.volume,
                cfg.fence.max_altitude_m,
                cfg.fence.max_distance_m,
            ),
            fence_reported_at: None,
            failsafes: Failsafes::new(cfg.failsafe),
            cfg,
        }
    }

    /// A receiver of the snapshots published after each tick.
    pub fn subscribe(&self) -> watch::Receiver<Snapshot> {
        self.snapshot.subscribe()
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The event log.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Control ticks so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Metres flown.
    pub fn path_m(&self) -> f64 {
        self.path_m
    }

    /// The pose estimate.
    pub fn pose(&self) -> PoseEstimate {
        self.pose
    }

    /// The newest score and its layout.
    pub fn current(&self) -> (Score, Option<&Layout>) {
        (self.score, self.layout.as_ref())
    }

    /// The active style.
    pub fn style(&self) -> &Style {
        &self.style
    }

    /// The active strategy.
    pub fn snapshot_strategy(&self) -> StrategyKind {
        self.cfg.strategy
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
        self.cfg.search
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
            | EventKind::VisionStalled => tracing::warn!(t, ?kind, "{detail}"),
            _ => tracing::info!(t, ?kind, "{detail}"),
        }
        self.events.push(Event { t, kind, detail });
    }

    fn leave_auto(&mut self, why: &str) {
        if self.mode == Mode::Auto {
            self.mode = Mode::Manual;
            self.phase = Phase::Manual;
            self.lost = None;
            self.event(EventKind::Manual, why.to_string());
        }
    }

    fn start_search(&mut self) {
        self.strategy.reset();
        self.best = None;
        self.phase = if self.subject_count > 0 {
            Phase::Searching
        } else {
            Phase::Scanning
        };
    }

    /// Takes one intent. Abort, manual input and emergency act at once.
    pub fn handle(&mut self, intent: Intent) {
        if !matches!(intent, Intent::OperatorLost) {
            // Any word from the operator: they are back, the landing countdown stops.
            self.failsafes.operator_back();
        }
        let cancels_queue = matches!(
            intent,
            Intent::Abort
                | Intent::StopAuto
                | Intent::Land
                | Intent::Manual(_)
                | Intent::Emergency
                | Intent::OperatorLost
        );
        if cancels_queue && self.auto_queued {
            self.auto_queued = false;
            self.event(EventKind::Manual, "queued auto view finding cancelled");
        }
        match intent {
            Intent::StartRecording | Intent::StopRecording => {}
            // The hangup comes twice (the signal and the screen): the countdown runs on.
            Intent::OperatorLost if self.failsafes.operator_countdown() => {}
            Intent::OperatorLost => {
                if self.mode.airborne() && self.mode != Mode::Landing {
                    self.manual = None;
                    self.leave_auto("operator lost");
                    self.hover_now();
                    let now = self.link.now();
                    self.failsafes.operator_lost(now);
                    self.event(
                        EventKind::OperatorLost,
                        format!(
                            "operator lost: hovering, landing in {:.0} s",
                            self.cfg.failsafe.operator_lost_grace_s
                        ),
                    );
                } else {
                    self.event(EventKind::OperatorLost, "operator lost on the ground");
                }
            }
            Intent::Arm => match self.mode {
                Mode::Disarmed => {
                    self.mode = Mode::Armed;
                    self.event(EventKind::Armed, "motors armed");
                }
                _ => self.event(EventKind::Error, "already armed"),
            },
            Intent::Disarm => match self.mode {
                Mode::Armed => self.mode = Mode::Disarmed,
                m if m.airborne() => {
                    self.event(EventKind::Error, "cannot disarm in the air: land first")
                }
                _ => {}
            },
            Intent::TakeOff if self.failsafes.battery_level() == BatteryLevel::Critical => self.event(
                EventKind::Error,
                format!(
                    "take-off refused: the battery is at or below {:.0} % (failsafe.battery_land_pct); charge or swap it",
                    self.cfg.failsafe.battery_land_pct
                ),
            ),
            Intent::TakeOff => match self.mode {
                Mode::Armed => match self.link.takeoff() {
                    Ok(()) => {
                        self.mode = Mode::TakingOff;
                        // Home (and the fence's centre) is set from the next fresh
                        // telemetry: the pose may not have been read yet.
                        self.home = None;
                        self.took_off_at = Some(self.link.now());
                        self.event(EventKind::Takeoff, "taking off");
                    }
                    Err(e) => self.event(EventKind::Error, format!("take-off refused: {e}")),
                },
                Mode::Disarmed => self.event(EventKind::Error, "arm first (A), then take off"),
                Mode::Landing => self.event(
                    EventKind::Error,
                    "landing: take off again once it is on the ground",
                ),
                Mode::Emergency => self.event(
                    EventKind::Error,
                    "the motors were cut: take off again once it is on the ground",
                ),
                _ => self.event(EventKind::Error, "already in the air"),
            },
            Intent::Land => {
                if self.mode.airborne() && self.mode != Mode::Landing {
                    self.leave_auto("landing");
                    match self.link.land() {
                        Ok(()) => {
                            self.mode = Mode::Landing;
                            self.phase = Phase::Idle;
                            self.event(EventKind::Landing, "landing");
                        }
                        Err(e) => self.event(EventKind::Error, format!("land refused: {e}")),
                    }
                } else if self.mode == Mode::Landing {
                    self.event(EventKind::Error, "already landing");
                } else {
                    self.event(EventKind::Error, "on the ground already: nothing to land");
                }
            }
            Intent::StartAuto if self.failsafes.link_lost() => self.event(
                EventKind::Error,
                "the link is lost: auto view finding waits for it to come back",
            ),
            Intent::StartAuto if self.failsafes.battery_level() == BatteryLevel::Critical => self.event(
                EventKind::Error,
                "the battery is critical: auto view finding is off until it is swapped",
            ),
            Intent::StartAuto => match self.mode {
                Mode::Manual => {
                    self.mode = Mode::Auto;
                    self.manual = None;
                    self.auto_started = Some(self.link.now());
                    self.start_search();
                }
                Mode::Auto => {}
                Mode::TakingOff if self.auto_queued => {
                    self.auto_queued = false;
                    self.event(EventKind::Manual, "queued auto view finding cancelled");
                }
                Mode::TakingOff => {
                    self.auto_queued = true;
                    self.event(
                        EventKind::Takeoff,
                        "auto view finding queued: it starts at the first steady hover",
                    );
                }
                Mode::Landing => self.event(
                    EventKind::Error,
                    "landing: auto view finding starts in the air",
                ),
                _ => self.event(
                    EventKind::Error,
                    "take off first: auto view finding starts in the air",
                ),
            },
            Intent::StopAuto | Intent::Abort => {
                self.manual = None;
                self.leave_auto(if intent == Intent::Abort {
                    "abort: hovering"
                } else {
                    "auto stopped"
                });
                self.hover_now();
            }
            Intent::Manual(stick) => {
                if matches!(self.mode, Mode::Auto | Mode::Manual) {
                    self.leave_auto("manual input");
                    let until = self.link.now() + self.cfg.manual_hold_s;
                    // The tick that takes the stick over hovers first (viewfinding.md).
                    if self.phase == Phase::Manual
                        && self.manual.is_none()
                        && self.stick != Stick::HOVER
                    {
                        self.hover_now();
                    }
                    self.manual = Some((self.cfg.limits.clamp(stick), until));
                } else if self.mode == Mode::TakingOff {
                    self.event(
                        EventKind::Error,
                        "taking off: the sticks work once it hovers",
                    );
                } else {
                    self.event(
                        EventKind::Error,
                        "the sticks fly only in the air: arm (A) and take off (T) first",
                    );
                }
            }
            Intent::SetStyle(style) => {
                self.vision.set_circles(style.circles);
                self.style = style;
                if self.mode == Mode::Auto {
                    self.start_search();
                }
            }
            Intent::SetStrategy(kind) => {
                self.cfg.strategy = kind;
                self.strategy = finder::make(kind, self.cfg.search);
                if self.mode == Mode::Auto {
                    self.start_search();
                }
            }
            Intent::Capture => self.capture("capture key"),
            Intent::Emergency if self.mode == Mode::Disarmed => self.event(
                EventKind::Error,
                "the motors are not running: nothing to cut",
            ),
            Intent::Emergency => {
                let _ = self.link.emergency();
                self.mode = Mode::Emergency;
                self.phase = Phase::Idle;
                self.manual = None;
                self.event(EventKind::Emergency, "motors cut by the operator");
            }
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

    fn capture(&mut self, why: &str) {
        let Some(frame) = self.frame.clone() else {
            self.event(EventKind::Error, "no frame yet: nothing captured");
            return;
        };
        let layout = self.layout.clone().unwrap_or(Layout {
            width: frame.image.width as f64,
            height: frame.image.height as f64,
            subjects: vec![],
            lines: vec![],
        });
        self.capture_view(&frame, layout, self.score, why);
    }

    fn capture_view(&mut self, frame: &Frame, layout: Layout, score: Score, why: &str) {
        let Some(sink) = self.photos.as_mut() else {
            self.event(EventKind::Error, "no photo folder: nothing captured");
            return;
        };
        let capture = Capture {
            frame: frame.clone(),
            report: ScoreReport::new(&layout, &self.style.name, score),
            style: self.style.name.clone(),
            strategy: self.cfg.strategy.name(),
            pose: self.pose,
            telemetry: self.telemetry,
            link: self.link_name.clone(),
            flight_time_s: self.took_off_at.map_or(0.0, |at| self.link.now() - at),
            link_time_s: self.link.now(),
            taken_ms: crate::drone::clock::now_ms(),
        };
        match sink.keep(&capture) {
            Ok(path) => {
                self.photos_taken.push((self.link.now(), path.clone()));
                self.captured_view = Some((score, layout));
                self.event(
                    EventKind::Captured,
                    format!("{} ({why}, E {:.3})", path.display(), score.e),
                );
            }
            Err(e) => self.event(EventKind::Error, e.to_string()),
        }
    }

    fn update_pose(&mut self, t: &Telemetry, dt: f64) {
        match t.position {
            Some(p) => self.pose = [p[0], p[1], p[2], t.yaw_deg],
            None => {
                self.pose[0] += t.velocity[0] * dt;
                self.pose[1] += t.velocity[1] * dt;
                self.pose[2] = t.altitude;
                self.pose[3] = t.yaw_deg;
            }
        }
        // Path from speed, not from differences of noisy positions.
        let v = t.velocity;
        self.path_m += (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * dt;
    }

    /// One control tick of `dt` seconds.
    pub fn tick(&mut self, dt: f64) {
        self.ticks += 1;
        let now = self.link.now();
        let actions = self.failsafes.operator(now);
        self.apply(actions);
        if let Some(e) = self.link.take_error() {
            self.event(EventKind::Error, format!("link: {e}"));
        }
        if let Some(t) = self.link.telemetry() {
            let actions = self.failsafes.link(&t.health);
            self.apply(actions);
            if t.health.since_telemetry_s <= self.cfg.failsafe.link_lost_s {
                self.update_pose(&t, dt);
                if self.took_off_at.is_some() && self.home.is_none() {
                    let p = self.pose;
                    self.home = Some([p[0], p[1], p[2]]);
                    self.fence = Fence::new(
                        self.cfg.volume,
                        self.cfg.fence.max_altitude_m,
                        self.cfg.fence.max_distance_m,
                    )
                    .homed([p[0], p[1]]);
                }
                self.follow_flight_state(t.state);
                let actions = self.failsafes.battery(t.battery);
                self.apply(actions);
            }
            self.telemetry = Some(t);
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
        let changed = fresh && count != self.subject_count && count > 0 && self.subject_count > 0;
        if fresh {
            self.subject_count = count;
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
        let stick = self.fenced(self.cfg.limits.clamp(stick));
        self.stick = stick;
        if self.mode.airborne() {
            if let Err(e) = self.link.send(stick) {
                self.event(EventKind::Error, format!("command not sent: {e}"));
            }
        }
        self.publish();
    }

    /// Reports the link going silent (and leaves auto with a hover), and coming back
    /// (staying manual until the operator resumes).
    /// Hands the newest frame to vision and takes what it saw; true when a new
    /// observation came.
    fn see(&mut self) -> bool {
        if let Some(frame) = self.link.frame() {
            let since = self.took_off_at.map(|at| self.link.now() - at);
            let truth = self.link.truth(&frame);
            self.vision.offer(frame.clone(), truth, since);
            self.latest_frame = Some(frame);
            self.failsafes.vision_asked(self.link.now());
        }
        match self.vision.collect() {
            Some(Outcome::Seen(frame, Ok(layout))) => {
                self.score = score(&layout, &self.style);
                self.layout = Some(layout);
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

    /// Carries out what the failsafes asked.
    fn apply(&mut self, actions: Vec<FailsafeAction>) {
        for action in actions {
            match action {
                FailsafeAction::Say(kind, detail) => self.event(kind, detail),
                FailsafeAction::HoverIfAuto(why) => {
                    if self.mode == Mode::Auto {
                        self.leave_auto(why);
                        self.hover_now();
                    }
                }
                FailsafeAction::Land(why) => {
                    self.manual = None;
                    self.failsafes.operator_back();
                    if self.mode.airborne() && self.mode != Mode::Landing {
                        self.leave_auto(why);
                        self.handle(Intent::Land);
                    }
                }
                FailsafeAction::RestartVision(why) => {
                    let was_auto = self.mode == Mode::Auto;
                    self.leave_auto("vision stalled: hovering");
                    if was_auto {
                        self.hover_now();
                    }
                    self.event(
                        EventKind::VisionStalled,
                        format!("vision stalled ({why}): hovering; restarting vision, f resumes"),
                    );
                    if let Err(e) = self.vision.restart() {
                        self.event(EventKind::Error, format!("vision did not restart: {e}"));
                    }
                }
                FailsafeAction::GraceOver => self.handle(Intent::Land),
            }
        }
    }

    /// The stick with what would carry the drone out of the geofence cut.
    fn fenced(&mut self, stick: Stick) -> Stick {
        if !matches!(self.mode, Mode::Manual | Mode::Auto) {
            return stick;
        }
        let rates = StickRates {
            speed: self.cfg.top_speed,
            climb: self.cfg.max_climb,
        };
        let velocity = self.telemetry.map_or([0.0; 3], |t| t.velocity);
        let cut = self.fence.cut(stick, self.pose, velocity, rates);
        if let Some(by) = cut.by {
            let now = self.link.now();
            if self
                .fence_reported_at
                .is_none_or(|at| now - at >= FENCE_REPORT_EVERY_S)
            {
                self.fence_reported_at = Some(now);
                let p = [self.pose[0], self.pose[1], self.pose[2]];
                self.event(
                    EventKind::Geofence,
                    format!(
                        "stick cut at {by} (altitude {:.1} m of {:.1}, {:.1} m of {:.1} from take-off)",
                        p[2],
                        self.fence.hi[2],
                        self.fence.distance_from_home(p),
                        self.fence.max_distance
                    ),
                );
            }
        }
        self.cfg.limits.clamp(cut.stick)
    }

    fn follow_flight_state(&mut self, state: FlightState) {
        match (self.mode, state) {
            (Mode::TakingOff, FlightState::Flying) => {
                self.mode = Mode::Manual;
                self.phase = Phase::Manual;
                if std::mem::take(&mut self.auto_queued) {
                    self.handle(Intent::StartAuto);
                }
            }
            (Mode::Landing, FlightState::Landed) | (Mode::Emergency, FlightState::Landed) => {
                if self.mode == Mode::Landing {
                    self.event(EventKind::Landed, "on the ground");
                }
                self.mode = Mode::Armed;
                self.phase = Phase::Idle;
            }
            (m, FlightState::Landed) if m.airborne() && m != Mode::TakingOff => {
                self.leave_auto("touched down");
                self.mode = Mode::Armed;
                self.phase = Phase::Idle;
                self.event(EventKind::Landed, "on the ground");
            }
            _ => {}
        }
    }

    fn auto_stick(&mut self, dt: f64, fresh: bool, changed: bool) -> Stick {
        let has_subject = self.subject_count > 0;
        if fresh && has_subject && self.best.as_ref().is_none_or(|b| self.score.e > b.score.e) {
            if let Some(layout) = &self.layout {
                self.best = Some(BestView {
                    score: self.score,
                    layout: layout.clone(),
                    pose: self.pose,
                });
            }
        }
        match self.phase {
            Phase::Scanning => {
                if has_subject {
                    self.start_search();
                    Stick::HOVER
                } else {
                    Stick {
                        yaw: self.cfg.search.chi_y,
                        ..Stick::HOVER
                    }
                }
            }
            Phase::Searching => {
                if self.no_subject_for > LOST_AFTER_S {
                    self.event(EventKind::SubjectLost, "the subject left the view");
                    self.phase = Phase::Lost;
                    self.lost = self.best.as_ref().map(|b| FlyTo::new(b.pose, false));
                    return Stick::HOVER;
                }
                let view = view!(self, dt, fresh);
                let d = self.strategy.step(&view);
                if d.converged {
                    self.phase = Phase::Converged;
                    self.converged_for = 0.0;
                    self.burst = None;
                    self.event(EventKind::Converged, format!("E {:.3}", self.score.e));
                    return Stick::HOVER;
                }
                d.stick
            }
            Phase::Converged => {
                // A short burst at the converged pose: keep the best-scoring frame of the
                // next BURST_S seconds (a detector can miss a frame; lines jitter), and
                // save it. After a second with no subject seen, save what there is.
                self.converged_for += dt;
                if fresh && has_subject && self.burst.as_ref().is_none_or(|b| self.score.e > b.0.e)
                {
                    if let (Some(frame), Some(layout)) = (&self.frame, &self.layout) {
                        self.burst = Some((self.score, layout.clone(), frame.clone()));
                    }
                }
                let done = (self.burst.is_some() && self.converged_for >= BURST_S)
                    || self.converged_for > 1.0;
                if done {
                    match self.burst.take() {
                        Some((score, layout, frame)) => {
                            self.capture_view(&frame, layout, score, "converged")
                        }
                        None => self.capture("converged"),
                    }
                    self.phase = Phase::Holding;
                    self.hold_reference =
                        self.captured_view.as_ref().map_or(self.score.e, |c| c.0.e);
                }
                Stick::HOVER
            }
            Phase::Holding => {
                let tau = self.cfg.search.tau;
                let dropped = fresh && self.score.e < (tau.min(self.hold_reference) - 0.05);
                if changed
                    || dropped
                    || (fresh && !has_subject && self.no_subject_for > LOST_AFTER_S)
                {
                    let why = if changed {
                        "the subjects changed"
                    } else if has_subject {
                        "E fell below tau"
                    } else {
                        "the subject left the view"
                    };
                    self.event(EventKind::SearchRestarted, why);
                    self.start_search();
                }
                Stick::HOVER
            }
            Phase::Lost => {
                if has_subject {
                    self.start_search();
                    return Stick::HOVER;
                }
                let view = view!(self, dt, fresh);
                match self.lost.as_mut() {
                    Some(f) => {
                        let (s, arrived) = f.step(&view);
                        if arrived {
                            self.lost = None;
                            self.phase = Phase::Scanning;
                        }
                        s
                    }
                    None => {
                        self.phase = Phase::Scanning;
                        Stick::HOVER
                    }
                }
            }
            Phase::Idle | Phase::Manual => Stick::HOVER,
        }
    }

    /// Publishes a snapshot now (the tick does this; call it after intents so that the
    /// screen shows their effect without waiting for the next tick).
    pub fn publish(&mut self) {
        let start = self.events.len().saturating_sub(50);
        let now = self.link.now();
        let prev = self.snapshot.borrow();
        if (prev.mode, prev.phase) != (self.mode, self.phase) {
            tracing::info!(t = now, mode = ?self.mode, phase = ?self.phase, "mode");
        }
        if prev.stick != self.stick {
            tracing::debug!(t = now, stick = ?self.stick, "stick");
        }
        drop(prev);
        if let Some(h) = self.telemetry.map(|t| t.health) {
            // Logged when loss moves 5 points or the frame rate halves or doubles since
            // it was last logged.
            let moved = self.logged_health.is_none_or(|p| {
                let fps = (h.fps + 1.0) / (p.fps + 1.0);
                (h.loss - p.loss).abs() >= 0.05 || !(0.5..=2.0).contains(&fps)
            });
            if moved {
                tracing::info!(t = now, loss = h.loss, fps = h.fps, rtt_ms = ?h.rtt_ms, "link health");
                self.logged_health = Some(h);
            }
        }
        let snap = Snapshot {
            t: now,
            ticks: self.ticks,
            link: self.link_name.clone(),
            mode: self.mode,
            phase: self.phase,
            telemetry: self.telemetry,
            layout: self.layout.clone(),
            score: self.score,
            style: self.style.name.clone(),
            strategy: self.cfg.strategy,
            display: self.strategy.display(),
            stick: self.stick,
            last_photo: self.photos_taken.last().map(|p| p.1.clone()),
            photos: self.photos_taken.len(),
            events: self.events[start..].to_vec(),
            events_total: self.events.len(),
            recording: self.recording.clone(),
            frame: self
                .latest_frame
                .as_ref()
                .map(|f| (f.index, f.image.clone())),
            pose: self.pose,
            home: self.home,
            tau: self.cfg.search.tau,
            flight_time_s: match (self.mode.airborne(), self.took_off_at) {
                (true, Some(at)) => now - at,
                _ => 0.0,
            },
            operator_lost_landing_in: self.failsafes.landing_in(now),
            battery_thresholds: [
                self.cfg.failsafe.battery_warn_pct,
                self.cfg.failsafe.battery_land_pct,
            ],
            auto_queued: self.auto_queued,
            target: self.style.target,
        };
        self.snapshot.send_replace(snap);
    }
}
