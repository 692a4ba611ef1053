//! Failsafe thresholds (the profile's `[failsafe]`) and the battery watch. The flight
//! core acts on them; docs/safety.md lists every failsafe and the test that proves it.

use crate::config::settings::FailsafeSettings;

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

/// Follows the battery readings and reports each threshold once as it is crossed.
#[derive(Debug, Clone, Copy)]
pub struct BatteryWatch {
    level: BatteryLevel,
}

impl Default for BatteryWatch {
    fn default() -> Self {
        BatteryWatch {
            level: BatteryLevel::Good,
        }
    }
}

impl BatteryWatch {
    /// The standing now.
    pub fn level(&self) -> BatteryLevel {
        self.level
    }

    /// Takes one reading.
    pub fn read(&mut self, pct: f64, s: &FailsafeSettings) -> Option<BatteryChange> {
        if !pct.is_finite() {
            return None;
        }
        let (level, change) = match self.level {
            _ if pct <= s.battery_land_pct && self.level != BatteryLevel::Critical => {
                (BatteryLevel::Critical, Some(BatteryChange::BecameCritical))
            }
            BatteryLevel::Good if pct <= s.battery_warn_pct => {
                (BatteryLevel::Low, Some(BatteryChange::BecameLow))
            }
            BatteryLevel::Low | BatteryLevel::Critical
                if pct > s.battery_warn_pct + RECOVER_PCT =>
            {
                (BatteryLevel::Good, Some(BatteryChange::Recovered))
            }
            l => (l, None),
        };
        self.level = level;
        change
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_threshold_is_reported_once_on_the_way_down() {
        let s = FailsafeSettings::default();
        let mut w = BatteryWatch::default();
        let mut changes = Vec::new();
        for pct in [
            80.0, 31.0, 30.0, 29.5, 30.4, 29.0, 16.0, 15.0, 14.0, 15.5, 12.0,
        ] {
            if let Some(c) = w.read(pct, &s) {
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
        let s = FailsafeSettings::default();
        let mut w = BatteryWatch::default();
        assert_eq!(w.read(10.0, &s), Some(BatteryChange::BecameCritical));
        assert_eq!(w.read(33.0, &s), None, "within the recovery margin");
        assert_eq!(w.read(95.0, &s), Some(BatteryChange::Recovered));
        assert_eq!(w.read(f64::NAN, &s), None);
        assert_eq!(w.level(), BatteryLevel::Good);
    }
}
