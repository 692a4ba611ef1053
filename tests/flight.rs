//! The flight core and the view finder on the simulator: every strategy captures, the
//! servo on every scene, abort and manual input, repeatability, re-search, lost subjects,
//! wind, and the photo store.

mod support;

use skyframe::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
use skyframe::config::settings::{Limits, StrategyKind};
use skyframe::drone::Stick;
use skyframe::flight::drive::Driver;
use skyframe::flight::headless::{FlightReport, HeadlessOptions};
use skyframe::flight::sink::SinkContext;
use skyframe::flight::{EventKind, FlightCore, Intent, Mode, Phase};
use skyframe::record::photo_queue::PhotoQueue;
use skyframe::record::photos::PhotoStore;
use skyframe::setup::{self, sim_core, SimFlight};
use skyframe::sim::link::SimLink;
use skyframe::sim::scene::{Scene, Wind};
use skyframe::vision::Detector;
use support::spy::{Sent, Spy};

fn scene(name: &str) -> Scene {
    Scene::builtin(name).unwrap().unwrap()
}

fn flight(scene: Scene, style: &str, strategy: StrategyKind, detector: Detector) -> SimFlight {
    SimFlight::new(scene, Style::builtin(style).unwrap(), strategy, detector)
}

fn fly(f: &SimFlight, max_time: f64, photos: &std::path::Path) -> FlightReport {
    let store = PhotoStore::open(photos).unwrap();
    setup::fly(
        f,
        Some(store),
        &HeadlessOptions {
            max_time,
            trace: None,
            captures: 1,
            look_while_landing: true,
        },
    )
    .unwrap()
}

fn final_e(r: &FlightReport) -> f64 {
    r.final_score.as_ref().map_or(0.0, |s| s.score.e)
}

#[test]
fn every_strategy_captures_the_portrait_in_every_style_it_can_fly() {
    let dir = tempfile::tempdir().unwrap();
    for strategy in StrategyKind::ALL {
        for style in Style::BUILTIN {
            // Algorithm 1 as printed steers to a third point and only scales that move
            // by the balance: it flies single-thirds, not the centred styles
            // (docs/paper.md; tests/bench_paper.rs holds the circles case).
            if strategy == StrategyKind::PaperAlg1 && style != "single-thirds" {
                continue;
            }
            let r = fly(
                &flight(scene("portrait"), style, strategy, Detector::Truth),
                90.0,
                dir.path(),
            );
            assert!(
                r.captured,
                "{strategy:?} / {style}: {} at E {}",
                r.phase,
                final_e(&r)
            );
            assert_eq!(r.phase, "converged");
            let kinds: Vec<_> = r.events.iter().map(|e| e.kind).collect();
            for k in [
                EventKind::Armed,
                EventKind::Takeoff,
                EventKind::SubjectFound,
                EventKind::Converged,
                EventKind::Captured,
                EventKind::Landing,
                EventKind::Landed,
            ] {
                assert!(
                    kinds.contains(&k),
                    "{strategy:?} / {style}: no {k:?} in {kinds:?}"
                );
            }
        }
    }
}

#[test]
fn servo_captures_every_scene_well_and_without_oscillating() {
    let dir = tempfile::tempdir().unwrap();
    for (name, style) in [
        ("portrait", "single-thirds"),
        ("two-friends", "group"),
        ("group", "group"),
        ("walker", "single-thirds"),
        ("circles", "validation"),
        ("landscape", "single-thirds"),
    ] {
        for detector in [Detector::Truth, Detector::Haar] {
            let r = fly(
                &flight(scene(name), style, StrategyKind::Servo, detector),
                40.0,
                dir.path(),
            );
            assert!(r.captured, "{name}/{detector:?}: {}", r.phase);
            let e = final_e(&r);
            assert!(e >= 0.9, "{name}/{detector:?}: final E {e}");
            // On the geometry at most 3. The cascade's box grows and shrinks by a few
            // pixels as it is re-detected, and the plan's forward move with it: up to 5
            // (group and landscape, 2026-12-25; 3 before the head showed one face and the
            // track followed the face's picture).
            let flips = r.sign_changes_after_tau.into_iter().max().unwrap();
            let most = if detector == Detector::Truth { 3 } else { 5 };
            assert!(
                flips <= most,
                "{name}/{detector:?}: {flips} sign changes after tau"
            );
            // Simulated seconds from auto start to the photo (6.0 s is the slowest
            // of these rows in docs/PERFORMANCE.md's last run: landscape, the cascade).
            let t = r.time_to_capture_s.unwrap();
            assert!(t <= 10.0, "{name}/{detector:?}: captured after {t} s");
        }
    }
}

#[test]
fn on_the_landscape_the_servo_looks_at_the_mirrored_view_and_takes_it() {
    // Settled with the walker on the right third, the building's edges are out of the
    // frame to the right; the mirrored view (the face on the left third) brings them in
    // and is better. The oracle is the reference.
    let dir = tempfile::tempdir().unwrap();
    let s = scene("landscape");
    let style = Style::builtin("single-thirds").unwrap();
    let best = skyframe::sim::oracle::search(&s, &style).e_best;
    for detector in [Detector::Truth, Detector::Haar] {
        let f = flight(s.clone(), "single-thirds", StrategyKind::Servo, detector);
        let r = fly(&f, 40.0, dir.path());
        assert!(r.captured, "{detector:?}: {}", r.phase);
        let photo = r.final_score.as_ref().unwrap();
        let e = photo.score.e;
        assert!(
            e >= 0.97 * best,
            "{detector:?}: E {e} against the oracle's {best}"
        );
        let face = photo.subjects[0].anchor;
        assert!(
            face[0] < 640.0,
            "{detector:?}: the face is at {face:?}, right of centre"
        );
    }
}

#[test]
fn paper_tuned_brings_the_circle_target_to_the_centre() {
    // The printed lines cannot (tests/bench_paper.rs); the tuned reading steers the
    // balance directly.
    let dir = tempfile::tempdir().unwrap();
    let f = flight(
        scene("circles"),
        "validation",
        StrategyKind::PaperTuned,
        Detector::Haar,
    );
    let r = fly(&f, 60.0, dir.path());
    assert!(r.captured, "{}", r.phase);
    assert!(final_e(&r) >= 0.95, "{}", final_e(&r));
}

#[test]
fn servo_captures_in_gusty_wind() {
    let dir = tempfile::tempdir().unwrap();
    for (name, style) in [("portrait", "single-thirds"), ("two-friends", "group")] {
        let mut s = scene(name);
        // A steady 0.3 m/s breeze with gusts of 0.3 m/s standard deviation (the drone's
        // top speed is 2.1 m/s).
        s.wind = Wind {
            mean: [0.3, 0.1],
            gust: 0.3,
        };
        let r = fly(
            &flight(s, style, StrategyKind::Servo, Detector::Haar),
            40.0,
            dir.path(),
        );
        assert!(
            r.captured && final_e(&r) >= 0.9,
            "{name}: {} {}",
            r.phase,
            final_e(&r)
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_flight() {
    let dir = tempfile::tempdir().unwrap();
    let f = flight(
        scene("two-friends"),
        "group",
        StrategyKind::Servo,
        Detector::Haar,
    );
    let strip = |r: &FlightReport| {
        let text = serde_json::to_string(r).unwrap();
        match &r.photo {
            Some(p) => text.replace(p.as_str(), "PHOTO"),
            None => text,
        }
    };
    let a = strip(&fly(&f, 30.0, dir.path()));
    let b = strip(&fly(&f, 30.0, dir.path()));
    assert_eq!(a, b);
    let mut g = f.clone();
    g.seed = 2;
    g.scene.wind = Wind {
        mean: [0.0, 0.0],
        gust: 0.3,
    };
    assert_ne!(a, strip(&fly(&g, 30.0, dir.path())));
}

fn spied_core(name: &str, limits: Limits) -> (FlightCore, Sent) {
    let mut f = flight(
        scene(name),
        "single-thirds",
        StrategyKind::Servo,
        Detector::Truth,
    );
    f.tuning.limits = limits;
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(&f)).unwrap();
    let truth = sim.truth_source();
    let (spy, sent) = Spy::on(Box::new(sim));
    (setup::core_on(&f, Box::new(spy), truth).unwrap(), sent)
}

fn tick(core: &mut FlightCore) {
    core.link_mut().advance(1.0 / 30.0).unwrap();
    core.tick(1.0 / 30.0);
}

fn until_searching_with_a_stick(core: &mut FlightCore) {
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    for _ in 0..600 {
        tick(core);
        if core.mode() == Mode::Manual {
            core.handle(Intent::StartAuto);
        }
        if core.phase() == Phase::Searching && !core.last_stick().is_hover() {
            return;
        }
    }
    panic!(
        "never searching with a non-hover stick: {:?} {:?}",
        core.mode(),
        core.phase()
    );
}

#[test]
fn abort_hovers_at_once_and_stays_manual() {
    let (mut core, sent) = spied_core("portrait", Limits::default());
    until_searching_with_a_stick(&mut core);
    let before = sent.lock().unwrap().len();
    core.handle(Intent::Abort);
    assert_eq!(core.mode(), Mode::Manual);
    assert_eq!(core.phase(), Phase::Manual);
    let after = sent.lock().unwrap().clone();
    assert_eq!(
        after.len(),
        before + 1,
        "the hover is sent in the same call"
    );
    assert!(after.last().unwrap().is_hover());
    for _ in 0..60 {
        tick(&mut core);
        assert!(core.last_stick().is_hover(), "no auto stick after abort");
    }
    assert!(sent.lock().unwrap()[before..].iter().all(|s| s.is_hover()));
    assert!(core.events().iter().any(|e| e.kind == EventKind::Manual));
}

#[test]
fn manual_input_leaves_auto_with_a_hover_then_flies_the_stick_briefly() {
    let (mut core, sent) = spied_core("portrait", Limits::default());
    until_searching_with_a_stick(&mut core);
    let before = sent.lock().unwrap().len();
    let push = Stick {
        pitch: 0.5,
        ..Stick::HOVER
    };
    core.handle(Intent::Manual(push));
    assert_eq!(core.mode(), Mode::Manual);
    assert!(
        sent.lock().unwrap()[before..].iter().all(|s| s.is_hover())
            && sent.lock().unwrap().len() > before
    );
    tick(&mut core);
    assert_eq!(core.last_stick(), push);
    for _ in 0..15 {
        tick(&mut core);
    }
    assert!(
        core.last_stick().is_hover(),
        "a press holds for a short time, then hover"
    );
}

#[test]
fn every_stick_is_clamped_to_the_profile_limits() {
    let limits = Limits {
        max_stick: [0.2, 0.3, 0.1, 0.25],
    };
    let (mut core, sent) = spied_core("portrait", limits);
    until_searching_with_a_stick(&mut core);
    core.handle(Intent::Manual(Stick {
        throttle: 1.0,
        roll: -1.0,
        yaw: 7.0,
        pitch: f64::NAN,
    }));
    tick(&mut core);
    assert_eq!(
        core.last_stick(),
        Stick {
            throttle: 0.2,
            roll: -0.3,
            yaw: 0.1,
            pitch: 0.0
        }
    );
    for s in sent.lock().unwrap().iter() {
        assert!(
            s.throttle.abs() <= 0.2
                && s.roll.abs() <= 0.3
                && s.yaw.abs() <= 0.1
                && s.pitch.abs() <= 0.25,
            "{s:?}"
        );
    }
}

#[test]
fn the_walker_is_searched_again_after_the_first_photo() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = PhotoQueue::start(PhotoStore::open(dir.path()).unwrap(), true).unwrap();
    let mut core = sim_core(&flight(
        scene("walker"),
        "single-thirds",
        StrategyKind::Servo,
        Detector::Truth,
    ))
    .unwrap();
    let mut driver = Driver::new(&mut core, Some(&mut store), Vec::new());
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    let mut photos = 0;
    for _ in 0..(60 * 30) {
        let snap = driver.step(1.0 / 30.0).unwrap();
        if snap.mode == Mode::Manual {
            driver.give(Intent::StartAuto);
        }
        photos = snap.photos;
        if photos >= 2 {
            break;
        }
    }
    drop(driver);
    assert!(
        core.events()
            .iter()
            .any(|e| e.kind == EventKind::SearchRestarted),
        "{:?}",
        core.events()
    );
    assert!(photos >= 2, "a second photo after the walker moved on");
    assert_eq!(
        std::fs::read_dir(dir.path())
            .unwrap()
            .filter(|e| e
                .as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "jpg"))
            .count(),
        photos,
        "each photo is in the store"
    );
}

#[test]
fn a_subject_that_runs_off_is_reported_lost_and_the_drone_scans() {
    // The slow simplex is still searching when the subject runs out of the frame.
    let mut s = scene("walker");
    s.subjects[0].walk = [1.5, 0.0];
    let mut core = sim_core(&flight(
        s,
        "single-thirds",
        StrategyKind::Simplex,
        Detector::Truth,
    ))
    .unwrap();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    let mut phases = Vec::new();
    for _ in 0..(30 * 30) {
        tick(&mut core);
        if core.mode() == Mode::Manual {
            core.handle(Intent::StartAuto);
        }
        phases.push(core.phase());
    }
    assert!(core
        .events()
        .iter()
        .any(|e| e.kind == EventKind::SubjectLost));
    let lost_at = phases
        .iter()
        .position(|p| *p == Phase::Lost)
        .expect("went back toward the best pose");
    assert!(phases[lost_at..].contains(&Phase::Scanning), "then scanned");
}

#[test]
fn every_tick_publishes_a_snapshot_of_what_the_core_did() {
    let (mut core, _) = spied_core("portrait", Limits::default());
    let rx = core.subscribe();
    until_searching_with_a_stick(&mut core);
    let snap = rx.borrow().clone();
    assert_eq!(snap.mode, Mode::Auto);
    assert_eq!(snap.phase, Phase::Searching);
    assert_eq!(snap.stick, core.last_stick());
    assert!(snap.score.e > 0.0, "the observation was scored");
    assert_eq!(snap.strategy, StrategyKind::Servo);
    assert_eq!(snap.style, "single-thirds");
    assert!(snap.telemetry.is_some() && snap.layout.is_some());
    // The events are not in the Snapshot: they go on the event log's stream, whole.
    assert!(snap.events.is_empty());
    let streamed = core.event_log().reader().read();
    assert_eq!(streamed, core.events());
    assert!(streamed.iter().any(|e| e.kind == EventKind::Takeoff));
    core.handle(Intent::Abort);
    tick(&mut core);
    assert_eq!(rx.borrow().ticks, snap.ticks + 1, "one Snapshot per tick");
    assert_eq!(rx.borrow().phase, Phase::Manual);
    assert!(rx.borrow().stick.is_hover());
}

#[test]
fn operator_lost_hovers_at_once_then_lands_after_the_grace() {
    let (mut core, sent) = spied_core("portrait", Limits::default());
    until_searching_with_a_stick(&mut core);
    let before = sent.lock().unwrap().len();
    core.handle(Intent::OperatorLost);
    assert_eq!(core.mode(), Mode::Manual, "auto is left");
    assert!(sent.lock().unwrap()[before..].last().unwrap().is_hover());
    assert!(core
        .events()
        .iter()
        .any(|e| e.kind == EventKind::OperatorLost));
    let lost_at = core.now();
    // The grace is 10 s in this core: hover all through it, then land.
    while core.now() - lost_at < 9.5 {
        tick(&mut core);
        assert_eq!(core.mode(), Mode::Manual);
        assert!(core.last_stick().is_hover());
    }
    while core.now() - lost_at < 10.5 {
        tick(&mut core);
    }
    assert_eq!(core.mode(), Mode::Landing, "landed after the grace");
    let landing = core
        .events()
        .iter()
        .find(|e| e.kind == EventKind::Landing)
        .unwrap();
    assert!(
        landing.t - lost_at >= 10.0 - 1e-6,
        "{} {lost_at}",
        landing.t
    );
}

#[test]
fn a_word_from_the_operator_stops_the_landing_countdown() {
    let (mut core, _) = spied_core("portrait", Limits::default());
    until_searching_with_a_stick(&mut core);
    core.handle(Intent::OperatorLost);
    for _ in 0..30 {
        tick(&mut core);
    }
    core.handle(Intent::Abort);
    let back = core.now();
    while core.now() - back < 12.0 {
        tick(&mut core);
    }
    assert_eq!(
        core.mode(),
        Mode::Manual,
        "still hovering under the operator"
    );
    assert!(!core.events().iter().any(|e| e.kind == EventKind::Landing));
}

#[test]
fn a_body_mounted_camera_still_finds_the_view_and_the_photo_is_taken_level() {
    // The AR.Drone's and the Tello's camera is fixed to the airframe: flying tilts the
    // image. The search uses those frames; the photo is only ever a level one.
    let dir = tempfile::tempdir().unwrap();
    for (name, style) in [("portrait", "single-thirds"), ("group", "group")] {
        let mut s = scene(name);
        s.camera.mount = skyframe::drone::Mount::Body;
        let r = fly(
            &flight(s, style, StrategyKind::Servo, Detector::Haar),
            60.0,
            dir.path(),
        );
        assert!(r.captured, "{name}: {} at E {}", r.phase, final_e(&r));
        assert!(final_e(&r) > 0.95, "{name}: E {}", final_e(&r));
        let photo = std::path::PathBuf::from(r.photo.unwrap());
        let side: serde_json::Value =
            serde_json::from_slice(&std::fs::read(photo.with_extension("json")).unwrap()).unwrap();
        let t = &side["telemetry"];
        for key in ["pitch_deg", "roll_deg"] {
            let v = t[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: no {key} in {t}"));
            assert!(v.abs() <= 3.0, "{name}: photo taken at {key} {v}");
        }
        // The search scored de-tilted views; the photo records its own frame's.
        let recorded = &side["score"];
        let own = score(&layout_of(recorded), &Style::builtin(style).unwrap());
        let e = recorded["E"].as_f64().unwrap();
        assert!(
            (own.e - e).abs() < 1e-9,
            "{name}: E {e}, its layout {}",
            own.e
        );
    }
}

/// The layout a score report (a sidecar's `score`) was computed on.
fn layout_of(report: &serde_json::Value) -> Layout {
    let rect = |v: &serde_json::Value| {
        let a: Vec<f64> = serde_json::from_value(v.clone()).unwrap();
        Rect::new(a[0], a[1], a[2], a[3])
    };
    let subjects = report["subjects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let a: [f64; 2] = serde_json::from_value(s["anchor"].clone()).unwrap();
            Subject {
                bbox: rect(&s["box"]),
                face: (!s["face"].is_null()).then(|| rect(&s["face"])),
                anchor: Some(Point::new(a[0], a[1])),
                weight: 1.0,
            }
        })
        .collect();
    let lines = report["lines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| {
            let a: [f64; 4] = serde_json::from_value(l.clone()).unwrap();
            Segment::new(a[0], a[1], a[2], a[3])
        })
        .collect();
    Layout {
        width: report["width"].as_f64().unwrap(),
        height: report["height"].as_f64().unwrap(),
        subjects,
        lines,
    }
}

/// The portrait, flown by the servo with the cascade, its subject turning as `turns` say;
/// the report and the number of subjects seen at each tick, with its time.
fn turning_portrait(turns: Vec<[f64; 2]>) -> (FlightReport, Vec<(f64, u64)>) {
    let (r, seen) = turning_portrait_with(Detector::Haar, None, None, turns);
    (r, seen.into_iter().map(|(t, n, _)| (t, n)).collect())
}

/// The portrait flown by the servo with `detector`, from `start_y` (north of the
/// subject, metres; the scene's own when `None`), converging above `tau` (the profile's
/// when `None`), its subject turning as `turns` say; the report and, at each tick, its
/// time, the subjects seen and the drone's distance from the subject.
fn turning_portrait_with(
    detector: Detector,
    start_y: Option<f64>,
    tau: Option<f64>,
    turns: Vec<[f64; 2]>,
) -> (FlightReport, Vec<(f64, u64, f64)>) {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let mut s = scene("portrait");
    s.subjects[0].turns = turns;
    if let Some(y) = start_y {
        s.start.y = y;
    }
    let mut f = flight(s, "single-thirds", StrategyKind::Servo, detector);
    if let Some(tau) = tau {
        f.tuning.search.tau = tau;
    }
    let store = PhotoStore::open(dir.path()).unwrap();
    let report = setup::fly(
        &f,
        Some(store),
        &HeadlessOptions {
            max_time: 40.0,
            trace: Some(trace.clone()),
            captures: 1,
            look_while_landing: true,
        },
    )
    .unwrap();
    let seen = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let p = &v["pose"];
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            (
                v["t"].as_f64().unwrap(),
                v["subjects"].as_u64().unwrap(),
                x.hypot(y),
            )
        })
        .collect();
    (report, seen)
}

#[test]
fn a_subject_side_on_for_4_s_mid_search_4_m_away_stays_a_subject_for_both_detectors() {
    // From 2.8 s (the search began at 2.3 s) the subject turns 90 degrees (1 s), stays
    // side-on for 4 s, and turns back; the drone starts 4 m from them. The search is set
    // to converge only above E 0.9995, so that no photo ends it before the turn does:
    // the subject must be kept through all of it.
    for detector in [Detector::Yunet, Detector::Haar] {
        let (r, seen) = turning_portrait_with(
            detector,
            Some(-3.95),
            Some(0.9995),
            vec![[2.8, 90.0], [7.8, 180.0]],
        );
        let name = detector.name();
        let found = r
            .events
            .iter()
            .find(|e| e.kind == EventKind::SubjectFound)
            .unwrap_or_else(|| panic!("{name}: the subject is found: {:?}", r.events));
        assert!(found.t < 2.8, "{name}: {:?}", r.events);
        assert!(
            !r.events.iter().any(|e| e.kind == EventKind::SubjectLost),
            "{name}: {:?}",
            r.events
        );
        // 4 m away as the head turns.
        let (_, _, d) = seen.iter().find(|(t, _, _)| *t >= 2.8).unwrap();
        assert!((3.6..4.4).contains(d), "{name}: {d:.2} m away at 2.8 s");
        // The drone is in the air for the whole turn, and sees the subject on (nearly)
        // every tick of it.
        let landing = r
            .events
            .iter()
            .find(|e| e.kind == EventKind::Landing)
            .map_or(f64::MAX, |e| e.t);
        assert!(landing >= 7.8, "{name}: landed at {landing:.1} s");
        let during: Vec<_> = seen
            .iter()
            .filter(|(t, _, _)| (2.8..7.8).contains(t))
            .collect();
        let held = during.iter().filter(|(_, n, _)| *n >= 1).count();
        assert!(
            held as f64 >= 0.95 * during.len() as f64,
            "{name}: {held} of {} ticks",
            during.len()
        );
    }
}

#[test]
fn a_subject_who_turns_side_on_mid_search_is_kept() {
    // From 2.8 s (the search began at 2.3 s) the subject turns 90 degrees (1 s), stays
    // side-on for 3 s, turns back.
    let (r, seen) = turning_portrait(vec![[2.8, 90.0], [6.8, 180.0]]);
    let found = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::SubjectFound)
        .expect("the subject is found");
    assert!(found.t < 2.8, "{:?}", r.events);
    // Mid-search: the search had not converged when the turn began.
    let converged = r.events.iter().find(|e| e.kind == EventKind::Converged);
    assert!(converged.is_none_or(|c| c.t > 2.8), "{:?}", r.events);
    assert!(
        !r.events.iter().any(|e| e.kind == EventKind::SubjectLost),
        "{:?}",
        r.events
    );
    // Seen on every tick of the turn and while side-on, by the profile cascade, for as
    // long as the drone is up there looking (a photo may come while they are side-on).
    let landing = r
        .events
        .iter()
        .find(|e| e.kind == EventKind::Landing)
        .map_or(f64::MAX, |e| e.t);
    let until = 6.8f64.min(landing);
    assert!(
        until - 2.8 >= 2.0,
        "only {:.1} s side-on in the air",
        until - 2.8
    );
    let during: Vec<_> = seen
        .iter()
        .filter(|(t, _)| (2.8..until).contains(t))
        .collect();
    assert!(!during.is_empty());
    let held = during.iter().filter(|(_, n)| *n >= 1).count();
    assert!(
        held as f64 >= 0.95 * during.len() as f64,
        "{held} of {} ticks",
        during.len()
    );
    assert!(r.captured, "{:?}", r.events);
}

#[test]
fn a_subject_who_turns_away_is_lost_then_found_again_and_the_search_goes_on() {
    // From 2.8 s (the search began at 2.3 s) the subject turns their back (2 s at 90
    // degrees a second), stays turned away for 2 s, and turns back.
    let (r, seen) = turning_portrait(vec![[2.8, 0.0], [6.8, 180.0]]);
    let at = |k: EventKind| r.events.iter().filter(move |e| e.kind == k).map(|e| e.t);
    let lost: Vec<f64> = at(EventKind::SubjectLost).collect();
    assert_eq!(lost.len(), 1, "{:?}", r.events);
    assert!((2.8..6.8).contains(&lost[0]), "{:?}", r.events);
    let again = at(EventKind::SubjectFound)
        .find(|t| *t > lost[0])
        .expect("found again when they turn back");
    assert!((6.8..9.8).contains(&again), "{:?}", r.events);
    // Nobody is seen from behind.
    assert!(seen
        .iter()
        .filter(|(t, _)| (5.3..6.8).contains(t))
        .all(|(_, n)| *n == 0));
    // The search goes on, and converges on the subject facing the drone again.
    let captured = at(EventKind::Captured).next().expect("a photo");
    assert!(captured > again, "{:?}", r.events);
    assert!(final_e(&r) > 0.9, "{}", final_e(&r));
}

/// Each tick's mode and the newest frame the core handed to vision.
#[derive(Default)]
struct FramesSeen(Vec<(Mode, Option<u64>)>);

impl skyframe::flight::sink::FlightSink for FramesSeen {
    fn intent(&mut self, _ctx: &mut SinkContext<'_>, _intent: &Intent) {}
    fn tick(&mut self, _ctx: &mut SinkContext<'_>, snap: &skyframe::flight::Snapshot) {
        self.0.push((snap.mode, snap.frame.as_ref().map(|f| f.0)));
    }
}

#[test]
fn a_bench_flight_lands_without_looking_and_a_mission_keeps_looking() {
    let dir = tempfile::tempdir().unwrap();
    let f = flight(
        scene("portrait"),
        "single-thirds",
        StrategyKind::Servo,
        Detector::Haar,
    );
    let landing_frames = |look: bool| {
        let mut core = sim_core(&f).unwrap();
        let store = PhotoStore::open(&dir.path().join(format!("{look}"))).unwrap();
        let mut store = PhotoQueue::start(store, true).unwrap();
        let mut seen = FramesSeen::default();
        let opts = HeadlessOptions {
            max_time: 30.0,
            trace: None,
            captures: 1,
            look_while_landing: look,
        };
        let r = skyframe::flight::headless::run_recorded(
            &mut core,
            Some(&mut store),
            &opts,
            f.label(),
            Some(&mut seen),
        )
        .unwrap();
        assert!(r.captured, "{look}: {:?}", r.events);
        assert!(
            r.events.iter().any(|e| e.kind == EventKind::Landed),
            "{look}: it lands either way: {:?}",
            r.events
        );
        let landing: Vec<Option<u64>> = seen
            .0
            .iter()
            .filter(|(m, _)| *m == Mode::Landing)
            .map(|(_, i)| *i)
            .collect();
        assert!(
            landing.len() > 30,
            "{look}: {} landing ticks",
            landing.len()
        );
        landing
    };
    let blind = landing_frames(false);
    assert!(
        blind.windows(2).all(|w| w[0] == w[1]),
        "no new frame goes to vision while a bench flight lands: {blind:?}"
    );
    let looking = landing_frames(true);
    assert!(
        looking.last() > looking.first(),
        "a mission looks all the way down: {looking:?}"
    );
}

/// The subjects and E of every photo in `dir`, in the order they were taken.
fn photos_in(dir: &std::path::Path) -> Vec<(usize, f64)> {
    let mut sides: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    sides.sort();
    sides
        .iter()
        .map(|p| {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            (
                v["score"]["subjects"].as_array().unwrap().len(),
                v["score"]["E"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_staged_group_is_photographed_as_two_then_as_three_once_the_third_is_found() {
    use skyframe::bench::paper;
    let exps = paper::experiments().unwrap();
    let staged = exps
        .iter()
        .find(|e| e.slug == "group-staged")
        .expect("the staged group");
    for strategy in [StrategyKind::Servo, StrategyKind::Paper] {
        let dir = tempfile::tempdir().unwrap();
        let r = paper::fly(staged, strategy, Detector::Truth, 60.0, dir.path(), None).unwrap();
        // The view starts near the paper's optimum for the two people found.
        let start = r.start_score.as_ref().unwrap();
        assert!(
            (start.score.e - 0.952).abs() < 0.03,
            "{strategy:?}: {start:?}"
        );
        assert_eq!(
            start.subjects.len(),
            2,
            "the third person is not found at first"
        );
        // The first photo has the two; the drone drifts, the third is found at the left
        // edge, and the search goes on to a second photo of all three.
        let photos = photos_in(dir.path());
        assert_eq!(
            photos.iter().map(|p| p.0).collect::<Vec<_>>(),
            vec![2, 3],
            "{strategy:?}: {photos:?}"
        );
        let kinds: Vec<_> = r.events.iter().map(|e| e.kind).collect();
        assert!(kinds.contains(&EventKind::SearchRestarted), "{kinds:?}");
        if strategy == StrategyKind::Servo {
            assert!(photos[1].1 >= 0.958, "{photos:?}");
        }
    }
}

#[test]
fn a_style_or_strategy_switch_is_logged_with_what_it_was() {
    let (mut core, _) = spied_core("portrait", Limits::default());
    let rx = core.subscribe();
    until_searching_with_a_stick(&mut core);
    core.handle(Intent::SetStyle(Style::builtin("single-center").unwrap()));
    core.handle(Intent::SetStrategy(StrategyKind::Simplex));
    let settings: Vec<String> = core
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::Setting)
        .map(|e| e.detail.clone())
        .collect();
    assert_eq!(
        settings,
        [
            "style single-center (was single-thirds), searching again",
            "strategy simplex (was servo), searching again"
        ]
    );
    core.handle(Intent::Abort);
    core.handle(Intent::SetStyle(Style::builtin("group").unwrap()));
    let last = core.events().last().unwrap();
    assert_eq!(
        (last.kind, last.detail.as_str()),
        (EventKind::Setting, "style group (was single-center)"),
        "in manual the search does not start again"
    );
    tick(&mut core);
    assert_eq!(rx.borrow().style, "group");
}

#[test]
fn the_flight_time_left_follows_the_battery_drain_in_the_air() {
    let (mut core, _) = spied_core("portrait", Limits::default());
    let rx = core.subscribe();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    for _ in 0..(5 * 30) {
        tick(&mut core);
    }
    assert_eq!(rx.borrow().battery_left_s, None, "too few readings yet");
    for _ in 0..(25 * 30) {
        tick(&mut core);
    }
    let snap = rx.borrow().clone();
    let battery = snap.telemetry.unwrap().battery;
    let land = snap.battery_thresholds[1];
    // The simulator drains 0.12 % a second in the air.
    let want = (battery - land) / 0.12;
    let left = snap
        .battery_left_s
        .expect("an estimate after 30 s in the air");
    assert!(
        (left - want).abs() < want * 0.05,
        "{left:.0} s left, want about {want:.0} s"
    );
}

/// The advice of the newest Snapshot.
fn advice(core: &FlightCore) -> Option<skyframe::flight::Advice> {
    core.subscribe().borrow().advice.as_deref().cloned()
}

#[test]
fn coaching_never_flies_and_an_operator_who_follows_it_comes_to_hold_here_at_a_better_view() {
    use skyframe::flight::Advice;
    let (mut core, sent) = spied_core("portrait", Limits::default());
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    for _ in 0..600 {
        tick(&mut core);
        if core.mode() == Mode::Manual && core.subscribe().borrow().layout.is_some() {
            break;
        }
    }
    assert_eq!(core.mode(), Mode::Manual);
    assert!(advice(&core).is_none(), "no advice until coaching is on");
    core.handle(Intent::Coach(true));
    assert!(core
        .events()
        .iter()
        .any(|e| e.detail.starts_with("coaching on")));
    let before = sent.lock().unwrap().len();
    let start_pose = core.subscribe().borrow().pose;
    for _ in 0..90 {
        tick(&mut core);
    }
    // Three seconds of coaching: advice on screen, and not one stick but hover sent.
    let Some(Advice::Move { now, predicted, .. }) = advice(&core) else {
        panic!("the portrait's start is worth a move: {:?}", advice(&core));
    };
    assert!(predicted > now, "{now} -> {predicted}");
    assert!(sent.lock().unwrap()[before..].iter().all(|s| s.is_hover()));
    let pose = core.subscribe().borrow().pose;
    assert!(
        (pose.yaw_deg - start_pose.yaw_deg).abs() < 1.0,
        "coaching turned the drone: {start_pose:?} -> {pose:?}"
    );
    let start_e = now;
    // The operator follows the advice with small presses on the axis it names, the
    // largest move first, and stops pressing once told to hold.
    let mut held = None;
    for _ in 0..900 {
        match advice(&core) {
            Some(Advice::Move { mv, .. }) => {
                let scaled = [mv[0] / 0.5, mv[1] / 0.5, mv[2] / 20.0, mv[3] / 0.5];
                let axis = (0..4)
                    .max_by(|a, b| scaled[*a].abs().total_cmp(&scaled[*b].abs()))
                    .unwrap();
                let push = (scaled[axis] * 0.4).clamp(-0.4, 0.4);
                let mut stick = Stick::HOVER;
                match axis {
                    0 => stick.throttle = push,
                    1 => stick.roll = push,
                    2 => stick.yaw = push,
                    _ => stick.pitch = push,
                }
                core.handle(Intent::Manual(stick));
            }
            Some(Advice::Hold { now }) => {
                held = Some(now);
                break;
            }
            other => panic!("the subject stays in view: {other:?}"),
        }
        for _ in 0..3 {
            tick(&mut core);
        }
    }
    let held = held.expect("following the advice comes to \"hold here\"");
    eprintln!("coached from E {start_e:.3} to {held:.3}");
    assert!(held >= start_e + 0.05 && held > 0.9, "{start_e} -> {held}");
    assert_eq!(core.mode(), Mode::Manual, "coaching never starts auto");
    core.handle(Intent::Coach(false));
    tick(&mut core);
    assert!(advice(&core).is_none());
}

/// The portrait started 0.6 m below its own start: its best view needs a vertical move.
fn portrait_low(gimbal: bool) -> SimFlight {
    let mut f = flight(
        scene("portrait"),
        "single-thirds",
        StrategyKind::Servo,
        Detector::Truth,
    );
    let mut start = f.scene.start;
    start.z -= 0.6;
    f.start = Some(start);
    f.tuning.gimbal.simulated = gimbal;
    f
}

/// A core on `f`'s simulator, with the sticks and gimbal pitches it sends.
fn pointing_core(f: &SimFlight) -> (FlightCore, Sent, support::spy::Pointed) {
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(f)).unwrap();
    let truth = sim.truth_source();
    let (spy, sent, pointed) = Spy::pointing(Box::new(sim));
    (
        setup::core_on(f, Box::new(spy), truth).unwrap(),
        sent,
        pointed,
    )
}

/// Flies `core` until the search converges (at most 60 s), and two seconds on: the
/// height change from the start of the search to convergence, and the throttle flown
/// (stick seconds).
fn search_to_capture(core: &mut FlightCore, sent: &Sent) -> (f64, f64) {
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    let mut from: Option<(f64, usize)> = None;
    for _ in 0..30 * 60 {
        tick(core);
        if core.mode() == Mode::Manual && from.is_none() {
            core.handle(Intent::StartAuto);
            from = Some((core.pose().z, sent.lock().unwrap().len()));
        }
        if core.events().iter().any(|e| e.kind == EventKind::Converged) {
            let (z0, i0) = from.unwrap();
            let throttle: f64 = sent.lock().unwrap()[i0..]
                .iter()
                .map(|s| s.throttle.abs() / 30.0)
                .sum();
            let climb = core.pose().z - z0;
            for _ in 0..60 {
                tick(core);
            }
            return (climb, throttle);
        }
    }
    panic!("no capture: {:?}", core.events());
}

#[test]
fn with_the_simulator_s_gimbal_the_servo_reaches_a_view_above_it_by_tilt_with_less_throttle() {
    let (mut fixed, sent, pointed) = pointing_core(&portrait_low(false));
    let (climb, throttle) = search_to_capture(&mut fixed, &sent);
    assert!(
        pointed.lock().unwrap().is_empty(),
        "no gimbal: never pointed"
    );
    let (mut tilted, sent_t, pointed_t) = pointing_core(&portrait_low(true));
    let (climb_t, throttle_t) = search_to_capture(&mut tilted, &sent_t);
    let pitches = pointed_t.lock().unwrap().clone();
    assert!(!pitches.is_empty(), "the gimbal was pointed");
    assert!(
        pitches.iter().all(|(_, p)| (-90.0..=30.0).contains(p)),
        "every tilt within the range"
    );
    // The scene's camera looks 8 degrees down; started low, the servo tilts it up.
    let last = pitches.last().unwrap().1;
    assert!(last > -8.0 + 2.0, "tilted up: {last}");
    assert!(
        climb_t.abs() < climb.abs() / 2.0,
        "height change {climb_t:.2} m with the gimbal against {climb:.2} m"
    );
    assert!(
        throttle_t < throttle / 2.0,
        "throttle {throttle_t:.2} against {throttle:.2}"
    );
}

#[test]
fn a_gimbal_that_goes_silent_is_said_in_the_log_and_never_pointed_again() {
    let mut f = portrait_low(true);
    f.faults = skyframe::sim::faults::FaultPlan(vec!["gimbal-silence@1.5".parse().unwrap()]);
    let (mut core, sent, pointed) = pointing_core(&f);
    let (_, _) = search_to_capture(&mut core, &sent);
    let said = core
        .events()
        .iter()
        .find(|e| e.kind == EventKind::Warning && e.detail.contains("gimbal stopped answering"))
        .unwrap_or_else(|| panic!("no event: {:#?}", core.events()))
        .clone();
    assert!(said.detail.contains("throttle only"), "{}", said.detail);
    // Silent from 1.5 s after take-off, mid-search, said within a second and a bit of
    // that (its last attitude ages past 1 s); not one tilt asked for after it, and the
    // search ends by throttle.
    let took_off = core
        .events()
        .iter()
        .find(|e| e.kind == EventKind::Takeoff)
        .unwrap()
        .t;
    assert!(
        said.t - took_off < 1.5 + 1.3,
        "{} after take-off",
        said.t - took_off
    );
    let converged = core
        .events()
        .iter()
        .find(|e| e.kind == EventKind::Converged)
        .unwrap()
        .t;
    assert!(
        said.t < converged,
        "said mid-search: {} vs {converged}",
        said.t
    );
    assert!(
        pointed.lock().unwrap().iter().any(|(t, _)| *t < said.t),
        "it tilted before"
    );
    let late: Vec<_> = pointed
        .lock()
        .unwrap()
        .iter()
        .filter(|(t, _)| *t > said.t)
        .copied()
        .collect();
    assert!(late.is_empty(), "pointed after it fell silent: {late:?}");
}

/// The servo with the geometry on the simulator's gimbal, started 0.6 m under the
/// oracle's best view of `name` in `style`.
fn under_the_best_view_with_a_gimbal(name: &str, style: &str) -> SimFlight {
    off_the_best_view(name, style, Detector::Truth, -0.6, true)
}

/// The servo with `detector`, started `dz` m over the oracle's best view of `name` in
/// `style`, on the simulator's gimbal or not.
fn off_the_best_view(
    name: &str,
    style: &str,
    detector: Detector,
    dz: f64,
    gimbal: bool,
) -> SimFlight {
    let mut f = flight(scene(name), style, StrategyKind::Servo, detector);
    let mut start = skyframe::sim::oracle::search(&f.scene, &f.style).pose;
    start.z += dz;
    f.start = Some(start);
    f.tuning.gimbal.simulated = gimbal;
    f
}

#[test]
fn with_a_climb_to_come_the_gimbal_frames_the_view_from_where_the_drone_is() {
    // Two friends, the drone 0.6 m under the best view: the servo's plan climbs and
    // turns the camera down for the height it climbs to. Turned down at once, from
    // down here, it took both faces out of the top of the frame and lost them; pointed
    // for the view from here while the climb is to come, it keeps them and captures.
    let f = under_the_best_view_with_a_gimbal("two-friends", "group");
    let (mut core, sent, pointed) = pointing_core(&f);
    let (climb, _) = search_to_capture(&mut core, &sent);
    assert!(
        !pointed.lock().unwrap().is_empty(),
        "the gimbal was pointed"
    );
    let lost: Vec<_> = core
        .events()
        .iter()
        .filter(|e| e.kind == EventKind::SubjectLost)
        .map(|e| e.detail.clone())
        .collect();
    assert!(lost.is_empty(), "subjects lost: {lost:?}");
    assert!(climb > 0.1, "climbed {climb:.2} m");
}

#[test]
fn over_the_landscape_best_view_the_servo_flies_back_by_the_view_not_the_pose() {
    // 0.9 m over the landscape's best view, against the flight volume's north edge:
    // the plan's approach loses E, and the servo flies back to the best view it saw.
    // The position there is noisy and the drone never held the pose within tolerance,
    // so it gave the return up after 4 s and flew the same plan again: the photo came
    // after 17.6 s at 0.961 of the oracle with the gimbal, after 22.6 s at 0.873
    // without. It is now back as soon as the frames score as that view did.
    for gimbal in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let f = off_the_best_view("landscape", "single-thirds", Detector::Truth, 0.9, gimbal);
        let best = skyframe::sim::oracle::search_tilted(
            &f.scene,
            &f.style,
            skyframe::drone::GIMBAL_PITCH_RANGE_DEG,
        )
        .e_best;
        let r = fly(&f, 40.0, dir.path());
        assert!(r.captured, "gimbal {gimbal}: {}", r.phase);
        let t = r.time_to_capture_s.unwrap();
        assert!(t < 8.0, "gimbal {gimbal}: the photo after {t:.1} s");
        let e = final_e(&r);
        assert!(
            e >= 0.965 * best,
            "gimbal {gimbal}: final E {e:.3} against the oracle's {best:.3}"
        );
    }
}

/// `f` flown headless for at most 40 s, its photos and its trace (`fly --trace`) in
/// `dir`: the report, the trace's lines and the trace file.
fn fly_traced(
    f: &SimFlight,
    dir: &std::path::Path,
) -> (
    FlightReport,
    Vec<skyframe::flight::trace::TraceLine>,
    std::path::PathBuf,
) {
    let trace = dir.join("t.jsonl");
    let store = PhotoStore::open(dir).unwrap();
    let opts = HeadlessOptions {
        max_time: 40.0,
        trace: Some(trace.clone()),
        captures: 1,
        look_while_landing: false,
    };
    let r = setup::fly(f, Some(store), &opts).unwrap();
    let lines = skyframe::flight::trace::Trace::read(&trace).unwrap().lines;
    (r, lines, trace)
}

#[test]
fn a_trace_of_a_flight_with_the_gimbal_carries_its_tilt_and_plot_draws_it() {
    // From under the portrait's best view the servo turns the camera up: the trace
    // (`fly --trace`) records where the gimbal points, and `skyframe plot` draws it.
    let dir = tempfile::tempdir().unwrap();
    let f = under_the_best_view_with_a_gimbal("portrait", "single-thirds");
    let (r, lines, trace) = fly_traced(&f, dir.path());
    assert!(r.captured, "{}", r.phase);
    let tilts: Vec<f64> = lines.iter().filter_map(|l| l.tilt).collect();
    assert!(!tilts.is_empty(), "no tilt in the trace");
    let (lo, hi) = tilts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), t| (a.min(*t), b.max(*t)));
    assert!(
        hi - lo > 1.0,
        "the gimbal held at {lo:.1} to {hi:.1} degrees"
    );
    let svg = dir.path().join("t.svg");
    let out = support::cli::skyframe(&[
        "plot",
        trace.to_str().unwrap(),
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let drawn: String = std::fs::read_to_string(&svg)
        .unwrap()
        .split_whitespace()
        .collect();
    assert!(drawn.contains(">tilt(deg/90)<"), "no tilt drawn");
}

#[test]
fn a_subject_lost_with_the_camera_tilted_away_is_found_again_and_taken() {
    // The walker with the cascade, the drone 0.9 m over the best view: the servo tilts
    // the camera down, the walker strolls out of the frame and is lost. The lost-subject
    // search points the gimbal back where the walker was best seen (on the landscape it
    // once flew back with the camera turned up 27 degrees and found nobody), scans, finds
    // the walker and takes the photo.
    let dir = tempfile::tempdir().unwrap();
    let f = off_the_best_view("walker", "single-thirds", Detector::Haar, 0.9, true);
    let (r, lines, _) = fly_traced(&f, dir.path());
    let kinds: Vec<_> = r.events.iter().map(|e| e.kind).collect();
    assert!(
        kinds.contains(&EventKind::SubjectLost),
        "the flight this test is about loses the walker: {kinds:?}"
    );
    let lost_at = lines
        .iter()
        .position(|l| l.phase == Phase::Lost)
        .expect("a lost phase in the trace");
    let tilt_when_lost = lines[lost_at - 1].tilt.expect("the tilt in the trace");
    let turned = lines[lost_at..]
        .iter()
        .take_while(|l| l.phase == Phase::Lost)
        .filter_map(|l| l.tilt)
        .any(|t| (t - tilt_when_lost).abs() > 1.0);
    assert!(turned, "the gimbal stayed at {tilt_when_lost:.1} degrees");
    assert!(r.captured, "{}: {kinds:?}", r.phase);
    assert!(final_e(&r) >= 0.95, "final E {}", final_e(&r));
}

/// Seconds of the link's clock from the start of the search to convergence on the
/// portrait, the station's loop ticking every `every` seconds and each tick told the
/// nominal 1/30 s (as the live loop tells it, however late it runs).
fn converged_after(every: f64) -> f64 {
    let f = flight(
        scene("portrait"),
        "single-thirds",
        StrategyKind::Servo,
        Detector::Truth,
    );
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(&f)).unwrap();
    let truth = sim.truth_source();
    let mut core = setup::core_on(&f, Box::new(sim), truth).unwrap();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    while core.mode() != Mode::Manual {
        assert!(core.now() < 15.0, "never flying: {:?}", core.events());
        tick(&mut core);
    }
    core.handle(Intent::StartAuto);
    let t0 = core.now();
    while !core.events().iter().any(|e| e.kind == EventKind::Converged) {
        assert!(
            core.now() < t0 + 60.0,
            "never converged: {:?}",
            core.events()
        );
        core.link_mut().advance(every).unwrap();
        core.tick(1.0 / 30.0);
    }
    core.now() - t0
}

#[test]
fn a_station_loop_running_late_times_the_search_by_the_clock() {
    // The search's timers (how long the drone has settled, how long a look lasts) go
    // by the time that passed on the link's clock. Counted in nominal ticks, a loop at
    // 4 Hz took 4.0 s where one on time takes 1.9 s; by the clock it takes 2.25 s.
    let on_time = converged_after(1.0 / 30.0);
    let late = converged_after(0.25);
    assert!(
        late <= on_time + 0.8,
        "converged after {late:.2} s at 4 Hz, {on_time:.2} s at 30 Hz"
    );
}
