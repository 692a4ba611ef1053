//! Every failsafe, on the simulator (the real binary, headless, with faults injected)
//! and on the Tello emulator over loopback: link silence, battery drain, the geofence
//! against the search and against the sticks, a stalled and a panicking vision worker.
//! Operator loss (SIGHUP) is in tui_pty.rs, on the simulator and on the emulator.

mod support;

use serde_json::Value;
use skyframe::compose::Style;
use skyframe::config::profiles;
use skyframe::config::settings::{FenceLimits, StrategyKind};
use skyframe::drone::Stick;
use skyframe::flight::{EventKind, FlightCore, Intent, Mode};
use skyframe::link::tello::link::TelloLink;
use skyframe::setup::{self, core_with, CoreParts, SimFlight, Tuning};
use skyframe::sim::emulate::Protocol;
use skyframe::sim::link::SimLink;
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;
use skyframe::vision::PipelineConfig;
use std::process::Command;
use std::sync::Mutex;
use support::emulator::{plan, take_off, tick_until, InProcess};
use support::spy::{Sent, Spy};

/// A headless flight on the simulator: its JSON report and its per-tick trace.
fn headless(extra: &[&str]) -> (Value, Vec<Value>) {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--max-time", "30"])
        .arg("--photos")
        .arg(dir.path().join("photos"))
        .arg("--trace")
        .arg(&trace)
        .args(extra)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        matches!(out.status.code(), Some(0) | Some(3)),
        "{extra:?}: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_str(&stdout).unwrap();
    let lines = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (report, lines)
}

/// The time of the first event of `kind`.
fn first(r: &Value, kind: &str) -> Option<f64> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == kind)
        .map(|e| e["t"].as_f64().unwrap())
}

fn detail(r: &Value, kind: &str) -> String {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == kind)
        .map(|e| e["detail"].as_str().unwrap().to_string())
        .unwrap_or_default()
}

fn is_hover(line: &Value) -> bool {
    ["throttle", "roll", "yaw", "pitch"]
        .iter()
        .all(|a| line["stick"][a].as_f64().unwrap() == 0.0)
}

/// From `t` on: never auto again, and a hover on every tick that is not a landing.
fn hovers_and_stays_out_of_auto_from(trace: &[Value], t: f64) {
    let after: Vec<&Value> = trace
        .iter()
        .filter(|l| l["t"].as_f64().unwrap() >= t)
        .collect();
    assert!(!after.is_empty(), "the flight went on after {t}");
    for l in after {
        assert_ne!(l["mode"], "auto", "auto again after the failsafe: {l}");
        assert!(
            is_hover(l),
            "a stick other than hover after the failsafe: {l}"
        );
    }
}

#[test]
fn link_silence_on_the_simulator_leaves_auto_with_a_hover_and_stays_out_when_it_returns() {
    let (r, trace) = headless(&["--inject", "link-silence@3+2"]);
    let lost = first(&r, "link_lost").expect("link_lost reported");
    let gone = lost - 3.0;
    assert!(
        gone > 1.0 && gone <= 1.2,
        "reported {gone:.2} s after silence"
    );
    assert!(detail(&r, "link_lost").contains("no telemetry"));
    let restored = first(&r, "link_restored").expect("link_restored reported");
    assert!(restored > lost && restored - 3.0 < 2.2, "{restored}");
    hovers_and_stays_out_of_auto_from(&trace, lost);
    assert!(first(&r, "captured").is_none_or(|t| t < lost));
    assert!(first(&r, "landed").unwrap() > restored, "lands at the end");
    assert_eq!(r["phase"], "manual");
}

#[test]
fn battery_drain_on_the_simulator_warns_then_stops_the_search_and_lands() {
    // Simplex is slow enough that the battery runs down during the search.
    let (r, trace) = headless(&["--inject", "battery-drain@1", "--strategy", "simplex"]);
    let low = first(&r, "battery_low").expect("battery_low reported");
    let critical = first(&r, "battery_critical").expect("battery_critical reported");
    assert!(low < critical, "{low} {critical}");
    assert!(detail(&r, "battery_low").contains("warning at 30 %"));
    assert!(detail(&r, "battery_critical").contains("landing at 15 %"));
    let landing = first(&r, "landing").unwrap();
    assert!((landing - critical).abs() < 1e-9, "lands at once");
    assert!(first(&r, "landed").unwrap() > critical);
    let at = |t: f64| {
        trace
            .iter()
            .find(|l| l["t"].as_f64().unwrap() >= t)
            .unwrap()
            .clone()
    };
    assert_eq!(
        at(low)["mode"],
        "auto",
        "the warning does not stop the search"
    );
    assert!(trace
        .iter()
        .filter(|l| l["t"].as_f64().unwrap() >= critical)
        .all(|l| l["mode"] != "auto"));
    assert_eq!(r["captured"], false);
}

#[test]
fn a_stalled_or_panicking_vision_worker_on_the_simulator_hovers_and_leaves_auto() {
    for (fault, says, by) in [
        ("vision-stall@3", "no observation for", 1.3),
        (
            "vision-panic@3",
            "panicked: injected fault vision-panic@3",
            0.1,
        ),
    ] {
        let (r, trace) = headless(&["--inject", fault]);
        let stalled = first(&r, "vision_stalled").unwrap_or_else(|| panic!("{fault}: {r}"));
        assert!(
            stalled >= 3.0 && stalled - 3.0 <= by,
            "{fault}: reported at {stalled}"
        );
        assert!(detail(&r, "vision_stalled").contains(says), "{r}");
        hovers_and_stays_out_of_auto_from(&trace, stalled);
        assert!(first(&r, "landed").is_some(), "{fault}: landed");
    }
}

fn horizontal_from(a: &Value, b: &Value) -> f64 {
    let (pa, pb) = (&a["pose"], &b["pose"]);
    let d = |i: usize| pa[i].as_f64().unwrap() - pb[i].as_f64().unwrap();
    d(0).hypot(d(1))
}

#[test]
fn the_search_never_leaves_a_tight_geofence_on_the_simulator() {
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("tight.toml");
    std::fs::write(
        &profile,
        "base = \"sim\"\n[limits]\nmax_distance_m = 0.4\nmax_altitude_m = 1.9\n",
    )
    .unwrap();
    let scene = ["--scene", "landscape"];
    let (_, free) = headless(&scene);
    let reach = |trace: &[Value]| {
        trace
            .iter()
            .map(|l| horizontal_from(l, &trace[0]))
            .fold(0.0, f64::max)
    };
    let top = |trace: &[Value]| {
        trace
            .iter()
            .map(|l| l["pose"][2].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(
        reach(&free) > 0.7 || top(&free) > 2.1,
        "the unfenced search must go beyond the fence for this test to mean anything: {:.2} m, {:.2} m high",
        reach(&free),
        top(&free)
    );
    let mut args = scene.to_vec();
    args.extend(["--profile", profile.to_str().unwrap()]);
    let (_, fenced) = headless(&args);
    assert!(
        reach(&fenced) <= 0.4 + 0.1,
        "{:.2} m from take-off",
        reach(&fenced)
    );
    assert!(top(&fenced) <= 1.9 + 0.1, "{:.2} m high", top(&fenced));
}

static PORTS: Mutex<()> = Mutex::new(());

fn tello(faults: &str) -> InProcess {
    InProcess::start(Protocol::Tello, faults)
}

/// A flight core on the Tello link, with station-side `faults` and the fence `fence`.
fn tello_core(faults: &str, fence: FenceLimits) -> (FlightCore, Sent) {
    let link = TelloLink::connect("127.0.0.1").unwrap();
    core_over("tello", Box::new(link), faults, fence)
}

/// A flight core on `link`, flown with the shipped profile `profile`, station-side
/// `faults` and the fence `fence`.
fn core_over(
    profile: &str,
    link: Box<dyn skyframe::link::Link>,
    faults: &str,
    fence: FenceLimits,
) -> (FlightCore, Sent) {
    let p = profiles::load(profile).unwrap();
    let mut tuning = Tuning::of(&p);
    tuning.fence = fence;
    let parts = CoreParts {
        style: Style::builtin("single-thirds").unwrap(),
        strategy: StrategyKind::Servo,
        detector: Detector::Haar,
        vision: PipelineConfig::default(),
        tuning,
        realtime: true,
        faults: plan(faults),
    };
    let (spy, sent) = Spy::on(link);
    let core = core_with(&parts, Box::new(spy), p.camera, p.rates, None, None).unwrap();
    (core, sent)
}

fn has(core: &FlightCore, kind: EventKind) -> bool {
    core.events().iter().any(|e| e.kind == kind)
}

fn event_t(core: &FlightCore, kind: EventKind) -> f64 {
    core.events().iter().find(|e| e.kind == kind).unwrap().t
}

fn no_fence() -> FenceLimits {
    FenceLimits::default()
}

/// A fence the drone reaches within seconds: 1.5 m from take-off, 2.4 m high.
fn tight_fence() -> FenceLimits {
    FenceLimits {
        max_distance_m: 1.5,
        max_altitude_m: 2.4,
    }
}

#[test]
fn tello_link_silence_hovers_and_after_it_the_operator_resumes() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let _emu = tello("link-silence@6+2");
    let (mut core, sent) = tello_core("", no_fence());
    take_off(&mut core);
    core.handle(Intent::StartAuto);
    assert!(
        tick_until(&mut core, 12.0, |c| has(c, EventKind::LinkLost)),
        "{:?}",
        core.events()
    );
    assert_eq!(core.mode(), Mode::Manual);
    assert!(sent.lock().unwrap().last().unwrap().is_hover());
    assert!(
        tick_until(&mut core, 4.0, |c| has(c, EventKind::LinkRestored)),
        "{:?}",
        core.events()
    );
    let silent = event_t(&core, EventKind::LinkRestored) - event_t(&core, EventKind::LinkLost);
    assert!(silent > 0.5 && silent < 2.5, "{silent}");
    let n = sent.lock().unwrap().len();
    tick_until(&mut core, 2.0, |_| false);
    assert_eq!(
        core.mode(),
        Mode::Manual,
        "stays manual once the link is back"
    );
    assert!(sent.lock().unwrap()[n..].iter().all(Stick::is_hover));
    core.handle(Intent::StartAuto);
    assert_eq!(core.mode(), Mode::Auto, "the operator resumes");
    core.handle(Intent::Land);
    tick_until(&mut core, 10.0, |c| c.mode() == Mode::Armed);
}

#[test]
fn tello_battery_drain_warns_lands_and_refuses_another_take_off() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let _emu = tello("battery-drain@1");
    let (mut core, _) = tello_core("", no_fence());
    take_off(&mut core);
    core.handle(Intent::StartAuto);
    // 10 % a second from 1 s after take-off, each threshold confirmed for 3 s: critical
    // some 12 s in, later when the machine is loaded and the emulator's clock lags.
    assert!(
        tick_until(&mut core, 40.0, |c| has(c, EventKind::BatteryCritical)),
        "{:?}",
        core.events()
    );
    assert!(event_t(&core, EventKind::BatteryLow) < event_t(&core, EventKind::BatteryCritical));
    assert_eq!(core.mode(), Mode::Landing);
    assert!(
        tick_until(&mut core, 15.0, |c| c.mode() == Mode::Armed),
        "landed: {:?}",
        core.events()
    );
    core.handle(Intent::TakeOff);
    assert_eq!(core.mode(), Mode::Armed);
    let last = core.events().last().unwrap();
    assert!(
        last.detail.contains("take-off refused") && last.detail.contains("battery"),
        "{last:?}"
    );
}

/// Pushes `stick` by manual presses for `secs`, returning the farthest distance from
/// take-off and the highest altitude reached.
fn push(core: &mut FlightCore, stick: Stick, secs: f64, home: [f64; 2]) -> (f64, f64) {
    let (mut far, mut high) = (0.0f64, 0.0f64);
    let until = core.now() + secs;
    while core.now() < until {
        core.handle(Intent::Manual(stick));
        for _ in 0..3 {
            core.link_mut().advance(1.0 / 30.0).unwrap();
            core.tick(1.0 / 30.0);
            let p = core.pose();
            far = far.max((p.x - home[0]).hypot(p.y - home[1]));
            high = high.max(p.z);
        }
    }
    (far, high)
}

fn pushes_against_the_fence(core: &mut FlightCore, fence: FenceLimits) {
    let p = core.pose();
    let home = [p.x, p.y];
    let forward = Stick {
        pitch: 1.0,
        ..Stick::HOVER
    };
    let (far, _) = push(core, forward, 8.0, home);
    assert!(
        far <= fence.max_distance_m + 0.25,
        "{far:.2} m from take-off, fence at {}",
        fence.max_distance_m
    );
    assert!(
        far >= fence.max_distance_m - 0.5,
        "it did fly toward the fence: {far:.2}"
    );
    assert!(has(core, EventKind::Geofence), "{:?}", core.events());
    assert!(
        core.events().iter().any(|e| e.kind == EventKind::Geofence
            && e.detail.contains("the maximum distance from take-off")),
        "{:?}",
        core.events()
    );
    let up = Stick {
        throttle: 1.0,
        ..Stick::HOVER
    };
    let (_, high) = push(core, up, 6.0, home);
    assert!(
        high <= fence.max_altitude_m + 0.15,
        "{high:.2} m high, ceiling at {}",
        fence.max_altitude_m
    );
    // Back toward home is never cut: the drone closes half a metre on home. How soon
    // depends on the link (the Tello emulator's clock lags on a loaded machine), so it
    // is given up to 6 s, pushed a quarter second at a time, and the nearest it came
    // is what counts (full stick would carry it past home and out the other side).
    let d = |p: skyframe::drone::Pose| (p.x - home[0]).hypot(p.y - home[1]);
    let back = Stick {
        pitch: -1.0,
        ..Stick::HOVER
    };
    let start = d(core.pose());
    let mut nearest = start;
    let until = core.now() + 6.0;
    while core.now() < until && nearest >= start - 0.5 {
        push(core, back, 0.25, home);
        nearest = nearest.min(d(core.pose()));
    }
    assert!(
        nearest < start - 0.5,
        "{start:.2} m from home, never nearer than {nearest:.2} m"
    );
}

#[test]
fn sticks_pushed_against_the_fence_are_cut_on_the_simulator() {
    let fence = tight_fence();
    let mut f = SimFlight::new(
        Scene::builtin("portrait").unwrap().unwrap(),
        Style::builtin("single-thirds").unwrap(),
        StrategyKind::Servo,
        Detector::Truth,
    );
    f.tuning.fence = fence;
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(&f)).unwrap();
    let truth = sim.truth_source();
    let mut core = setup::core_on(&f, Box::new(sim), truth).unwrap();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    assert!(tick_until(&mut core, 15.0, |c| c.mode() == Mode::Manual));
    pushes_against_the_fence(&mut core, fence);
}

#[test]
fn tello_sticks_pushed_against_the_fence_are_cut() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let _emu = tello("");
    let fence = tight_fence();
    let (mut core, _) = tello_core("", fence);
    take_off(&mut core);
    pushes_against_the_fence(&mut core, fence);
    core.handle(Intent::Land);
    tick_until(&mut core, 10.0, |c| c.mode() == Mode::Armed);
}

#[test]
fn a_station_loop_running_late_still_stops_the_tello_at_the_fence() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let emu = tello("");
    let (core, _) = tello_core("", tight_fence());
    late_loop_against_the_fence(core, &emu);
}

#[test]
fn a_station_loop_running_late_still_stops_the_ardrone_at_the_fence() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let emu = InProcess::start(Protocol::Ardrone, "");
    let link = skyframe::link::ardrone::link::ArdroneLink::connect("127.0.0.1").unwrap();
    let (core, _) = core_over("ardrone", Box::new(link), "", tight_fence());
    late_loop_against_the_fence(core, &emu);
}

/// Pushes forward against the tight fence with the station's loop running late, on a
/// drone that reports no position (its emulator `emu`), and checks where the drone
/// really went and what the station believed.
fn late_loop_against_the_fence(mut core: FlightCore, emu: &InProcess) {
    // A loaded laptop: the station's loop ticks four times a second instead of thirty,
    // and each tick is told the nominal 1/30 s, as the live loop tells it. The drone
    // reports no position, so the station reckons it from the velocity: over the
    // tick's nominal time it would believe the drone a seventh as far as it is, and
    // the drone holds each stick until the next comes.
    let fence = tight_fence();
    take_off(&mut core);
    let truth = |emu: &InProcess| emu.frames.lock().last().map(|f| f.pose).unwrap();
    let home = truth(emu);
    let believed_home = core.pose();
    let forward = Stick {
        pitch: 1.0,
        ..Stick::HOVER
    };
    let until = std::time::Instant::now() + std::time::Duration::from_secs(8);
    let mut far = 0.0f64;
    while std::time::Instant::now() < until {
        core.handle(Intent::Manual(forward));
        core.tick(1.0 / 30.0);
        std::thread::sleep(std::time::Duration::from_millis(250));
        let p = truth(emu);
        far = far.max((p.x - home.x).hypot(p.y - home.y));
    }
    assert!(
        far <= fence.max_distance_m + 0.3,
        "the drone went {far:.2} m from take-off, fence at {}",
        fence.max_distance_m
    );
    assert!(far >= 0.5, "it did fly toward the fence: {far:.2} m");
    // The operator is never shown the drone nearer home than it is (alone: 1.48 m
    // believed, 1.49 m real). Further is possible: the reckoning integrates a noisy
    // reported speed.
    let (p, b) = (truth(emu), core.pose());
    let (real, believed) = (
        (p.x - home.x).hypot(p.y - home.y),
        (b.x - believed_home.x).hypot(b.y - believed_home.y),
    );
    assert!(
        believed > real - 0.35,
        "{real:.2} m from take-off, the station believes {believed:.2} m"
    );
    assert!(has(&core, EventKind::Geofence), "{:?}", core.events());
    core.handle(Intent::Land);
    tick_until(&mut core, 10.0, |c| c.mode() == Mode::Armed);
}

#[test]
fn tello_vision_stall_and_panic_hover_and_leave_auto() {
    let _p = PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let _emu = tello("");
    let (mut core, sent) = tello_core("vision-stall@4+2 vision-panic@9", no_fence());
    let t0 = take_off(&mut core);
    core.handle(Intent::StartAuto);
    assert!(
        tick_until(&mut core, 10.0, |c| has(c, EventKind::VisionStalled)),
        "{:?}",
        core.events()
    );
    let stalled = event_t(&core, EventKind::VisionStalled);
    assert!(stalled - t0 >= 4.0, "{stalled} {t0}");
    assert_eq!(core.mode(), Mode::Manual);
    assert!(sent.lock().unwrap().last().unwrap().is_hover());
    // A fresh worker sees again: auto resumes, until the worker panics.
    core.handle(Intent::StartAuto);
    assert_eq!(core.mode(), Mode::Auto);
    assert!(
        tick_until(&mut core, 8.0, |c| c
            .events()
            .iter()
            .any(|e| e.detail.contains("panicked: injected fault"))),
        "{:?}",
        core.events()
    );
    assert_eq!(core.mode(), Mode::Manual);
    assert!(sent.lock().unwrap().last().unwrap().is_hover());
    // The fresh worker answers: auto runs on without another stall.
    let stalls = |c: &FlightCore| {
        c.events()
            .iter()
            .filter(|e| e.kind == EventKind::VisionStalled)
            .count()
    };
    let n = stalls(&core);
    core.handle(Intent::StartAuto);
    tick_until(&mut core, 2.5, |_| false);
    assert_eq!(stalls(&core), n, "{:?}", core.events());
    assert_eq!(core.mode(), Mode::Auto);
    core.handle(Intent::Land);
    tick_until(&mut core, 10.0, |c| c.mode() == Mode::Armed);
}
