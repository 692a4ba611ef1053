//! The flight status: the mode, where the drone took off (home, and the geofence around
//! it), whether the vehicle's autopilot took control back, and auto view finding queued
//! during the take-off climb.

use super::config::CoreConfig;
use crate::drone::{Fence, Pose};
use crate::flight::mode::Mode;

/// Seconds between two geofence events while the fence keeps cutting.
const FENCE_REPORT_EVERY_S: f64 = 3.0;

/// What the flight is doing, and where it started.
#[derive(Debug, Clone)]
pub(super) struct FlightStatus {
    mode: Mode,
    home: Option<[f64; 3]>,
    fence: Fence,
    fence_reported_at: Option<f64>,
    took_off_at: Option<f64>,
    /// When auto view finding last started, flight seconds.
    auto_started: Option<f64>,
    /// `f` during the take-off climb: auto starts at the first steady hover.
    auto_queued: bool,
    /// Why the vehicle is not flying the station's sticks, when its autopilot took
    /// control back (until the next take-off): auto is refused meanwhile.
    control_lost: Option<String>,
}

impl FlightStatus {
    /// Disarmed, never flown, with the profile's fence around the scene's volume.
    pub(super) fn new(cfg: &CoreConfig) -> FlightStatus {
        FlightStatus {
            mode: Mode::Disarmed,
            home: None,
            fence: fence_of(cfg),
            fence_reported_at: None,
            took_off_at: None,
            auto_started: None,
            auto_queued: false,
            control_lost: None,
        }
    }

    pub(super) fn mode(&self) -> Mode {
        self.mode
    }

    pub(super) fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// In the air and not already coming down: a landing can be asked for.
    pub(super) fn can_land(&self) -> bool {
        self.mode.airborne() && self.mode != Mode::Landing
    }

    /// The take-off has begun at `now`: home (and the fence's centre) is set from the
    /// next fresh telemetry, since the pose may not have been read yet.
    pub(super) fn taking_off(&mut self, now: f64) {
        self.mode = Mode::TakingOff;
        self.control_lost = None;
        self.home = None;
        self.took_off_at = Some(now);
    }

    /// Found in the air without a take-off from here: the flight time runs from `now`
    /// unless it already ran.
    pub(super) fn in_the_air_since(&mut self, now: f64) {
        self.took_off_at.get_or_insert(now);
    }

    /// Sets home at `pose` once after a take-off, the fence centred there.
    pub(super) fn home_if_unset(&mut self, pose: Pose, cfg: &CoreConfig) {
        if self.took_off_at.is_some() && self.home.is_none() {
            self.home = Some(pose.xyz());
            self.fence = fence_of(cfg).homed([pose.x, pose.y]);
        }
    }

    pub(super) fn home(&self) -> Option<[f64; 3]> {
        self.home
    }

    pub(super) fn fence(&self) -> Fence {
        self.fence
    }

    /// Whether a geofence cut at `now` is to be told (at most every
    /// `FENCE_REPORT_EVERY_S`); noted as told when it is.
    pub(super) fn fence_report_due(&mut self, now: f64) -> bool {
        let due = self
            .fence_reported_at
            .is_none_or(|at| now - at >= FENCE_REPORT_EVERY_S);
        if due {
            self.fence_reported_at = Some(now);
        }
        due
    }

    /// Seconds since the take-off, 0 before one.
    pub(super) fn since_take_off(&self, now: f64) -> f64 {
        self.took_off_at.map_or(0.0, |at| now - at)
    }

    /// Seconds since take-off while in the air, else 0.
    pub(super) fn flight_time(&self, now: f64) -> f64 {
        match (self.mode.airborne(), self.took_off_at) {
            (true, Some(at)) => now - at,
            _ => 0.0,
        }
    }

    pub(super) fn took_off_at(&self) -> Option<f64> {
        self.took_off_at
    }

    pub(super) fn auto_started(&self) -> Option<f64> {
        self.auto_started
    }

    /// Auto view finding starts at `now`.
    pub(super) fn start_auto(&mut self, now: f64) {
        self.mode = Mode::Auto;
        self.auto_started = Some(now);
    }

    pub(super) fn auto_queued(&self) -> bool {
        self.auto_queued
    }

    pub(super) fn queue_auto(&mut self) {
        self.auto_queued = true;
    }

    /// Unqueues auto view finding; whether it was queued.
    pub(super) fn unqueue_auto(&mut self) -> bool {
        std::mem::take(&mut self.auto_queued)
    }

    /// The vehicle's autopilot took control back (`why`): auto is off until the next
    /// take-off, and nothing stays queued.
    pub(super) fn lose_control(&mut self, why: String) {
        self.control_lost = Some(why);
        self.auto_queued = false;
    }

    pub(super) fn control_lost(&self) -> bool {
        self.control_lost.is_some()
    }
}

fn fence_of(cfg: &CoreConfig) -> Fence {
    Fence::new(
        cfg.volume,
        cfg.fence.max_altitude_m,
        cfg.fence.max_distance_m,
    )
}
