//! Drone links over real loopback sockets, against the emulators and against hand-made
//! packets: a whole headless mission through `skyframe emulate`, link loss noticed
//! within a second, and malformed input counted and dropped. Every test here uses the
//! drones' fixed ports, so they take turns.

mod support;

use skyframe::compose::Style;
use skyframe::config::profiles;
use skyframe::config::settings::StrategyKind;
use skyframe::flight::{EventKind, FlightCore, Intent, Mode};
use skyframe::link::ardrone::link::ArdroneLink;
use skyframe::link::mavlink::link::MavlinkLink;
use skyframe::link::tello::link::TelloLink;
use skyframe::link::Link;
use skyframe::proto::ardrone::navdata::{self, CtrlState, Demo, Navdata};
use skyframe::proto::ardrone::pave;
use skyframe::setup::{core_with, CoreParts, Tuning};
use skyframe::sim::emulate::{EmulatorOptions, Protocol};
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;
use skyframe::vision::PipelineConfig;
use std::io::Write;
use std::net::{TcpListener, UdpSocket};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::emulator::{take_off, tick_until};
use support::process::Emulator;

static PORTS: Mutex<()> = Mutex::new(());

fn ports() -> std::sync::MutexGuard<'static, ()> {
    PORTS.lock().unwrap_or_else(|e| e.into_inner())
}

/// A headless mission over `link`; its JSON and the folder its photo is in.
fn headless_over(link: &str) -> (serde_json::Value, tempfile::TempDir) {
    let photos = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args([
            "fly",
            "--headless",
            "--auto",
            "--json",
            "--link",
            link,
            "--addr",
            "127.0.0.1",
            "--max-time",
            "40",
            "--photos",
        ])
        .arg(photos.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{err}\n{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let photo = r["photo"].as_str().unwrap();
    assert!(std::path::Path::new(photo).is_file(), "{photo}");
    (r, photos)
}

fn kinds(r: &serde_json::Value) -> Vec<String> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn ardrone_mission_over_loopback_takes_off_finds_captures_and_lands() {
    let _p = ports();
    let emu = Emulator::start("ardrone");
    let (r, _photos) = headless_over("ardrone");
    assert_eq!(r["scene"], "ardrone:127.0.0.1");
    assert_eq!(
        r["profile"], "ardrone",
        "--link ardrone flies its own profile"
    );
    assert_eq!(r["captured"], true);
    assert!(r["final"]["E"].as_f64().unwrap() >= 0.9, "{}", r["final"]);
    let k = kinds(&r);
    for want in [
        "armed",
        "takeoff",
        "subject_found",
        "converged",
        "captured",
        "landing",
        "landed",
    ] {
        assert!(k.iter().any(|x| x == want), "{want} missing from {k:?}");
    }
    assert!(!k.iter().any(|x| x == "link_lost"), "{k:?}");
    assert_eq!(emu.stop(), Some(0), "the emulator stops cleanly on SIGINT");
}

fn core_on(link: Box<dyn Link>) -> FlightCore {
    let p = profiles::load("ardrone").unwrap();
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

/// Flies on `protocol`'s emulator in-process, stops the emulator during auto, and checks
/// the core reports the link lost within a second and leaves auto with a hover.
fn loss_is_reported_within_a_second(protocol: Protocol, connect: fn() -> Box<dyn Link>) {
    let stop = Arc::new(AtomicBool::new(false));
    let opts = EmulatorOptions::loopback(Scene::builtin("portrait").unwrap().unwrap(), 3);
    let (tx, rx) = std::sync::mpsc::channel();
    let s = stop.clone();
    let emu = std::thread::spawn(move || protocol.serve(&opts, s, Some(tx)));
    rx.recv().unwrap();
    let mut core = core_on(connect());
    take_off(&mut core);
    core.handle(Intent::StartAuto);
    tick_until(&mut core, 1.0, |_| false);
    assert_eq!(core.mode(), Mode::Auto);
    let t0 = core.now();
    stop.store(true, Ordering::SeqCst);
    emu.join().unwrap().unwrap();
    assert!(
        tick_until(&mut core, 3.0, |c| c
            .events()
            .iter()
            .any(|e| e.kind == EventKind::LinkLost)),
        "link loss reported: {:?}",
        core.events()
    );
    let lost = core
        .events()
        .iter()
        .find(|e| e.kind == EventKind::LinkLost)
        .unwrap();
    assert!(
        lost.t - t0 <= 1.2,
        "reported {:.2} s after the emulator stopped",
        lost.t - t0
    );
    assert_eq!(core.mode(), Mode::Manual, "auto is left when the link goes");
    assert!(core.last_stick().is_hover());
}

#[test]
fn stopping_an_emulator_mid_flight_is_reported_within_a_second() {
    let _p = ports();
    loss_is_reported_within_a_second(Protocol::Ardrone, || {
        Box::new(ArdroneLink::connect("127.0.0.1").unwrap())
    });
    loss_is_reported_within_a_second(Protocol::Tello, || {
        Box::new(TelloLink::connect("127.0.0.1").unwrap())
    });
    loss_is_reported_within_a_second(Protocol::Mavlink, || {
        let rates = profiles::load("mavlink-ardupilot").unwrap().rates;
        Box::new(MavlinkLink::connect("127.0.0.1", rates, None).unwrap())
    });
}

#[test]
fn tello_mission_over_loopback_takes_off_finds_captures_and_lands() {
    let _p = ports();
    let emu = Emulator::start("tello");
    let (r, _photos) = headless_over("tello");
    assert_eq!(r["scene"], "tello:127.0.0.1");
    assert_eq!(r["profile"], "tello", "--link tello flies its own profile");
    assert_eq!(r["captured"], true);
    let k = kinds(&r);
    for want in ["takeoff", "subject_found", "captured", "landed"] {
        assert!(k.iter().any(|x| x == want), "{want} missing from {k:?}");
    }
    assert_eq!(emu.stop(), Some(0));
}

#[test]
fn mavlink_missions_over_loopback_with_ardupilot_and_px4_modes() {
    let _p = ports();
    for protocol in ["mavlink", "mavlink-px4"] {
        let emu = Emulator::start(protocol);
        let (r, _photos) = headless_over("mavlink");
        assert_eq!(r["scene"], "mavlink:udpin:127.0.0.1:14550", "{protocol}");
        assert_eq!(r["profile"], "mavlink-px4", "{protocol}");
        assert_eq!(r["captured"], true, "{protocol}");
        let k = kinds(&r);
        for want in ["takeoff", "subject_found", "captured", "landed"] {
            assert!(
                k.iter().any(|x| x == want),
                "{protocol}: {want} missing from {k:?}"
            );
        }
        assert!(!k.iter().any(|x| x == "error"), "{protocol}: {k:?}");
        // The vehicle's GLOBAL_POSITION_INT fix is in the photo's EXIF, near its home.
        let photo = std::path::PathBuf::from(r["photo"].as_str().unwrap());
        let e = support::exif::read(&photo);
        use exif::Tag;
        let lat = support::exif::degrees(&e, Tag::GPSLatitude, Tag::GPSLatitudeRef);
        let lon = support::exif::degrees(&e, Tag::GPSLongitude, Tag::GPSLongitudeRef);
        let home = skyframe::sim::emulate::mavlink::HOME;
        let (lat, lon) = (lat.expect("GPS latitude"), lon.expect("GPS longitude"));
        // Within 50 m of home: the scene's flight volume.
        assert!(
            (lat - home.lat_deg).abs() < 50.0 / 111_000.0,
            "{protocol}: {lat}"
        );
        assert!(
            (lon - home.lon_deg).abs() < 50.0 / 75_000.0,
            "{protocol}: {lon}"
        );
        assert!(e.get_field(Tag::GPSAltitude, exif::In::PRIMARY).is_some());
        assert!(support::exif::text(&e, Tag::Model)
            .unwrap()
            .starts_with("mavlink"));
        // The vehicle's own mode and its receiver's fix, as the sidecar keeps them.
        let side: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(photo.with_extension("json")).unwrap())
                .unwrap();
        let vehicle = &side["telemetry"]["vehicle"];
        let mode = if protocol == "mavlink-px4" {
            "OFFBOARD"
        } else {
            "GUIDED"
        };
        assert_eq!(vehicle["mode"], mode, "{protocol}: {vehicle}");
        assert_eq!(vehicle["fix"], "fix3d", "{protocol}: {vehicle}");
        assert_eq!(vehicle["satellites"], 14, "{protocol}: {vehicle}");
        // Its gimbal, found from the device's heartbeat and the manager's information:
        // its range, its attitude, and the station holding its control. How far the
        // servo tilts it is the search's choice (it may stay near the scene's 8 degrees
        // down); the_station_tilts_the_emulator_s_gimbal… checks the pitch is streamed.
        let gimbal = &vehicle["gimbal"];
        assert_eq!(
            gimbal["pitch_min_deg"].as_f64().map(f64::round),
            Some(-90.0),
            "{protocol}: {vehicle}"
        );
        assert_eq!(
            gimbal["pitch_max_deg"].as_f64().map(f64::round),
            Some(30.0),
            "{protocol}: {vehicle}"
        );
        let pitch = gimbal["pitch_deg"].as_f64().expect("the gimbal's attitude");
        assert!(
            (-90.0..=30.0).contains(&pitch),
            "{protocol}: the gimbal's attitude within its range: {vehicle}"
        );
        assert_eq!(
            (&gimbal["controlled"], &gimbal["ours"]),
            (&serde_json::json!(true), &serde_json::json!(true)),
            "{protocol}: the station holds it: {vehicle}"
        );
        assert_eq!(emu.stop(), Some(0));
    }
}

#[test]
fn malformed_mavlink_and_rtp_input_is_counted_and_dropped() {
    let _p = ports();
    let mut link = MavlinkLink::connect(
        "127.0.0.1",
        profiles::load("mavlink-px4").unwrap().rates,
        None,
    )
    .unwrap();
    let out = UdpSocket::bind("127.0.0.1:0").unwrap();
    // Not MAVLink at all, a MAVLink 2 start byte with a truncated frame, a bad CRC.
    out.send_to(b"hello there", "127.0.0.1:14550").unwrap();
    out.send_to(&[0xfd, 9, 0, 0, 0, 1, 1, 0, 0, 0], "127.0.0.1:14550")
        .unwrap();
    out.send_to(
        &[0xfe, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 3, 81, 4, 3, 0xde, 0xad],
        "127.0.0.1:14550",
    )
    .unwrap();
    // RTP junk on the video port.
    out.send_to(
        &[0x80, 96, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 31, 0],
        "127.0.0.1:5600",
    )
    .unwrap();
    out.send_to(b"xx", "127.0.0.1:5600").unwrap();
    std::thread::sleep(Duration::from_millis(600));
    assert!(!link.ready(), "no vehicle heartbeat came, so no telemetry");
    assert!(link.telemetry().is_none());
    assert!(link.frame().is_none());
    // A real heartbeat makes it ready; the junk did not break the stream.
    let emu_stop = Arc::new(AtomicBool::new(false));
    let opts = EmulatorOptions::loopback(Scene::builtin("portrait").unwrap().unwrap(), 1);
    let (tx, rx) = std::sync::mpsc::channel();
    let s = emu_stop.clone();
    let emu = std::thread::spawn(move || Protocol::MavlinkPx4.serve(&opts, s, Some(tx)));
    rx.recv().unwrap();
    let until = Instant::now() + Duration::from_secs(5);
    while !link.ready() {
        assert!(Instant::now() < until, "no heartbeat after the junk");
        std::thread::sleep(Duration::from_millis(50));
    }
    let t = link.telemetry().unwrap();
    assert!(t.health.loss > 0.0, "the junk was counted: {:?}", t.health);
    emu_stop.store(true, Ordering::SeqCst);
    emu.join().unwrap().unwrap();
}

#[test]
fn malformed_tello_state_and_video_are_counted_and_dropped() {
    let _p = ports();
    let drone = UdpSocket::bind("127.0.0.1:8889").unwrap();
    drone
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut link = TelloLink::connect("127.0.0.1").unwrap();
    let mut buf = [0u8; 256];
    let (n, gs) = drone.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"command", "SDK mode first");
    drone.send_to(b"ok", gs).unwrap();
    let out = UdpSocket::bind("127.0.0.1:0").unwrap();
    let good = "pitch:0;roll:0;yaw:90;vgx:0;vgy:0;vgz:0;templ:60;temph:63;tof:10;h:0;bat:64;baro:1.00;time:0;agx:0.00;agy:0.00;agz:-1000.00;\r\n";
    for junk in [
        &b"\xff\xfe"[..],
        b"pitch:1;",
        b"pitch:x;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;h:0;bat:1;",
        good.as_bytes(),
    ] {
        out.send_to(junk, "127.0.0.1:8890").unwrap();
    }
    // Video: a datagram longer than the Tello ever sends, then junk H.264.
    out.send_to(&[0u8; 1500], "127.0.0.1:11111").unwrap();
    out.send_to(&[0, 0, 0, 1, 0x65, 9, 9, 9], "127.0.0.1:11111")
        .unwrap();
    std::thread::sleep(Duration::from_millis(400));
    let t = link.telemetry().expect("the good state parsed");
    assert_eq!(t.battery, 64.0);
    assert!((t.yaw_deg - 90.0).abs() < 1e-9);
    assert!(t.health.loss > 0.3, "loss {}", t.health.loss);
    assert!(link.frame().is_none());
}

/// A stand-in drone on the AR.Drone's ports, sending what the test says.
#[test]
fn malformed_navdata_and_video_are_counted_and_dropped_never_a_crash() {
    let _p = ports();
    let nav = UdpSocket::bind("127.0.0.1:5554").unwrap();
    let _at = UdpSocket::bind("127.0.0.1:5556").unwrap();
    let video = TcpListener::bind("127.0.0.1:5555").unwrap();
    nav.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut link = ArdroneLink::connect("127.0.0.1").unwrap();
    let mut buf = [0u8; 64];
    let (_, gs) = nav
        .recv_from(&mut buf)
        .expect("the link says hello to navdata");
    let good = |seq: u32, battery: u32| {
        navdata::build(&Navdata {
            state: navdata::STATE_NAVDATA_DEMO,
            sequence: seq,
            demo: Some(Demo {
                ctrl_state: CtrlState::Landed,
                battery,
                theta: 0.0,
                phi: 0.0,
                psi: 45_000.0,
                altitude_mm: 0,
                v_mm_s: [0.0; 3],
            }),
        })
    };
    let mut bad_sum = good(5, 10);
    bad_sum[30] ^= 0xff;
    let packets: Vec<Vec<u8>> = vec![
        b"hello".to_vec(),
        good(10, 80)[..50].to_vec(),
        bad_sum,
        vec![0; 200],
        good(10, 80),
        good(9, 11),  // out of order: dropped
        good(10, 12), // repeated: dropped
    ];
    for p in &packets {
        nav.send_to(p, gs).unwrap();
    }
    // Video: junk, then a PaVE frame whose H.264 is junk.
    let (mut tcp, _) = video.accept().unwrap();
    tcp.write_all(b"not a video stream at all").unwrap();
    let h = pave::Header {
        version: 3,
        codec: pave::CODEC_H264,
        header_size: 68,
        payload_size: 16,
        width: 1280,
        height: 720,
        frame_number: 1,
        timestamp_ms: 0,
        frame_type: 1,
    };
    tcp.write_all(&h.encode()).unwrap();
    tcp.write_all(&[0, 0, 0, 1, 0x65, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11])
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let t = link.telemetry().expect("the good packet parsed");
    assert_eq!(t.battery, 80.0, "only the valid, in-order packet counts");
    assert!((t.yaw_deg - 45.0).abs() < 1e-6);
    assert!(t.health.loss > 0.5, "loss {}", t.health.loss);
    assert!(link.frame().is_none());
    // Silence is reported: no more packets, and within a second it shows.
    std::thread::sleep(Duration::from_millis(1100));
    assert!(link.telemetry().unwrap().health.since_telemetry_s > 1.0);
}

/// A headless mission over MAVLink against `emu`'s arguments, with the station's log:
/// its JSON and the log's text.
fn mavlink_mission_logged(emu_args: &[&str], max_time: &str) -> (serde_json::Value, String) {
    let emu = Emulator::start_with(emu_args);
    let home = tempfile::tempdir().unwrap();
    let photos = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--link", "mavlink"])
        .args(["--addr", "127.0.0.1", "--max-time", max_time, "--photos"])
        .arg(photos.path())
        .envs(support::pty::station_env(home.path()))
        .output()
        .unwrap();
    let r: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(emu.stop(), Some(0));
    (r, support::pty::log_text(home.path()))
}

#[test]
fn the_station_tilts_the_emulator_s_gimbal_and_flies_throttle_only_without_one() {
    let _p = ports();
    // With the gimbal: control taken for the station, then the pitch streamed.
    let (r, log) = mavlink_mission_logged(&["--protocol", "mavlink-px4"], "40");
    assert_eq!(r["captured"], true, "{r:#}");
    let configure = log
        .find("gimbal: MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE for the station")
        .unwrap_or_else(|| panic!("control never asked for:\n{log}"));
    let streamed = log
        .find("gimbal: streaming GIMBAL_MANAGER_SET_PITCHYAW")
        .unwrap_or_else(|| panic!("no pitch streamed:\n{log}"));
    assert!(configure < streamed, "control first, then the pitch");
    // Without one (--no-gimbal): no gimbal reported, none commanded, the search flown
    // and captured by the sticks alone.
    let (r, log) = mavlink_mission_logged(&["--protocol", "mavlink-px4", "--no-gimbal"], "40");
    assert_eq!(r["captured"], true, "{r:#}");
    let photo = std::path::PathBuf::from(r["photo"].as_str().unwrap());
    let side: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(photo.with_extension("json")).unwrap_or_default(),
    )
    .unwrap_or_default();
    assert!(side["telemetry"]["vehicle"]["gimbal"].is_null(), "{side}");
    assert!(
        !log.contains("GIMBAL_MANAGER"),
        "a gimbal command without a gimbal:\n{log}"
    );
}

#[test]
fn a_gimbal_that_falls_silent_mid_search_is_said_and_the_station_stops_commanding_it() {
    let _p = ports();
    // The landscape scene: a search of several seconds; the gimbal's device dies 6 s
    // after take-off (PX4's take-off alone takes 4 to 5 s).
    let (r, log) = mavlink_mission_logged(
        &[
            "--protocol",
            "mavlink-px4",
            "--scene",
            "landscape",
            "--inject",
            "gimbal-silence@6",
        ],
        "30",
    );
    let events = r["events"].as_array().unwrap();
    let said = events
        .iter()
        .find(|e| {
            e["kind"] == "warning"
                && e["detail"]
                    .as_str()
                    .unwrap()
                    .contains("gimbal stopped answering")
        })
        .unwrap_or_else(|| panic!("no event: {events:#?}"));
    assert!(said["detail"].as_str().unwrap().contains("throttle only"));
    // What the vehicle received: after the event, no gimbal command at all.
    let after = log
        .split_once("gimbal stopped answering")
        .unwrap_or_else(|| panic!("not in the log:\n{log}"))
        .1;
    assert!(
        !after.contains("gimbal: streaming GIMBAL_MANAGER_SET_PITCHYAW")
            && !after.contains("MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE"),
        "the station commanded the silent gimbal:\n{after}"
    );
    if log.contains("gimbal: streaming GIMBAL_MANAGER_SET_PITCHYAW") {
        assert!(
            after.contains("gimbal: stopped streaming"),
            "the stream did not stop:\n{after}"
        );
    }
}

#[test]
fn a_pilot_taking_the_vehicle_back_mid_search_ends_auto_and_the_station_does_not_fight() {
    let _p = ports();
    for protocol in ["mavlink-px4", "mavlink"] {
        // The pilot's switch to Hold comes 7 s after take-off (PX4's take-off alone,
        // with its climb and the setpoints streamed before OFFBOARD, takes 4 to 5 s).
        // The station flies the simplex, whose search takes a minute: the switch comes
        // during it however fast the take-off was (the servo's landscape search, some
        // 5 s, could end before it).
        let emu = Emulator::start_with(&[
            "--protocol",
            protocol,
            "--scene",
            "landscape",
            "--inject",
            "pilot-hold@7",
        ]);
        let home = tempfile::tempdir().unwrap();
        let photos = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
            .args(["fly", "--headless", "--auto", "--json", "--link", "mavlink"])
            .args(["--addr", "127.0.0.1", "--max-time", "30", "--photos"])
            .arg(photos.path())
            .args(["--strategy", "simplex"])
            .envs(support::pty::station_env(home.path()))
            .output()
            .unwrap();
        let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
            panic!("{protocol}: {e}: {}", String::from_utf8_lossy(&out.stderr))
        });
        assert_eq!(r["captured"], false, "{protocol}: {r:#}");
        let events = r["events"].as_array().unwrap();
        let said = |kind: &str, text: &str| {
            events
                .iter()
                .position(|e| e["kind"] == kind && e["detail"].as_str().unwrap().contains(text))
        };
        // The vehicle's own words, then auto left, then the mission lands it.
        let pilot = said("error", "vehicle: RC: pilot switched to").expect("the STATUSTEXT");
        let left = said("manual", "the vehicle took control")
            .unwrap_or_else(|| panic!("{protocol}: auto left: {events:#?}"));
        let landed = said("landed", "").expect("landed");
        assert!(pilot < left && left < landed, "{protocol}: {events:#?}");
        // No fight: after the pilot's switch the station never asked for a mode again.
        let log = support::pty::log_text(home.path());
        let after = log
            .split_once("pilot switched to")
            .unwrap_or_else(|| panic!("{protocol}: not in the log:\n{log}"))
            .1;
        assert!(
            !after.contains("MAV_CMD_DO_SET_MODE"),
            "{protocol}: the station asked for a mode again:\n{after}"
        );
        assert!(after.contains("MAV_CMD_NAV_LAND"), "{protocol}: {after}");
        assert_eq!(emu.stop(), Some(0));
    }
}

#[test]
fn a_refused_arm_reaches_the_event_log_with_the_vehicle_s_reason() {
    use mavlink::{Connectable, MavConnection, MavHeader};
    use skyframe::link::LinkNote;
    use skyframe::proto::mavlink::common::*;
    let _p = ports();
    let mut link = MavlinkLink::connect(
        "127.0.0.1",
        profiles::load("mavlink-px4").unwrap().rates,
        None,
    )
    .unwrap();
    // A vehicle on the ground that refuses to arm and says why, as PX4 does.
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect("127.0.0.1:14550").unwrap();
    let conn = mavlink::UdpConfig::from_socket(sock, mavlink::UdpMode::Udpout)
        .unwrap()
        .read_timeout(Duration::from_millis(50))
        .connect::<MavMessage>()
        .unwrap();
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let vehicle = std::thread::spawn(move || {
        let mut last_beat = Instant::now() - Duration::from_secs(2);
        while !s.load(Ordering::SeqCst) {
            if last_beat.elapsed() > Duration::from_millis(500) {
                last_beat = Instant::now();
                let hb = HEARTBEAT_DATA {
                    custom_mode: (4 << 16) | (3 << 24),
                    mavtype: MavType::MAV_TYPE_QUADROTOR,
                    autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
                    base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    system_status: MavState::MAV_STATE_STANDBY,
                    mavlink_version: 3,
                };
                let _ = conn.send(&header, &MavMessage::HEARTBEAT(hb));
                let landed = EXTENDED_SYS_STATE_DATA {
                    landed_state: MavLandedState::MAV_LANDED_STATE_ON_GROUND,
                    ..Default::default()
                };
                let _ = conn.send(&header, &MavMessage::EXTENDED_SYS_STATE(landed));
            }
            if let Ok((_, MavMessage::COMMAND_LONG(c))) = conn.recv() {
                let text = STATUSTEXT_DATA {
                    severity: MavSeverity::MAV_SEVERITY_CRITICAL,
                    text: "Arming denied: low battery".into(),
                };
                let _ = conn.send(&header, &MavMessage::STATUSTEXT(text));
                let ack = COMMAND_ACK_DATA {
                    command: c.command,
                    result: MavResult::MAV_RESULT_DENIED,
                };
                let _ = conn.send(&header, &MavMessage::COMMAND_ACK(ack));
            }
        }
    });
    let until = Instant::now() + Duration::from_secs(5);
    while !link.ready() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    link.takeoff().unwrap();
    let mut notes = Vec::new();
    let refused = |n: &LinkNote| matches!(n, LinkNote::Error(e) if e.contains("MAV_CMD_COMPONENT_ARM_DISARM refused"));
    let until = Instant::now() + Duration::from_secs(5);
    while !notes.iter().any(refused) && Instant::now() < until {
        notes.extend(std::iter::from_fn(|| link.take_note()));
        std::thread::sleep(Duration::from_millis(20));
    }
    stop.store(true, Ordering::SeqCst);
    vehicle.join().unwrap();
    assert!(
        notes.contains(&LinkNote::Error(
            "vehicle: Arming denied: low battery".into()
        )),
        "{notes:?}"
    );
    assert!(
        notes.iter().any(|n| matches!(n, LinkNote::Error(e) if e.contains("MAV_CMD_COMPONENT_ARM_DISARM refused: MAV_RESULT_DENIED"))),
        "{notes:?}"
    );
    assert_eq!(
        link.telemetry().unwrap().state,
        skyframe::drone::FlightState::Landed,
        "the take-off was given up"
    );
}

#[test]
fn with_signing_on_the_station_sets_up_the_vehicle_and_ignores_spoofed_telemetry() {
    use mavlink::{Connectable, MavConnection, MavHeader};
    use skyframe::drone::FlightState;
    use skyframe::link::LinkNote;
    use skyframe::proto::mavlink::common::*;
    use skyframe::proto::mavlink_signing::{Signer, SigningKey};
    let _p = ports();
    // The vehicle starts without a key: the station gives it one with SETUP_SIGNING.
    let home = tempfile::tempdir().unwrap();
    let emu = Emulator::start_in(
        home.path(),
        &["--protocol", "mavlink-px4", "--scene", "portrait"],
    );
    let key = SigningKey::from_hex(&"5a".repeat(32)).unwrap();
    let rates = profiles::load("mavlink-px4").unwrap().rates;
    let mut link = MavlinkLink::connect("127.0.0.1", rates, Some(key)).unwrap();
    let until = Instant::now() + Duration::from_secs(10);
    while link.telemetry().is_none_or(|t| t.battery < 90.0) && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
    }
    // Past the setup's grace: from here only signed messages count.
    std::thread::sleep(Duration::from_secs(4));
    // Someone else on the network claims to be system 1: battery nearly flat, in the
    // air, armed; unsigned, then signed with another key.
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect("127.0.0.1:14550").unwrap();
    let spoofer = mavlink::UdpConfig::from_socket(sock, mavlink::UdpMode::Udpout)
        .unwrap()
        .connect::<MavMessage>()
        .unwrap();
    let wrong = Signer::new(&SigningKey::from_hex(&"77".repeat(32)).unwrap(), 0);
    let header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let lies = [
        MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
            battery_remaining: 3,
            ..Default::default()
        }),
        MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            landed_state: MavLandedState::MAV_LANDED_STATE_IN_AIR,
            ..Default::default()
        }),
    ];
    for _ in 0..20 {
        for m in &lies {
            spoofer.send(&header, m).unwrap();
            spoofer.send_raw(&wrong.sign((1, 1), m)).unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let t = link.telemetry().unwrap();
    assert!(
        t.battery > 50.0,
        "a spoofed battery was read: {}",
        t.battery
    );
    assert_eq!(
        t.state,
        FlightState::Landed,
        "a spoofed landed state was read"
    );
    // From another address than the vehicle's, they never reach the signature check:
    // the peer lock ignores them (and says so).
    let notes: Vec<LinkNote> = std::iter::from_fn(|| link.take_note()).collect();
    assert!(
        notes.iter().any(|n| matches!(n, LinkNote::Warning(e) if e.contains("MAVLink datagrams from others than the vehicle ignored"))),
        "{notes:?}"
    );
    assert!(link.telemetry().unwrap().health.foreign >= 80);
    // The station's own commands, signed, are still taken: it flies.
    link.takeoff().unwrap();
    let until = Instant::now() + Duration::from_secs(20);
    while link.telemetry().unwrap().state != FlightState::Flying && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(link.telemetry().unwrap().state, FlightState::Flying);
    link.land().unwrap();
    let until = Instant::now() + Duration::from_secs(20);
    while link.telemetry().unwrap().state != FlightState::Landed && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(link.telemetry().unwrap().state, FlightState::Landed);
    drop(link);
    assert_eq!(emu.stop(), Some(0));
    let log = support::pty::log_text(home.path());
    assert!(
        log.contains("MAVLink signing set up by the ground station on=true"),
        "{log}"
    );
    assert!(!log.contains(&"5a".repeat(32)), "the key is never logged");
}

#[test]
fn the_emulator_refuses_mavlink_only_faults_and_keys_it_cannot_use_and_names_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.key");
    std::fs::write(&bad, "not a key").unwrap();
    let bad = bad.to_str().unwrap();
    for (args, want) in [
        (
            vec!["--protocol", "tello", "--inject", "pilot-hold@3"],
            "only a MAVLink vehicle has flight modes a pilot can switch; use --protocol mavlink or mavlink-px4",
        ),
        (
            vec!["--protocol", "ardrone", "--signing-key-file", bad],
            "--signing-key-file: only MAVLink signs",
        ),
        (
            vec!["--protocol", "tello", "--no-camera"],
            "--no-camera: only a MAVLink vehicle has a camera component to leave out",
        ),
        (
            vec!["--protocol", "ardrone", "--profile", "sim"],
            "--profile: only the MAVLink emulators have a gimbal whose rate it sets",
        ),
        (
            vec!["--protocol", "mavlink", "--signing-key-file", bad],
            "not a signing key: use 64 hexadecimal digits (0-9, a-f)",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
            .arg("emulate")
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("not a key"), "the file's text is not repeated: {err}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--inject", "pilot-hold@3"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("the simulator has no flight modes for a pilot to switch"),
        "{err}"
    );
}
