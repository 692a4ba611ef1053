//! The faults a field brings, each as the real event on loopback, against the emulators:
//! a shared network (junk, truncated, absurd and forged datagrams), a drone that
//! restarts mid-flight, a drone landed by someone else, a motor cut, no drone at all,
//! and a drone that goes away for good after the photo. Each asserts what the drone
//! received and what the operator is told.

mod support;

use skyframe::compose::Style;
use skyframe::config::profiles;
use skyframe::config::settings::StrategyKind;
use skyframe::drone::FlightState;
use skyframe::flight::{EventKind, FlightCore, Intent, Mode};
use skyframe::link::mavlink::link::MavlinkLink;
use skyframe::link::tello::link::TelloLink;
use skyframe::link::Link;
use skyframe::proto::tello::{COMMAND_PORT, STATE_PORT};
use skyframe::setup::{core_with, CoreParts, Tuning};
use skyframe::sim::emulate::{Command, Protocol};
use skyframe::vision::Detector;
use skyframe::vision::PipelineConfig;
use std::net::UdpSocket;
use std::sync::Mutex;
use std::time::{Duration, Instant};
use support::emulator::{take_off, tick_until, InProcess};

/// One emulator at a time: they share the drones' fixed ports.
static PORTS: Mutex<()> = Mutex::new(());

fn ports() -> std::sync::MutexGuard<'static, ()> {
    PORTS.lock().unwrap_or_else(|e| e.into_inner())
}

/// A flight core on `link` with `profile`'s settings, the cascade, the servo.
fn core_on(link: Box<dyn Link>, profile: &str) -> FlightCore {
    let p = profiles::load(profile).unwrap();
    let parts = CoreParts {
        style: Style::builtin("single-thirds").unwrap(),
        strategy: StrategyKind::Servo,
        detector: Detector::Haar,
        vision: PipelineConfig::default(),
        tuning: Tuning::of(&p),
        realtime: true,
        faults: Default::default(),
    };
    core_with(&parts, link, p.camera, p.rates, None, None).unwrap()
}

fn tello_core() -> FlightCore {
    core_on(Box::new(TelloLink::connect("127.0.0.1").unwrap()), "tello")
}

fn events_of(core: &FlightCore, kind: EventKind) -> Vec<String> {
    core.events()
        .iter()
        .filter(|e| e.kind == kind)
        .map(|e| e.detail.clone())
        .collect()
}

/// A whole state string as the Tello sends it, with `edit` applied.
fn state(edit: &[(&str, &str)]) -> String {
    let mut s = "pitch:0;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;tof:140;h:140;bat:98;baro:1.40;time:12;agx:0.00;agy:0.00;agz:-1000.00;\r\n".to_string();
    for (from, to) in edit {
        s = s.replace(from, to);
    }
    s
}

#[test]
fn tello_state_port_junk_truncated_and_absurd_datagrams_change_nothing() {
    let _p = ports();
    let _emu = InProcess::start(Protocol::Tello, "");
    let mut core = tello_core();
    take_off(&mut core);
    tick_until(&mut core, 1.0, |_| false);
    let home = core.pose();
    let battery = core.subscribe().borrow().telemetry.unwrap().battery;
    // From the drone's own address (loopback): what a shared network or a bad radio
    // hands the state port, some 700 a second for 3 s, beside the real state at 10 Hz.
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = ("127.0.0.1", STATE_PORT);
    let bad = [
        // The field report's cut datagram, which forced a landing at 98 %.
        "pitch:0;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;tof:140;h:140;bat:9".to_string(),
        state(&[("vgx:0", "vgx:1e308")]),
        state(&[("vgx:0", "vgx:100000")]),
        state(&[("bat:98", "bat:250")]),
        state(&[("h:140", "h:-99999")]),
        "\u{0}\u{ff}junk".to_string(),
    ];
    let until = Instant::now() + Duration::from_secs(3);
    let mut sent = 0;
    while Instant::now() < until {
        // Four rounds of the six a tick (30 Hz): about 700 a second.
        for _ in 0..4 {
            for b in &bad {
                sock.send_to(b.as_bytes(), to).unwrap();
                sent += 1;
            }
        }
        tick_until(&mut core, 0.02, |_| false);
    }
    assert!(sent > 1500, "{sent}");
    tick_until(&mut core, 1.0, |_| false);
    let snap = core.subscribe().borrow().clone();
    let t = snap.telemetry.unwrap();
    assert!(
        (t.battery - battery).abs() < 2.0,
        "battery {} then {}",
        battery,
        t.battery
    );
    assert!(
        events_of(&core, EventKind::BatteryCritical).is_empty()
            && events_of(&core, EventKind::BatteryLow).is_empty(),
        "{:?}",
        core.events()
    );
    assert_eq!(core.mode(), Mode::Manual, "{:?}", core.events());
    let moved = (core.pose().x - home.x).hypot(core.pose().y - home.y);
    assert!(moved < 1.0, "the position moved {moved:.1} m");
    assert!(t.velocity.iter().all(|v| v.abs() < 1.0), "{:?}", t.velocity);
    // Dropped, counted, and said.
    assert!(t.health.loss > 0.5, "counted as lost: {}", t.health.loss);
    let warnings = events_of(&core, EventKind::Warning);
    assert!(
        warnings.iter().any(|w| w.contains("Tello state dropped")),
        "{warnings:?}"
    );
    core.handle(Intent::Land);
    assert!(tick_until(&mut core, 15.0, |c| c.mode() == Mode::Armed));
}

#[test]
fn a_restarted_tello_is_on_the_ground_within_2_s_and_takes_off_again() {
    let _p = ports();
    let mut emu = InProcess::start(Protocol::Tello, "");
    let mut core = tello_core();
    take_off(&mut core);
    tick_until(&mut core, 2.0, |_| false);
    // The drone restarts: gone for a moment, then back on the ground, out of SDK mode.
    emu.stop();
    assert!(tick_until(&mut core, 5.0, |c| !events_of(
        c,
        EventKind::LinkLost
    )
    .is_empty()));
    let _emu = InProcess::start(Protocol::Tello, "");
    let back = Instant::now();
    assert!(
        tick_until(&mut core, 5.0, |c| c.mode() == Mode::Disarmed),
        "{:?}",
        core.events()
    );
    let took = back.elapsed().as_secs_f64();
    assert!(
        took <= 2.0,
        "shown on the ground {took:.2} s after it came back"
    );
    let errors = events_of(&core, EventKind::Error);
    assert!(
        errors.iter().any(|e| e.contains("the drone restarted")),
        "{errors:?}"
    );
    let snap = core.subscribe().borrow().clone();
    assert_eq!(snap.telemetry.unwrap().state, FlightState::Landed);
    // And it flies again: arm, take off, the station's sticks.
    take_off(&mut core);
    assert_eq!(core.mode(), Mode::Manual);
    core.handle(Intent::Land);
    assert!(tick_until(&mut core, 15.0, |c| c.mode() == Mode::Armed));
}

#[test]
fn a_tello_landed_by_someone_else_shows_landed_with_an_event() {
    let _p = ports();
    let _emu = InProcess::start(Protocol::Tello, "");
    let mut core = tello_core();
    take_off(&mut core);
    core.handle(Intent::StartAuto);
    tick_until(&mut core, 1.0, |_| false);
    // Another controller on the network: `command`, then `land`, twice, as in the field.
    let other = UdpSocket::bind("127.0.0.1:0").unwrap();
    for cmd in ["command", "land", "land"] {
        other
            .send_to(cmd.as_bytes(), ("127.0.0.1", COMMAND_PORT))
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        tick_until(&mut core, 15.0, |c| !c.mode().airborne()),
        "{:?}",
        core.events()
    );
    assert_eq!(core.mode(), Mode::Armed);
    let landed = events_of(&core, EventKind::Landed);
    assert!(
        landed
            .iter()
            .any(|e| e.contains("without the station asking")),
        "{landed:?}"
    );
    let snap = core.subscribe().borrow().clone();
    assert!(snap.telemetry.unwrap().altitude < 0.15);
    // `L` now says there is nothing to land.
    core.handle(Intent::Land);
    let last = core.events().last().unwrap().detail.clone();
    assert!(last.contains("on the ground already"), "{last}");
}

#[test]
fn a_motor_cut_shows_the_fall_and_then_the_drone_down_and_disarmed() {
    let _p = ports();
    let emu = InProcess::start(Protocol::Tello, "");
    let mut core = tello_core();
    take_off(&mut core);
    tick_until(&mut core, 1.0, |_| false);
    let height = core.subscribe().borrow().telemetry.unwrap().altitude;
    core.handle(Intent::Emergency);
    assert_eq!(core.mode(), Mode::Emergency);
    // Falling, it is shown as the motor cut it is, never as on the ground.
    let early = std::cell::Cell::new(None);
    let down = tick_until(&mut core, 10.0, |c| {
        let alt = c.subscribe().borrow().telemetry.map_or(0.0, |t| t.altitude);
        if c.mode() != Mode::Emergency && alt > 0.3 {
            early.set(Some((c.mode(), alt)));
        }
        c.mode() == Mode::Disarmed
    });
    assert!(down, "{:?}", core.events());
    assert_eq!(early.get(), None, "shown down while still in the air");
    let snap = core.subscribe().borrow().clone();
    assert!(snap.telemetry.unwrap().altitude < 0.15);
    let landed = events_of(&core, EventKind::Landed);
    let said = landed
        .iter()
        .find(|e| e.contains("down after the motor cut"))
        .unwrap_or_else(|| panic!("{landed:?}"));
    let from: f64 = said
        .split("fell from ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert!(
        (from - height).abs() < 0.3,
        "fell from {from} m, was at {height} m"
    );
    assert!(emu.log.lock().iter().any(|(_, c)| *c == Command::Emergency));
    // Armed again only when the operator says so.
    core.handle(Intent::Arm);
    assert_eq!(core.mode(), Mode::Armed);
}

#[test]
fn arming_with_no_drone_answering_says_no_drone() {
    let _p = ports();
    let mut core = tello_core();
    tick_until(&mut core, 1.5, |_| false);
    core.handle(Intent::Arm);
    assert_eq!(core.mode(), Mode::Disarmed);
    let last = core.events().last().unwrap().detail.clone();
    assert!(
        last.starts_with("no drone: nothing has answered on tello:127.0.0.1"),
        "{last}"
    );
}

/// Junk and forged datagrams to the station's MAVLink port from a stranger's socket,
/// `per_s` a second for `secs`, while `core` ticks; how many were sent.
fn flood(core: &mut FlightCore, per_s: u32, secs: f64) -> (usize, UdpSocket) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_nonblocking(true).unwrap();
    let forged: [u8; 14] = [
        0xfd, 0x02, 0x00, 0x00, 0xc8, 0x01, 0x01, 0xf5, 0x00, 0x00, 0x00, 0x01, 0x68, 0xb4,
    ];
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut junk = [0u8; 64];
    let start = Instant::now();
    let mut sent = 0usize;
    while start.elapsed().as_secs_f64() < secs {
        let due = (start.elapsed().as_secs_f64() * per_s as f64) as usize;
        while sent < due {
            let bytes: &[u8] = if sent.is_multiple_of(50) {
                &forged
            } else {
                for b in junk.iter_mut() {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    *b = seed as u8;
                }
                &junk[..(seed % 60 + 4) as usize]
            };
            let _ = sock.send_to(bytes, "127.0.0.1:14550");
            sent += 1;
        }
        core.link_mut().advance(1.0 / 30.0).unwrap();
        core.tick(1.0 / 30.0);
    }
    (sent, sock)
}

#[test]
fn mavlink_junk_at_2000_a_second_and_the_forged_landed_frame_change_nothing() {
    let _p = ports();
    let emu = InProcess::start(Protocol::MavlinkPx4, "");
    let rates = profiles::load("mavlink-px4").unwrap().rates;
    let link = MavlinkLink::connect("127.0.0.1", rates, None).unwrap();
    let mut core = core_on(Box::new(link), "mavlink-px4");
    take_off(&mut core);
    core.handle(Intent::StartAuto);
    tick_until(&mut core, 0.5, |_| false);
    let before = core.events().len();
    let t0 = Instant::now();
    let (sent, stranger) = flood(&mut core, 2000, 2.0);
    assert!(sent >= 3900, "{sent}");
    tick_until(&mut core, 1.0, |_| false);
    let after: Vec<_> = core.events()[before..].to_vec();
    // Nothing the station does changed: still in the air, still its own auto, no link
    // or control lost, no landing believed.
    assert!(core.mode().airborne(), "{after:?}");
    for kind in [EventKind::LinkLost, EventKind::Landed, EventKind::Landing] {
        assert!(after.iter().all(|e| e.kind != kind), "{after:?}");
    }
    assert!(
        after
            .iter()
            .all(|e| !e.detail.contains("took control") && !e.detail.contains("setpoints lost")),
        "{after:?}"
    );
    assert!(
        core.mode() == Mode::Auto || after.iter().any(|e| e.kind == EventKind::Converged),
        "{after:?}"
    );
    // The stranger heard nothing from the station: every command went to the vehicle.
    let mut buf = [0u8; 512];
    assert!(
        stranger.recv_from(&mut buf).is_err(),
        "the station answered a stranger"
    );
    // The vehicle got its setpoints all along (at least every 0.2 s).
    let sticks: Vec<Instant> = emu
        .log
        .lock()
        .iter()
        .filter(|(at, c)| *at >= t0 && matches!(c, Command::Stick(_)))
        .map(|(at, _)| *at)
        .collect();
    let gap = sticks
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .fold(0.0, f64::max);
    assert!(
        sticks.len() > 20 && gap < 0.2,
        "{} setpoints, gap {gap:.2} s",
        sticks.len()
    );
    // The operator is told someone else is on the network, and the panel counts them.
    let warnings = events_of(&core, EventKind::Warning);
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("from others than the vehicle ignored")),
        "{warnings:?}"
    );
    let snap = core.subscribe().borrow().clone();
    assert!(snap.telemetry.unwrap().health.foreign >= 3900);
    core.handle(Intent::Land);
    assert!(tick_until(&mut core, 20.0, |c| c.mode() == Mode::Armed));
}

#[test]
fn a_headless_mission_whose_drone_vanishes_after_the_photo_exits_4_not_0() {
    let _p = ports();
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let profile = home.path().join("quick.toml");
    std::fs::write(
        &profile,
        "base = \"tello\"\n[failsafe]\nlanding_give_up_s = 5.0\n",
    )
    .unwrap();
    let emu = support::process::Emulator::start("tello");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--link", "tello"])
        .args(["--addr", "127.0.0.1", "--max-time", "40", "--profile"])
        .arg(&profile)
        .arg("--photos")
        .arg(&photos)
        .envs(support::pty::station_env(home.path()))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The drone goes away for good the moment the photo is on disk.
    let until = Instant::now() + Duration::from_secs(60);
    let taken = loop {
        let jpg = std::fs::read_dir(&photos)
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| e.path().extension().is_some_and(|x| x == "jpg"));
        if jpg || Instant::now() > until {
            break jpg;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    drop(emu);
    let killed = Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(taken, "no photo: {}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{err}");
    assert!(
        err.contains("the landing was never confirmed within failsafe.landing_give_up_s (5 s)"),
        "{err}"
    );
    let waited = killed.elapsed().as_secs_f64();
    assert!((4.0..15.0).contains(&waited), "gave up after {waited:.1} s");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["landed"], false, "{r:#}");
    assert_eq!(r["captured"], true, "the photo was kept: {r:#}");
    let kinds: Vec<&str> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"link_lost") && !kinds.contains(&"landed"),
        "{kinds:?}"
    );
}

#[test]
fn a_restarted_mavlink_vehicle_is_heard_at_its_new_port_shown_landed_and_flies_again() {
    let _p = ports();
    let mut emu = InProcess::start(Protocol::MavlinkPx4, "");
    let rates = profiles::load("mavlink-px4").unwrap().rates;
    let link = MavlinkLink::connect("127.0.0.1", rates, None).unwrap();
    let mut core = core_on(Box::new(link), "mavlink-px4");
    take_off(&mut core);
    tick_until(&mut core, 1.0, |_| false);
    // The autopilot restarts: silent, then back from a new port, on the ground.
    emu.stop();
    assert!(tick_until(&mut core, 5.0, |c| !events_of(
        c,
        EventKind::LinkLost
    )
    .is_empty()));
    let _emu = InProcess::start(Protocol::MavlinkPx4, "");
    let back = Instant::now();
    assert!(
        tick_until(&mut core, 15.0, |c| !c.mode().airborne()),
        "{:?}",
        core.events()
    );
    eprintln!(
        "shown on the ground {:.1} s after the restart",
        back.elapsed().as_secs_f64()
    );
    let warnings = events_of(&core, EventKind::Warning);
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("the vehicle is now heard from")),
        "{warnings:?}"
    );
    let landed = events_of(&core, EventKind::Landed);
    assert!(
        landed
            .iter()
            .any(|e| e.contains("without the station asking")),
        "{landed:?}"
    );
    // Commands now go to the new port: it takes off again.
    if core.mode() == Mode::Disarmed {
        core.handle(Intent::Arm);
    }
    core.handle(Intent::TakeOff);
    assert!(
        tick_until(&mut core, 20.0, |c| c.mode() == Mode::Manual),
        "{:?}",
        core.events()
    );
    core.handle(Intent::Land);
    assert!(tick_until(&mut core, 20.0, |c| c.mode() == Mode::Armed));
}

/// A Tello that takes off but never comes down (a landing it cannot make: a branch, a
/// fault): it answers every command but `land`, and reports that it flies.
fn stuck_tello(stop: std::sync::Arc<std::sync::atomic::AtomicBool>) -> std::thread::JoinHandle<()> {
    use std::sync::atomic::Ordering;
    // The last test's emulator may still be closing its sockets: retry for a while.
    let until = Instant::now() + Duration::from_secs(5);
    let sock = loop {
        match UdpSocket::bind(("127.0.0.1", COMMAND_PORT)) {
            Ok(s) => break s,
            Err(e) if Instant::now() < until => {
                eprintln!("the command port is still taken ({e}), retrying");
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("cannot bind the Tello's command port: {e}"),
        }
    };
    std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_millis(100)))
            .unwrap();
        let out = UdpSocket::bind("127.0.0.1:0").unwrap();
        let (mut up, mut motor, mut last) = (false, 0.0, Instant::now());
        let mut buf = [0u8; 512];
        while !stop.load(Ordering::SeqCst) {
            if let Ok((n, from)) = sock.recv_from(&mut buf) {
                let cmd = String::from_utf8_lossy(&buf[..n]).to_string();
                if cmd == "takeoff" {
                    up = true;
                }
                if cmd != "land" && !cmd.starts_with("rc ") {
                    let _ = sock.send_to(b"ok", from);
                }
            }
            if last.elapsed() >= Duration::from_millis(100) {
                last = Instant::now();
                if up {
                    motor += 0.1;
                }
                let h = if up { "150" } else { "0" };
                let s = state(&[
                    ("h:140", &format!("h:{h}")),
                    ("time:12", &format!("time:{}", motor as u64)),
                ]);
                let _ = out.send_to(s.as_bytes(), ("127.0.0.1", STATE_PORT));
            }
        }
    })
}

#[test]
fn quit_waits_for_a_landing_that_never_comes_no_longer_than_the_give_up_time() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let _p = ports();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let drone = stuck_tello(stop.clone());
    let home = tempfile::tempdir().unwrap();
    let profile = home.path().join("quick.toml");
    std::fs::write(
        &profile,
        "base = \"tello\"\n[failsafe]\nlanding_give_up_s = 5.0\n",
    )
    .unwrap();
    let profile = profile.display().to_string();
    let args = [
        "--link",
        "tello",
        "--addr",
        "127.0.0.1",
        "--preview",
        "ascii",
        "--profile",
        &profile,
    ];
    let mut s = support::pty::Station::start(&args, home.path(), 120, 40);
    s.wait_for("bat ", 20);
    s.wait_for("profile quick", 5);
    s.keys("A");
    s.wait_for("ARMED", 5);
    s.keys("T");
    s.wait_for("MANUAL", 20);
    s.keys("Q");
    s.wait_for("Land it, then quit?", 5);
    let asked = Instant::now();
    s.keys("y");
    let code = s.wait_exit(30);
    let waited = asked.elapsed().as_secs_f64();
    stop.store(true, Ordering::SeqCst);
    drone.join().unwrap();
    assert_eq!(code, Some(1), "{}", s.screen());
    assert!((4.5..12.0).contains(&waited), "quit took {waited:.1} s");
    s.assert_restored();
    let screen = s.screen();
    assert!(
        screen.contains("did not confirm its landing within"),
        "{screen}"
    );
}
