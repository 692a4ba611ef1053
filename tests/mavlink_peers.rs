//! The MAVLink emulators against ground-station software nobody here wrote: MAVSDK (the
//! PX4 project's SDK, its C++ core in the Python wheel) and pymavlink (ArduPilot's
//! MAVLink library, through its mavutil helpers), from the venv `scripts/setup` makes.
//! Each connects on a loopback port of its own, reads what a GCS shows, sets the
//! take-off height, arms, takes off to it, lands and disarms. Then the ground station
//! against a vehicle whose pilot takes it back mid-search.

mod support;

use serde_json::Value;
use std::process::Command;
use support::process::{peer, run_peer, venv_python, Emulator};

/// Runs `script PORT FIRMWARE EXTRA..` against `protocol`'s emulator sending to PORT
/// (its video to PORT + 1, where nobody listens); the script's JSON.
fn fly_peer(script: &str, protocol: &str, firmware: &str, port: u16, extra: &[&str]) -> Value {
    fly_peer_on(&[], script, protocol, firmware, port, extra)
}

/// `fly_peer` against an emulator started with `emulator_extra` as well.
fn fly_peer_on(
    emulator_extra: &[&str],
    script: &str,
    protocol: &str,
    firmware: &str,
    port: u16,
    extra: &[&str],
) -> Value {
    let emu = Emulator::mavlink_on(protocol, port, emulator_extra);
    let gcs = port.to_string();
    let mut args = vec![gcs.as_str(), firmware];
    args.extend_from_slice(extra);
    run_peer(script, &args, emu, protocol)
}

fn steps(r: &Value) -> Vec<String> {
    r["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["step"].as_str().unwrap().to_string())
        .collect()
}

const GCS_STEPS: [&str; 12] = [
    "flight_mode",
    "armed_reads_false",
    "battery",
    "position",
    "home",
    "landed_state",
    "set_takeoff_altitude",
    "arm",
    "takeoff",
    "at_takeoff_altitude",
    "landed",
    "disarm",
];

fn mavsdk_against(protocol: &str, firmware: &str, port: u16) {
    // Connected for 60 s in all: the heartbeats must not time out once.
    let r = fly_peer("mavsdk_gcs.py", protocol, firmware, port, &["60"]);
    let done = steps(&r);
    for want in GCS_STEPS.iter().chain(&["connected"]) {
        assert!(done.iter().any(|s| s == want), "{want} not done: {done:?}");
    }
    assert_eq!(r["heartbeat_timeouts"], 0, "{r:#}");
}

#[test]
fn mavsdk_flies_the_px4_emulator_through_every_gcs_step() {
    mavsdk_against("mavlink-px4", "px4", 14610);
}

#[test]
fn mavsdk_flies_the_ardupilot_emulator_through_every_gcs_step() {
    mavsdk_against("mavlink", "ardupilot", 14620);
}

fn pymavlink_against(protocol: &str, firmware: &str, port: u16) {
    // Connected for 60 s in all, as MAVSDK.
    let r = fly_peer("pymavlink_gcs.py", protocol, firmware, port, &["60"]);
    let done = steps(&r);
    for want in GCS_STEPS.iter().chain(&["connected"]) {
        assert!(done.iter().any(|s| s == want), "{want} not done: {done:?}");
    }
    // Heartbeats at 1 Hz from the autopilot all along, whatever the helpers were
    // waiting on.
    let gap = r["longest_heartbeat_gap_s"].as_f64().unwrap();
    assert!(gap < 1.5, "a {gap} s gap between heartbeats: {r:#}");
    assert!(r["heartbeats"].as_u64().unwrap() >= 58, "{r:#}");
}

#[test]
fn pymavlink_flies_the_px4_emulator_through_every_gcs_step() {
    pymavlink_against("mavlink-px4", "px4", 14630);
}

#[test]
fn pymavlink_flies_the_ardupilot_emulator_through_every_gcs_step() {
    pymavlink_against("mavlink", "ardupilot", 14640);
}

#[test]
fn the_station_flies_a_vehicle_built_on_mavsdk_s_autopilot_plugins() {
    // MAVSDK's ActionServer, TelemetryServer, ParamServer and MavlinkDirectServer on
    // the other side of the station's link: its command handling and its encoding.
    let port = 14650;
    let vehicle = std::process::Command::new(venv_python())
        .arg(peer("mavsdk_vehicle.py"))
        .args([&port.to_string(), "90"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let addr = format!("udpin:127.0.0.1:{port}");
    let mut s = support::pty::Station::start(
        &[
            "--link",
            "mavlink",
            "--addr",
            &addr,
            "--preview",
            "ascii",
            "--photos",
            photos.to_str().unwrap(),
        ],
        home.path(),
        160,
        48,
    );
    // Its telemetry in the panel: the battery it publishes, then the height it climbs to.
    s.wait_for("battery   87 %", 20);
    s.wait_for("DISARMED", 5);
    s.keys("A");
    s.wait_for("ARMED", 5);
    s.keys("T");
    // Flying the station's sticks once its take-off ends in OFFBOARD.
    s.wait_for("MANUAL", 30);
    s.wait_for("altitude  1.5", 5);
    for _ in 0..10 {
        s.keys("w");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    let code = s.wait_exit(10);
    assert_eq!(code, Some(0), "{}", s.screen());
    s.assert_restored();
    let out = vehicle.wait_with_output().unwrap();
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let what: Vec<&str> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["what"].as_str().unwrap())
        .collect();
    for want in [
        "armed",
        "takeoff",
        "mode OFFBOARD",
        "mode LAND",
        "touchdown, disarmed",
    ] {
        assert!(what.contains(&want), "{want} not in {what:?}");
    }
    assert!(r["setpoints_moving"].as_u64().unwrap() > 0, "{r:#}");
    assert!(r["max_alt"].as_f64().unwrap() >= 1.4, "{r:#}");
}

/// A fresh signing key in a file, as 64 hex digits.
fn key_file(dir: &std::path::Path) -> (std::path::PathBuf, String) {
    let hex: String = (0..32)
        .map(|i| format!("{:02x}", (i * 37 + 11) as u8 ^ std::process::id() as u8))
        .collect();
    let path = dir.join("vehicle.key");
    std::fs::write(&path, &hex).unwrap();
    (path, hex)
}

fn pymavlink_signing(port: u16, key_file: &std::path::Path, key: &str) -> Value {
    let (gcs, video) = (port.to_string(), (port + 1).to_string());
    let emu = Emulator::start_with(&[
        "--protocol",
        "mavlink",
        "--gcs-port",
        &gcs,
        "--video-port",
        &video,
        "--signing-key-file",
        key_file.to_str().unwrap(),
    ]);
    let out = Command::new(venv_python())
        .arg(peer("pymavlink_signing.py"))
        .args([gcs.as_str(), key])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(emu.stop(), Some(0));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn a_signing_vehicle_ignores_a_foreign_peer_and_takes_pymavlink_with_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let (file, key) = key_file(dir.path());
    // Unsigned DO_SET_MODE and ARM from a peer without the key: not one answered, and
    // the (signed) heartbeat never shows them taken.
    let foreign = pymavlink_signing(14670, &file, "none");
    assert_eq!(foreign["heartbeat"], true, "{foreign}");
    assert_eq!(foreign["acks"], serde_json::json!([]), "{foreign}");
    assert_eq!(foreign["armed"], false, "{foreign}");
    assert_eq!(foreign["guided"], false, "{foreign}");
    // The same, signed with the key: both accepted.
    let owner = pymavlink_signing(14680, &file, &key);
    let acks = owner["acks"].as_array().unwrap();
    for cmd in [176, 400] {
        assert!(
            acks.iter().any(|a| a["command"] == cmd && a["result"] == 0),
            "{cmd} not accepted: {owner}"
        );
    }
    assert_eq!(owner["armed"], true, "{owner}");
    assert_eq!(owner["guided"], true, "{owner}");
}

const GIMBAL_STEPS: [&str; 7] = [
    "gimbal_list",
    "manager_and_device",
    "take_control",
    "set_once",
    "set_stream",
    "release_control",
    "autopilot",
];

fn mavsdk_gimbal_against(protocol: &str, firmware: &str, port: u16) {
    let r = fly_peer("mavsdk_gimbal.py", protocol, firmware, port, &[]);
    let done = steps(&r);
    for s in GIMBAL_STEPS {
        assert!(done.iter().any(|d| d == s), "{s} not run: {r:#}");
    }
}

#[test]
fn mavsdk_s_gimbal_plugin_finds_takes_points_and_reads_back_the_px4_emulator_s_gimbal() {
    mavsdk_gimbal_against("mavlink-px4", "px4", 14710);
}

#[test]
fn mavsdk_s_gimbal_plugin_finds_takes_points_and_reads_back_the_ardupilot_emulator_s_gimbal() {
    mavsdk_gimbal_against("mavlink", "ardupilot", 14720);
}

#[test]
fn a_foreign_pymavlink_station_cannot_take_release_or_point_a_gimbal_another_holds() {
    let r = fly_peer("pymavlink_gimbal.py", "mavlink-px4", "px4", 14730, &[]);
    let done = steps(&r);
    for s in [
        "foreign_take_denied",
        "foreign_release_denied",
        "foreign_point_denied",
        "the_gimbal_did_not_move",
        "foreign_takes_a_free_gimbal",
    ] {
        assert!(done.iter().any(|d| d == s), "{s} not run: {r:#}");
    }
}

#[test]
fn an_emulator_started_with_no_gimbal_has_none_to_find() {
    let r = fly_peer_on(
        &["--no-gimbal"],
        "pymavlink_gimbal.py",
        "mavlink-px4",
        "px4",
        14740,
        &["none"],
    );
    let done = steps(&r);
    for s in ["no_manager_information", "no_gimbal_heartbeat"] {
        assert!(done.iter().any(|d| d == s), "{s} not run: {r:#}");
    }
}
