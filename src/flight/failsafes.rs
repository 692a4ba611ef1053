//! The failsafes that watch the link, the battery, vision and the operator: each reading goes in, and
//! what should happen comes out as actions. They never fly; the core applies the
//! actions, and abort and manual input still win over them (docs/safety.md).

use super::events::EventKind;
use crate::config::settings::FailsafeSettings;
use crate::drone::LinkHealth;

/// How the battery stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BatteryLevel {
    /// Above the warning.
    Good,
    /// At or below the warning.
    Low,
    /// At or below the landing threshold.
    Critical,
}

/// Percentage points above the warning a battery must read to count as good again (a
/// fresh battery on the ground; noise near a threshold never re-warns).
const RECOVER_PCT: f64 = 5.0;

/// What changed in the battery's standing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BatteryChange {
    /// It fell to the warning.
    BecameLow,
    /// It fell to the landing threshold.
    BecameCritical,
    /// It reads good again (a swapped battery).
    Recovered,
}

/// Follows the battery readings and reports each threshold once as it is crossed. A
/// crossing counts only once the readings have stayed across it for
/// `failsafe.battery_confirm_s`: one bad reading (a sagging cell under a climb, a
/// corrupted or forged packet) neither lands the drone nor clears a warning.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BatteryWatch {
    level: BatteryLevel,
    /// Since when the readings have been at or below the warning, the landing
    /// threshold, and `RECOVER_PCT` above the warning (link seconds).
    below_warn: Option<f64>,
    below_land: Option<f64>,
    recovered: Option<f64>,
}

impl Default for BatteryWatch {
    fn default() -> Self {
        BatteryWatch {
            level: BatteryLevel::Good,
            below_warn: None,
            below_land: None,
            recovered: None,
        }
    }
}

/// `since` kept while `holds`, started at `now` when it begins to, cleared when not.
fn held(since: Option<f64>, holds: bool, now: f64) -> Option<f64> {
    match (holds, since) {
        (false, _) => None,
        (true, Some(t)) => Some(t),
        (true, None) => Some(now),
    }
}

impl BatteryWatch {
    /// The standing now.
    pub fn level(&self) -> BatteryLevel {
        self.level
    }

    /// Takes one reading at `now` (seconds on the link's clock).
    pub fn read(&mut self, pct: f64, now: f64, s: &FailsafeSettings) -> Option<BatteryChange> {
        if !pct.is_finite() {
            return None;
        }
        self.below_warn = held(self.below_warn, pct <= s.battery_warn_pct, now);
        self.below_land = held(self.below_land, pct <= s.battery_land_pct, now);
        self.recovered = held(self.recovered, pct > s.battery_warn_pct + RECOVER_PCT, now);
        let confirmed = |since: Option<f64>| since.is_some_and(|t| now - t >= s.battery_confirm_s);
        let (level, change) = match self.level {
            BatteryLevel::Good | BatteryLevel::Low if confirmed(self.below_land) => {
                (BatteryLevel::Critical, BatteryChange::BecameCritical)
            }
            BatteryLevel::Good if confirmed(self.below_warn) => {
                (BatteryLevel::Low, BatteryChange::BecameLow)
            }
            BatteryLevel::Low | BatteryLevel::Critical if confirmed(self.recovered) => {
                (BatteryLevel::Good, BatteryChange::Recovered)
            }
            _ => return None,
        };
        self.level = level;
        Some(change)
    }
}

/// What a failsafe asks of the core.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum FailsafeAction {
    /// Tell the operator.
    Say(EventKind, String),
    /// In auto: leave it, saying why, and hover now.
    HoverIfAuto(&'static str),
    /// Stop the search, drop manual input and any operator-lost countdown, and land.
    Land(&'static str),
    /// Hover (leaving auto), say why, and start a fresh vision worker.
    RestartVision(String),
    /// The operator stayed lost for the whole grace: land.
    GraceOver,
}

/// The link, battery and vision watches of one flight.
#[derive(Debug, Clone)]
pub(crate) struct Failsafes {
    settings: FailsafeSettings,
    link_lost: bool,
    battery: BatteryWatch,
    /// Since when a frame given to vision has had no answer.
    unanswered_since: Option<f64>,
    /// Since when the operator is lost, while the landing countdown runs.
    operator_lost_at: Option<f64>,
}

impl Failsafes {
    /// The watches, with the profile's thresholds.
    pub fn new(settings: FailsafeSettings) -> Failsafes {
        Failsafes {
            settings,
            link_lost: false,
            battery: BatteryWatch::default(),
            unanswered_since: None,
            operator_lost_at: None,
        }
    }

    /// The operator is lost at `now`: the landing countdown starts; false if it already
    /// runs (a hangup comes twice: the signal and the screen).
    pub fn operator_lost(&mut self, now: f64) -> bool {
        if self.operator_lost_at.is_some() {
            return false;
        }
        self.operator_lost_at = Some(now);
        true
    }

    /// Whether the operator-lost countdown runs.
    pub fn operator_countdown(&self) -> bool {
        self.operator_lost_at.is_some()
    }

    /// A word from the operator, or a landing: the countdown stops.
    pub fn operator_back(&mut self) {
        self.operator_lost_at = None;
    }

    /// Seconds left before the operator-lost landing, while the countdown runs.
    pub fn landing_in(&self, now: f64) -> Option<f64> {
        self.operator_lost_at
            .map(|at| (at + self.settings.operator_lost_grace_s - now).max(0.0))
    }

    /// The countdown at `now`: over once the grace has passed.
    pub fn operator(&mut self, now: f64) -> Vec<FailsafeAction> {
        match self.operator_lost_at {
            Some(at) if now - at >= self.settings.operator_lost_grace_s => {
                self.operator_lost_at = None;
                vec![FailsafeAction::GraceOver]
            }
            _ => Vec::new(),
        }
    }

    /// Whether the link counts as lost now.
    pub fn link_lost(&self) -> bool {
        self.link_lost
    }

    /// How the battery stands.
    pub fn battery_level(&self) -> BatteryLevel {
        self.battery.level()
    }

    /// One telemetry sample's link health: lost once telemetry or video is silent longer
    /// than `link_lost_s` (hover, leave auto), restored once both are back (stay manual).
    pub fn link(&mut self, h: &LinkHealth) -> Vec<FailsafeAction> {
        let limit = self.settings.link_lost_s;
        let video = h.since_frame_s.filter(|s| *s > limit);
        let silent = h.since_telemetry_s > limit;
        if (silent || video.is_some()) && !self.link_lost {
            self.link_lost = true;
            let what = if silent {
                format!("no telemetry for {:.1} s", h.since_telemetry_s)
            } else {
                format!("no video for {:.1} s", video.unwrap_or_default())
            };
            vec![
                FailsafeAction::Say(EventKind::LinkLost, format!("link lost: {what}")),
                FailsafeAction::HoverIfAuto("link lost: hovering"),
            ]
        } else if !silent && video.is_none() && self.link_lost {
            self.link_lost = false;
            vec![FailsafeAction::Say(
                EventKind::LinkRestored,
                "telemetry and video are back; still manual (f resumes)".into(),
            )]
        } else {
            Vec::new()
        }
    }

    /// One battery reading at `now`: a warning at the low threshold; at the critical one
    /// the search stops and the drone lands (each once confirmed).
    pub fn battery(&mut self, pct: f64, now: f64) -> Vec<FailsafeAction> {
        let s = self.settings;
        match self.battery.read(pct, now, &s) {
            Some(BatteryChange::BecameLow) => vec![FailsafeAction::Say(
                EventKind::BatteryLow,
                format!(
                    "battery {pct:.0} % (warning at {:.0} %): land soon; it lands itself at {:.0} %",
                    s.battery_warn_pct, s.battery_land_pct
                ),
            )],
            Some(BatteryChange::BecameCritical) => vec![
                FailsafeAction::Say(
                    EventKind::BatteryCritical,
                    format!(
                        "battery {pct:.0} % (landing at {:.0} %): search stopped, landing",
                        s.battery_land_pct
                    ),
                ),
                FailsafeAction::Land("battery critical: landing"),
            ],
            Some(BatteryChange::Recovered) | None => Vec::new(),
        }
    }

    /// A frame went to vision at `now` (the wait for an answer starts, if not started).
    pub fn vision_asked(&mut self, now: f64) {
        self.unanswered_since.get_or_insert(now);
    }

    /// Vision answered (with a view or an error).
    pub fn vision_answered(&mut self) {
        self.unanswered_since = None;
    }

    /// Vision is stalled when frames went in but no answer came for `vision_stall_s`
    /// during auto (frames that stop coming are the link's failsafe).
    pub fn vision(&mut self, now: f64, auto: bool) -> Vec<FailsafeAction> {
        let Some(since) = self.unanswered_since else {
            return Vec::new();
        };
        let quiet = now - since;
        if auto && quiet > self.settings.vision_stall_s {
            self.vision_failed(format!("no observation for {quiet:.1} s"))
        } else {
            Vec::new()
        }
    }

    /// The vision worker is gone or stalled (`why`): restart it.
    pub fn vision_failed(&mut self, why: String) -> Vec<FailsafeAction> {
        self.unanswered_since = None;
        vec![FailsafeAction::RestartVision(why)]
    }
}

#[cfg(test)]
mod tests;
