//! The failsafes that watch the link, the battery, vision and the operator: each reading goes in, and
//! what should happen comes out as actions. They never fly; the core applies the
//! actions, and abort and manual input still win over them (docs/safety.md).

use super::events::EventKind;
use crate::config::settings::FailsafeSettings;
use crate::drone::LinkHealth;

/// How the battery stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatteryLevel {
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
pub enum BatteryChange {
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
pub struct BatteryWatch {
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
pub enum FailsafeAction {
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
pub struct Failsafes {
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
mod tests {
    use super::*;

    fn health(telemetry_s: f64, frame_s: Option<f64>) -> LinkHealth {
        LinkHealth {
            since_telemetry_s: telemetry_s,
            since_frame_s: frame_s,
            ..LinkHealth::default()
        }
    }

    #[test]
    fn the_link_is_lost_once_and_restored_once() {
        let mut f = Failsafes::new(FailsafeSettings::default());
        assert!(f.link(&health(0.1, Some(0.1))).is_empty());
        let lost = f.link(&health(1.5, Some(0.1)));
        assert!(
            matches!(&lost[0], FailsafeAction::Say(EventKind::LinkLost, m) if m.contains("no telemetry for 1.5 s"))
        );
        assert_eq!(lost[1], FailsafeAction::HoverIfAuto("link lost: hovering"));
        assert!(f.link_lost());
        assert!(f.link(&health(2.0, None)).is_empty(), "said once");
        let back = f.link(&health(0.0, Some(0.0)));
        assert!(matches!(
            &back[..],
            [FailsafeAction::Say(EventKind::LinkRestored, _)]
        ));
        assert!(!f.link_lost());
        // Video alone going silent loses the link too.
        let video = f.link(&health(0.0, Some(3.0)));
        assert!(matches!(&video[0], FailsafeAction::Say(_, m) if m.contains("no video for 3.0 s")));
    }

    /// Thresholds acted on at the first reading across them.
    fn at_once() -> FailsafeSettings {
        FailsafeSettings {
            battery_confirm_s: 0.0,
            ..FailsafeSettings::default()
        }
    }

    #[test]
    fn a_critical_battery_lands_after_one_warning() {
        let mut f = Failsafes::new(at_once());
        assert!(f.battery(80.0, 0.0).is_empty());
        assert!(matches!(
            &f.battery(29.0, 1.0)[..],
            [FailsafeAction::Say(EventKind::BatteryLow, _)]
        ));
        assert!(f.battery(28.0, 2.0).is_empty());
        let critical = f.battery(15.0, 3.0);
        assert_eq!(
            critical[1],
            FailsafeAction::Land("battery critical: landing")
        );
        assert_eq!(f.battery_level(), BatteryLevel::Critical);
    }

    #[test]
    fn the_operator_lost_countdown_starts_once_and_lands_after_the_grace() {
        let mut f = Failsafes::new(FailsafeSettings::default());
        assert!(f.operator(100.0).is_empty(), "no countdown");
        assert!(f.operator_lost(5.0));
        assert!(
            !f.operator_lost(5.5),
            "the second hangup does not restart it"
        );
        assert_eq!(f.landing_in(7.0), Some(8.0));
        assert!(f.operator(14.9).is_empty());
        assert_eq!(f.operator(15.0), vec![FailsafeAction::GraceOver]);
        assert!(!f.operator_countdown());
        assert!(f.operator_lost(20.0));
        f.operator_back();
        assert!(f.operator(100.0).is_empty(), "a key stopped it");
    }

    #[test]
    fn vision_stalls_only_in_auto_and_only_while_a_frame_waits() {
        let mut f = Failsafes::new(FailsafeSettings::default());
        assert!(f.vision(10.0, true).is_empty(), "nothing asked yet");
        f.vision_asked(1.0);
        f.vision_asked(1.5);
        assert!(f.vision(3.0, false).is_empty(), "manual: no stall");
        assert!(f.vision(1.9, true).is_empty(), "not yet");
        let stalled = f.vision(3.0, true);
        assert!(matches!(&stalled[..], [FailsafeAction::RestartVision(w)] if w.contains("2.0 s")));
        assert!(
            f.vision(9.0, true).is_empty(),
            "the wait starts again with the next frame"
        );
        f.vision_asked(10.0);
        f.vision_answered();
        assert!(f.vision(20.0, true).is_empty());
    }

    #[test]
    fn each_threshold_is_reported_once_on_the_way_down() {
        let s = at_once();
        let mut w = BatteryWatch::default();
        let mut changes = Vec::new();
        for (i, pct) in [
            80.0, 31.0, 30.0, 29.5, 30.4, 29.0, 16.0, 15.0, 14.0, 15.5, 12.0,
        ]
        .into_iter()
        .enumerate()
        {
            if let Some(c) = w.read(pct, i as f64, &s) {
                changes.push((pct, c));
            }
        }
        assert_eq!(
            changes,
            vec![
                (30.0, BatteryChange::BecameLow),
                (15.0, BatteryChange::BecameCritical)
            ]
        );
        assert_eq!(w.level(), BatteryLevel::Critical);
    }

    #[test]
    fn a_sudden_drop_goes_straight_to_critical_and_a_fresh_battery_recovers() {
        let s = at_once();
        let mut w = BatteryWatch::default();
        assert_eq!(w.read(10.0, 0.0, &s), Some(BatteryChange::BecameCritical));
        assert_eq!(w.read(33.0, 1.0, &s), None, "within the recovery margin");
        assert_eq!(w.read(95.0, 2.0, &s), Some(BatteryChange::Recovered));
        assert_eq!(w.read(f64::NAN, 3.0, &s), None);
        assert_eq!(w.level(), BatteryLevel::Good);
    }

    #[test]
    fn a_low_reading_counts_only_once_it_has_held_for_the_confirmation_time() {
        let s = FailsafeSettings::default();
        assert_eq!(s.battery_confirm_s, 3.0);
        let mut w = BatteryWatch::default();
        // One reading of 9 % among readings of 98 % (a bad packet): nothing happens.
        for (t, pct) in [
            (0.0, 98.0),
            (0.1, 9.0),
            (0.2, 98.0),
            (3.5, 98.0),
            (4.0, 98.0),
        ] {
            assert_eq!(w.read(pct, t, &s), None, "{pct} at {t}");
        }
        assert_eq!(w.level(), BatteryLevel::Good);
        // Readings that stay at 9 % land it 3 s after the first.
        let mut landed_at = None;
        for i in 0..50 {
            let t = 10.0 + i as f64 * 0.1;
            if w.read(9.0, t, &s) == Some(BatteryChange::BecameCritical) {
                landed_at.get_or_insert(t);
            }
        }
        let t = landed_at.expect("critical once confirmed");
        assert!((t - 13.0).abs() < 0.05, "{t}");
        // A forged full reading does not clear it either.
        assert_eq!(w.read(100.0, 15.0, &s), None);
        assert_eq!(w.read(9.0, 15.1, &s), None);
        assert_eq!(w.level(), BatteryLevel::Critical);
    }
}
