//! The flight core: one tick reads the link, runs vision on the newest frame, scores
//! it, lets the mode machine and the strategy decide, clamps the stick, sends it, and
//! publishes a Snapshot. It is the only writer of commands.
//!
//! Priority, highest first: emergency, abort and manual input, the view finder. An
//! abort or manual stick during auto leaves auto in the same tick with a hover.

mod config;
mod finding;
mod gimbal;
mod guide;
mod intents;
mod photos;
mod publish;
mod refusal;
mod safety;
mod sight;
mod status;
mod stills;
mod tick_clock;
mod vehicle;

pub use config::CoreConfig;
pub use photos::DISK_STALL_S;
pub use refusal::Refusal;

use guide::Guide;
use photos::{Photos, Stall};
use sight::Sight;
use status::FlightStatus;

use super::capture::Capture;
use super::events::{Event, EventKind, EventLog};
use super::failsafes::BatteryLevel;
use super::failsafes::{FailsafeAction, Failsafes};
use super::intent::Intent;
use super::mode::{Mode, Phase};
use super::snapshot::Snapshot;
use super::viewfinder::{Seen, Shot, ViewFinder};
use crate::compose::{Layout, Score, ScoreReport, Style};
use crate::config::settings::{FailsafeSettings, SearchParams, StrategyKind};
use crate::drone::{FlightState, Frame, Mount, Pose, Stick, StickRates, Telemetry};
use crate::finder::View;
use crate::link::{Link, LinkNote};
use crate::vision::worker::{Outcome, VisionWorker};
use std::sync::Arc;
use tokio::sync::watch;

/// The flight core.
pub struct FlightCore {
    cfg: CoreConfig,
    link: Box<dyn Link>,
    link_name: String,
    vision: VisionWorker,
    finder: ViewFinder,
    style: Style,
    /// The mode, home and fence, control lost, auto queued.
    status: FlightStatus,
    /// What vision saw, and the subject count.
    sight: Sight,
    /// Photos taken, saved, and waiting for the photo sink.
    photos: Photos,
    /// The event log, kept here whole and streamed to its readers through `log`.
    events: Vec<Event>,
    log: EventLog,
    /// The newest Snapshot, shared: published once a tick, read by reference.
    snapshot: watch::Sender<Arc<Snapshot>>,
    telemetry: Option<Telemetry>,
    pose: Pose,
    manual: Option<(Stick, f64)>,
    stick: Stick,
    ticks: u64,
    path_m: f64,
    /// The link health the log last recorded.
    logged_health: Option<crate::drone::LinkHealth>,
    recording: Option<String>,
    failsafes: Failsafes,
    /// The battery's rate of drain in the air, for the flight time left.
    drain: super::battery_drain::BatteryDrain,
    /// What the core has made of the vehicle's reports.
    vehicle: vehicle::VehicleWatch,
    /// The map's subjects and the coaching.
    guide: Guide,
    /// The vehicle's camera's stills asked for and come.
    stills: stills::Stills,
    /// The camera's gimbal, where the vehicle has one the station points.
    gimbal: gimbal::GimbalWatch,
    /// When the last tick was, on the link's clock.
    clock: tick_clock::TickClock,
}

impl FlightCore {
    /// A core on `link`, with vision `vision` (its photos go to the driver's photo sink).
    pub fn new(link: Box<dyn Link>, vision: VisionWorker, cfg: CoreConfig) -> FlightCore {
        let link_name = link.describe();
        let style = cfg.style.clone();
        let finder = ViewFinder::new(cfg.strategy, cfg.search);
        let (snapshot, _) = watch::channel(Arc::new(Snapshot::default()));
        let mut core = FlightCore {
            link,
            link_name,
            vision,
            finder,
            style,
            status: FlightStatus::new(&cfg),
            sight: Sight::default(),
            photos: Photos::default(),
            events: Vec::new(),
            log: EventLog::default(),
            snapshot,
            telemetry: None,
            pose: Pose::default(),
            manual: None,
            stick: Stick::HOVER,
            ticks: 0,
            path_m: 0.0,
            logged_health: None,
            recording: None,
            failsafes: Failsafes::new(cfg.failsafe),
            drain: Default::default(),
            vehicle: Default::default(),
            guide: Guide::default(),
            stills: Default::default(),
            gimbal: Default::default(),
            clock: Default::default(),
            cfg,
        };
        core.publish();
        core
    }

    /// A receiver of the snapshots published after each tick.
    pub fn subscribe(&self) -> watch::Receiver<Arc<Snapshot>> {
        self.snapshot.subscribe()
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.status.mode()
    }

    /// The whole event log.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The event log's stream: every reader of it reads it whole.
    pub fn event_log(&self) -> &EventLog {
        &self.log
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
        let event = Event { t, kind, detail };
        self.log.push(event.clone());
        self.events.push(event);
    }

    fn leave_auto(&mut self, why: &str) {
        if self.status.mode() == Mode::Auto {
            self.status.set_mode(Mode::Manual);
            self.finder.stand_down(Phase::Manual);
            self.event(EventKind::Manual, why.to_string());
        }
    }

    fn hover_now(&mut self) {
        self.stick = Stick::HOVER;
        if self.status.mode().airborne() {
            if let Err(e) = self.link.send(Stick::HOVER) {
                self.event(EventKind::Error, format!("hover not sent: {e}"));
            }
        }
    }

    /// One control tick, `dt` seconds after the last one as the caller means it. The
    /// core goes by the time its link's clock says passed (`TickClock`): a loop that
    /// runs late moves the search's timers on by the time that really passed.
    pub fn tick(&mut self, dt: f64) {
        self.ticks += 1;
        let now = self.link.now();
        let dt = self.clock.elapsed(now, dt);
        let actions = self.failsafes.operator(now);
        self.apply(actions);
        self.take_link_notes();
        self.take_stills();
        if let Some(t) = self.link.telemetry() {
            self.take_telemetry(t, dt);
        }
        self.watch_gimbal();
        let fresh = self.see();
        let actions = self.failsafes.vision(now, self.status.mode() == Mode::Auto);
        self.apply(actions);
        let counted = self.sight.count(fresh, dt);
        if let Some(count) = counted.found {
            self.event(
                EventKind::SubjectFound,
                format!("{count} subject(s) in view"),
            );
        }
        self.guide_on(dt, fresh);
        let stick = match self.status.mode() {
            Mode::Auto => self.auto_stick(dt, fresh, counted.changed),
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
        self.point_gimbal();
        self.publish();
    }

    /// Places the new frame's subjects on the map and, while the operator flies by hand
    /// with coaching on, asks the coach. It never touches the stick.
    fn guide_on(&mut self, dt: f64, fresh: bool) {
        let by_hand = self.status.mode() == Mode::Manual;
        if !by_hand {
            self.guide.not_by_hand();
        }
        if fresh {
            let view = self.view(&self.style, dt, self.sight.layout(), self.sight.score());
            self.guide.on_frame(&view, by_hand);
        }
    }

    /// Takes what the link has noted since the last tick.
    fn take_link_notes(&mut self) {
        while let Some(note) = self.link.take_note() {
            match note {
                LinkNote::Error(e) => self.event(EventKind::Error, format!("link: {e}")),
                LinkNote::Warning(w) => self.event(EventKind::Warning, format!("link: {w}")),
                LinkNote::Restarted(why) => self.restarted(&why),
                LinkNote::ControlLost(why) => {
                    let why = format!("the vehicle took control: {why}");
                    self.status.lose_control(why.clone());
                    if self.status.mode() == Mode::Auto {
                        self.leave_auto(&why);
                    } else {
                        self.event(EventKind::Error, why);
                    }
                }
            }
        }
    }

    /// How a frame taken now is tilted by the body, [pitch, roll] in degrees: zero on a
    /// gimbal, the telemetry's attitude on a body-mounted camera.
    fn tilt_now(&self) -> [f64; 2] {
        match (self.cfg.mount, self.telemetry) {
            (Mount::Body, Some(t)) => [t.pitch_deg, t.roll_deg],
            _ => [0.0; 2],
        }
    }

    /// Stops handing frames to vision, for good: a bench flight whose search has ended
    /// lands without anyone looking (the frames are then never drawn, and no vision
    /// failsafe waits on a frame that was not asked for). The last observation stays.
    pub fn stop_looking(&mut self) {
        self.sight.stop_looking();
    }

    /// Hands the newest frame to vision and takes what it saw; true when a new
    /// observation came (the sight says whether the body tilted its frame).
    fn see(&mut self) -> bool {
        if let Some(frame) = self.link.frame().filter(|_| self.sight.looking()) {
            let tilt = self.tilt_now();
            if let Some(at) = self.status.took_off_at() {
                self.vision.took_off(at);
            }
            self.vision.offer(frame.clone());
            self.sight.offered(frame, tilt);
            self.failsafes.vision_asked(self.link.now());
        }
        match self.vision.collect() {
            Some(Outcome::Seen(frame, Ok(layout))) => {
                let tilt = self.sight.tilt_of(frame.index);
                self.sight.observed(layout, tilt, &self.style, &self.cfg);
                self.sight.answered(frame);
                self.failsafes.vision_answered();
                true
            }
            Some(Outcome::Seen(frame, Err(e))) => {
                self.sight.answered(frame);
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
