//! Tests of `failsafes`.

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
