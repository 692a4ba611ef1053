//! Every key is answered: `f` during the take-off climb is queued and taken at the first
//! steady hover, and an intent that cannot act now says why in the event log.

mod support;

use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::drone::Stick;
use skyframe::flight::drive::Driver;
use skyframe::flight::{EventKind, FlightCore, Intent, Mode};
use skyframe::setup::{self, SimFlight};
use skyframe::sim::link::SimLink;
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;

fn core() -> FlightCore {
    core_of(&portrait())
}

/// The portrait, flown by the servo on the geometry.
fn portrait() -> SimFlight {
    SimFlight::new(
        Scene::builtin("portrait").unwrap().unwrap(),
        Style::builtin("single-thirds").unwrap(),
        StrategyKind::Servo,
        Detector::Truth,
    )
}

/// A core on `f`'s simulator.
fn core_of(f: &SimFlight) -> FlightCore {
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(f)).unwrap();
    let truth = sim.truth_source();
    setup::core_on(f, Box::new(sim), truth).unwrap()
}

fn tick(core: &mut FlightCore) {
    core.link_mut().advance(1.0 / 30.0).unwrap();
    core.tick(1.0 / 30.0);
}

/// The detail of the last event, after `intent`, when it is of `kind`.
fn answer(core: &mut FlightCore, intent: Intent) -> (EventKind, String) {
    let before = core.events().len();
    core.handle(intent.clone());
    let new = &core.events()[before..];
    let e = new
        .last()
        .unwrap_or_else(|| panic!("{intent:?} in {:?} went unanswered", core.mode()));
    (e.kind, e.detail.clone())
}

#[test]
fn auto_asked_for_during_the_climb_starts_at_the_first_steady_hover() {
    let mut core = core();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    tick(&mut core);
    assert_eq!(core.mode(), Mode::TakingOff);
    let (kind, detail) = answer(&mut core, Intent::StartAuto);
    assert_eq!(kind, EventKind::Takeoff);
    assert!(detail.contains("queued"), "{detail}");
    core.publish();
    assert!(core.subscribe().borrow().auto_queued, "the screen is told");
    let mut ticks = 0;
    while core.mode() == Mode::TakingOff {
        tick(&mut core);
        ticks += 1;
        assert!(ticks < 900, "never left the climb");
    }
    assert_eq!(core.mode(), Mode::Auto, "auto starts at the hover");
    core.publish();
    assert!(!core.subscribe().borrow().auto_queued);
}

#[test]
fn a_queued_auto_is_cancelled_by_f_again_or_by_an_abort() {
    for cancel in [Intent::StartAuto, Intent::Abort, Intent::Land] {
        let mut core = core();
        core.handle(Intent::Arm);
        core.handle(Intent::TakeOff);
        tick(&mut core);
        core.handle(Intent::StartAuto);
        let (_, detail) = answer(&mut core, cancel.clone());
        assert!(
            detail.contains("cancelled") || cancel == Intent::Land,
            "{cancel:?}: {detail}"
        );
        let mut ticks = 0;
        while core.mode() == Mode::TakingOff && ticks < 900 {
            tick(&mut core);
            ticks += 1;
        }
        assert_ne!(core.mode(), Mode::Auto, "{cancel:?} left auto queued");
    }
}

#[test]
fn intents_that_cannot_act_now_say_why() {
    let mut core = core();
    let push = Stick {
        pitch: 0.5,
        ..Stick::HOVER
    };
    // On the ground, disarmed.
    assert!(answer(&mut core, Intent::TakeOff).1.contains("arm first"));
    assert!(answer(&mut core, Intent::Land).1.contains("on the ground"));
    assert!(answer(&mut core, Intent::StartAuto)
        .1
        .contains("take off first"));
    assert!(answer(&mut core, Intent::Manual(push))
        .1
        .contains("only in the air"));
    assert!(answer(&mut core, Intent::Emergency)
        .1
        .contains("not running"));
    assert_eq!(core.mode(), Mode::Disarmed, "nothing was cut");
    // Climbing.
    core.handle(Intent::Arm);
    assert!(answer(&mut core, Intent::Arm).1.contains("already armed"));
    core.handle(Intent::TakeOff);
    tick(&mut core);
    assert!(answer(&mut core, Intent::Manual(push))
        .1
        .contains("once it hovers"));
    assert!(answer(&mut core, Intent::TakeOff)
        .1
        .contains("already in the air"));
    // Landing.
    while core.mode() == Mode::TakingOff {
        tick(&mut core);
    }
    core.handle(Intent::Land);
    assert_eq!(core.mode(), Mode::Landing);
    assert!(answer(&mut core, Intent::Land)
        .1
        .contains("already landing"));
    assert!(answer(&mut core, Intent::TakeOff)
        .1
        .contains("once it is on the ground"));
    assert!(answer(&mut core, Intent::StartAuto).1.contains("landing"));
    assert!(answer(&mut core, Intent::Disarm)
        .1
        .contains("cannot disarm in the air"));
}

#[test]
fn a_photo_s_flight_time_counts_from_take_off_and_the_link_clock_is_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let store = skyframe::record::photos::PhotoStore::open(dir.path()).unwrap();
    let mut store = skyframe::record::photo_queue::PhotoQueue::start(store, true).unwrap();
    let mut core = core();
    let mut driver = Driver::new(&mut core, Some(&mut store), Vec::new());
    // Five seconds on the ground first, as an operator takes before arming.
    for _ in 0..150 {
        driver.step(1.0 / 30.0).unwrap();
    }
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    let took_off = driver.snapshot().t;
    while driver.snapshot().mode == Mode::TakingOff {
        driver.step(1.0 / 30.0).unwrap();
    }
    for _ in 0..30 {
        driver.step(1.0 / 30.0).unwrap();
    }
    // The photo store is the driver's: the capture key's photo is kept there.
    driver.give(Intent::Capture);
    drop(driver);
    let e = core.events().last().unwrap();
    let (kind, detail) = (e.kind, e.detail.clone());
    assert_eq!(kind, EventKind::Captured, "{detail}");
    // "photo 1 in DIR/: PATH (why, E ...)"
    assert!(detail.starts_with("photo 1 in "), "{detail}");
    let photo = detail
        .split(": ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap();
    let folder = detail["photo 1 in ".len()..].split(": ").next().unwrap();
    assert_eq!(
        std::path::Path::new(photo).parent().unwrap(),
        std::path::Path::new(folder.trim_end_matches('/'))
    );
    let side: serde_json::Value = serde_json::from_slice(
        &std::fs::read(std::path::Path::new(photo).with_extension("json")).unwrap(),
    )
    .unwrap();
    let flight = side["flight_time_s"].as_f64().unwrap();
    let link = side["link_time_s"].as_f64().unwrap();
    assert!((flight - (core.now() - took_off)).abs() < 0.05, "{flight}");
    assert!((link - core.now()).abs() < 0.05, "{link}");
    assert!(
        link - flight >= 4.9,
        "the time on the ground is not flight time: flight {flight} link {link} took off at {took_off}"
    );
}

#[test]
fn a_capture_with_no_photo_folder_says_so_and_nothing_is_counted() {
    let mut core = core();
    let rx = core.subscribe();
    let mut driver = Driver::new(&mut core, None, Vec::new());
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    while driver.snapshot().mode == Mode::TakingOff {
        driver.step(1.0 / 30.0).unwrap();
    }
    for _ in 0..10 {
        driver.step(1.0 / 30.0).unwrap();
    }
    driver.give(Intent::Capture);
    let snap = rx.borrow().clone();
    let last = driver.core().event_log().reader().read().pop().unwrap();
    assert_eq!(last.kind, EventKind::Error, "{last:?}");
    assert!(last.detail.contains("no photo folder"), "{last:?}");
    assert_eq!(snap.photos, 0);
}

#[test]
fn the_tilt_keys_turn_the_gimbal_by_hand_leave_auto_and_say_why_without_one() {
    // No gimbal (the simulator's default camera keeps its tilt): said, nothing moves.
    let mut fixed = core();
    fixed.handle(Intent::Arm);
    fixed.handle(Intent::TakeOff);
    while fixed.mode() == Mode::TakingOff {
        tick(&mut fixed);
    }
    assert!(answer(&mut fixed, Intent::Tilt(5.0))
        .1
        .contains("no gimbal to tilt"));
    // With the simulator's gimbal: a press in auto is manual input, as a stick is.
    let mut f = portrait();
    f.tuning.gimbal.simulated = true;
    let mut core = core_of(&f);
    let snap = core.subscribe();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    while core.mode() != Mode::Manual {
        tick(&mut core);
    }
    core.handle(Intent::StartAuto);
    for _ in 0..10 {
        tick(&mut core);
    }
    assert_eq!(core.mode(), Mode::Auto);
    let asked_before = snap.borrow().tilt.and_then(|t| t.asked_deg);
    let from = asked_before
        .or(snap.borrow().tilt.and_then(|t| t.pitch_deg))
        .unwrap();
    core.handle(Intent::Tilt(-5.0));
    assert_eq!(core.mode(), Mode::Manual, "a tilt by hand leaves auto");
    for _ in 0..30 {
        tick(&mut core);
    }
    let t = snap.borrow().tilt.expect("the tilt is shown");
    assert!(t.answering);
    let asked = t.asked_deg.unwrap();
    assert!((asked - (from - 5.0)).abs() < 1e-9, "{asked} from {from}");
    let pitch = t.pitch_deg.unwrap();
    assert!((pitch - asked).abs() < 0.5, "the gimbal got there: {pitch}");
    // Far past its end: clamped to the range, a press at a time.
    for _ in 0..40 {
        core.handle(Intent::Tilt(-5.0));
    }
    tick(&mut core);
    assert_eq!(snap.borrow().tilt.unwrap().asked_deg, Some(-90.0));
}
