//! The station's capture with the vehicle's own camera, over real sockets on loopback:
//! `skyframe fly --headless` against `skyframe emulate` (PX4 and ArduPilot), which
//! converges, keeps the frame photo and downloads the camera's 4000x2250 still over
//! MAVLink FTP beside it, with the same name stem, and records it in the sidecar; with
//! `--no-camera` only the frame, and not a word of a still. A camera that never answers
//! (its messages dropped on the way by a relay here) fails its still with the reason in
//! the event log, and the landing is not held up. And a camera built on MAVSDK's
//! CameraServer and FtpServer (tests/peers/mavsdk_camera_server.py) beside the emulator
//! as autopilot: the station triggers it, gets the capture back, and keeps the still.
//! One flight at a time (the station's video port is fixed).

mod support;

use serde_json::Value;
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use support::process::Emulator;

static FLIGHTS: Mutex<()> = Mutex::new(());

fn one_flight() -> std::sync::MutexGuard<'static, ()> {
    FLIGHTS.lock().unwrap_or_else(|e| e.into_inner())
}

/// The emulator of `protocol` sending MAVLink to `gcs_port` and video to the station's
/// 5600, with `extra` flags.
fn emulator(protocol: &str, gcs_port: u16, extra: &[&str]) -> Emulator {
    let gcs = gcs_port.to_string();
    let mut args = vec![
        "--protocol",
        protocol,
        "--scene",
        "portrait",
        "--gcs-port",
        &gcs,
        "--video-port",
        "5600",
    ];
    args.extend_from_slice(extra);
    Emulator::start_with(&args)
}

/// A headless mission listening on `port`; its JSON and its photo folder.
fn station(port: u16) -> (Value, tempfile::TempDir) {
    let photos = tempfile::tempdir().unwrap();
    let addr = format!("udpin:127.0.0.1:{port}");
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--link", "mavlink"])
        .args(["--addr", &addr, "--max-time", "40", "--photos"])
        .arg(photos.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    (serde_json::from_str(&stdout).unwrap(), photos)
}

fn events(r: &Value) -> Vec<(f64, String, String)> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["t"].as_f64().unwrap(),
                e["kind"].as_str().unwrap().to_string(),
                e["detail"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn sidecar(photo: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(photo.with_extension("json")).unwrap()).unwrap()
}

/// The still beside `photo`, checked: the same stem, the sidecar's still fields, and a
/// JPEG of `size` that OpenCV decodes. The sidecar's still object.
fn check_still(photo: &Path, size: (i32, i32)) -> Value {
    let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
    let still = photo.with_file_name(format!("{stem}.still.jpg"));
    assert!(still.is_file(), "{} missing", still.display());
    let side = sidecar(photo);
    let s = side["still"].clone();
    assert_eq!(s["file"], format!("{stem}.still.jpg"), "{s}");
    let bytes = std::fs::metadata(&still).unwrap().len();
    assert_eq!(s["bytes"].as_u64(), Some(bytes), "{s}");
    assert_eq!(
        (s["width"].as_i64(), s["height"].as_i64()),
        (Some(size.0 as i64), Some(size.1 as i64))
    );
    assert!(s["image_index"].as_i64().is_some(), "{s}");
    assert!(
        s["time_utc_us"].as_u64().unwrap() > 1_700_000_000_000_000,
        "{s}"
    );
    assert!(
        s["file_url"].as_str().unwrap().starts_with("mftp://"),
        "{s}"
    );
    assert_eq!(
        s["frame_E"], side["score"]["E"],
        "the frame's own E beside it"
    );
    let img = opencv::imgcodecs::imread_def(still.to_str().unwrap()).unwrap();
    use opencv::prelude::*;
    assert_eq!((img.cols(), img.rows()), size);
    s
}

fn the_photo(r: &Value) -> PathBuf {
    PathBuf::from(r["photo"].as_str().expect("a photo"))
}

#[test]
fn the_station_keeps_the_frame_and_the_camera_s_still_with_px4_and_ardupilot() {
    let _f = one_flight();
    for (protocol, port) in [("mavlink-px4", 14751), ("mavlink", 14752)] {
        let emu = emulator(protocol, port, &[]);
        let (r, dir) = station(port);
        assert_eq!(r["captured"], true, "{protocol}");
        let photo = the_photo(&r);
        let s = check_still(&photo, (4000, 2250));
        // Scored by the same vision as the frames: a subject in it, E near the frame's.
        let e = s["score"]["E"].as_f64().expect("the still's own score");
        let frame_e = s["frame_E"].as_f64().unwrap();
        assert!(
            (e - frame_e).abs() < 0.05,
            "{protocol}: still {e} frame {frame_e}"
        );
        assert!(
            !s["score"]["subjects"].as_array().unwrap().is_empty(),
            "{s}"
        );
        let ev = events(&r);
        let still_event = ev
            .iter()
            .find(|e| e.1 == "still")
            .expect("the still's event");
        assert!(still_event.2.contains(".still.jpg"), "{still_event:?}");
        assert!(!ev.iter().any(|e| e.1 == "error"), "{protocol}: {ev:?}");
        // The frame photo, its sidecar and the still; nothing else.
        let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
        assert_eq!(
            files(dir.path()),
            [
                format!("{stem}.jpg"),
                format!("{stem}.json"),
                format!("{stem}.still.jpg")
            ]
        );
        assert_eq!(emu.stop(), Some(0));
    }
}

#[test]
fn without_a_camera_only_the_frame_is_kept_and_no_still_is_spoken_of() {
    let _f = one_flight();
    let port = 14753;
    let emu = emulator("mavlink-px4", port, &["--no-camera"]);
    let (r, dir) = station(port);
    let photo = the_photo(&r);
    let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
    assert_eq!(
        files(dir.path()),
        [format!("{stem}.jpg"), format!("{stem}.json")]
    );
    assert!(sidecar(&photo).get("still").is_none());
    let ev = events(&r);
    assert!(
        !ev.iter().any(|e| e.1 == "still" || e.2.contains("still")),
        "{ev:?}"
    );
    assert!(!ev.iter().any(|e| e.1 == "error"), "{ev:?}");
    assert_eq!(emu.stop(), Some(0));
}

/// The component of each MAVLink frame in `bytes` with its message id, and where each
/// frame starts and ends.
fn frames(bytes: &[u8]) -> Vec<(u8, u32, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut at = 0;
    while at + 8 <= bytes.len() {
        let len = bytes[at + 1] as usize;
        let (comp, id, total) = match bytes[at] {
            0xFD => {
                let signed = bytes[at + 2] & 1 != 0;
                let id = u32::from_le_bytes([bytes[at + 7], bytes[at + 8], bytes[at + 9], 0]);
                (bytes[at + 6], id, 12 + len + if signed { 13 } else { 0 })
            }
            0xFE => (bytes[at + 4], bytes[at + 5] as u32, 8 + len),
            _ => break,
        };
        let end = (at + total).min(bytes.len());
        out.push((comp, id, at..end));
        at = end;
    }
    out
}

/// A relay between the emulator (which sends to `vehicle_side`) and the station on
/// `station_port`, dropping every camera frame (component 100) but its heartbeats: a
/// camera that is there and never answers. Runs until `stop`.
fn silent_camera_relay(vehicle_side: u16, station_port: u16, stop: Arc<AtomicBool>) {
    let up = UdpSocket::bind(("127.0.0.1", vehicle_side)).unwrap();
    let down = UdpSocket::bind("127.0.0.1:0").unwrap();
    let station: SocketAddr = ([127, 0, 0, 1], station_port).into();
    for s in [&up, &down] {
        s.set_read_timeout(Some(Duration::from_millis(5))).unwrap();
    }
    std::thread::spawn(move || {
        let mut vehicle: Option<SocketAddr> = None;
        let mut buf = [0u8; 65536];
        while !stop.load(Ordering::Relaxed) {
            if let Ok((n, from)) = up.recv_from(&mut buf) {
                vehicle = Some(from);
                let kept: Vec<u8> = frames(&buf[..n])
                    .into_iter()
                    .filter(|(comp, id, _)| *comp != 100 || *id == 0)
                    .flat_map(|(_, _, r)| buf[r].to_vec())
                    .collect();
                if !kept.is_empty() {
                    let _ = down.send_to(&kept, station);
                }
            }
            if let (Ok((n, _)), Some(v)) = (down.recv_from(&mut buf), vehicle) {
                let _ = up.send_to(&buf[..n], v);
            }
        }
    });
}

#[test]
fn a_camera_that_never_answers_fails_its_still_with_the_reason_and_holds_nothing_up() {
    let _f = one_flight();
    let (relay, port) = (14760, 14761);
    let stop = Arc::new(AtomicBool::new(false));
    silent_camera_relay(relay, port, stop.clone());
    let emu = emulator("mavlink-px4", relay, &[]);
    let (r, dir) = station(port);
    stop.store(true, Ordering::Relaxed);
    let photo = the_photo(&r);
    let ev = events(&r);
    let at = |kind: &str| {
        ev.iter()
            .find(|e| e.1 == kind)
            .unwrap_or_else(|| panic!("no {kind} in {ev:?}"))
            .0
    };
    // The landing began with the capture, as without a camera, and the flight ended.
    assert!(at("landing") - at("converged") < 1.0, "{ev:?}");
    assert!(at("landed") > at("landing"));
    let failed = ev
        .iter()
        .find(|e| e.1 == "error" && e.2.contains("camera still"))
        .unwrap_or_else(|| panic!("no still failure in {ev:?}"));
    assert!(
        failed
            .2
            .contains("no COMMAND_ACK from the camera after 3 tries")
            && failed.2.contains("the frame photo is kept"),
        "{failed:?}"
    );
    let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
    assert_eq!(
        files(dir.path()),
        [format!("{stem}.jpg"), format!("{stem}.json")]
    );
    assert_eq!(emu.stop(), Some(0));
}

#[test]
fn the_station_triggers_a_mavsdk_camera_server_and_downloads_its_still_from_mavsdk_s_ftp_server() {
    let _f = one_flight();
    let (station_port, vehicle_port) = (14770, 14771);
    let served = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/photos/biden.jpg");
    let peer = std::process::Command::new(support::process::venv_python())
        .current_dir(support::process::peer(""))
        .arg(support::process::peer("mavsdk_camera_server.py"))
        .args([&station_port.to_string(), &vehicle_port.to_string()])
        .arg(&served)
        .arg("60")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let emu = emulator("mavlink-px4", vehicle_port, &["--no-camera"]);
    let (r, _dir) = station(station_port);
    let out = peer.wait_with_output().unwrap();
    let report: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "the MAVSDK camera printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(
        report["steps"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["ok"] == true),
        "{report:#}"
    );
    // MAVSDK's CameraServer took one photo, at the station's command.
    let photos = report["photos"].as_array().unwrap();
    assert_eq!(photos.len(), 1, "{report:#}");
    let photo = the_photo(&r);
    let (w, h) = {
        use opencv::prelude::*;
        let m = opencv::imgcodecs::imread_def(served.to_str().unwrap()).unwrap();
        (m.cols(), m.rows())
    };
    let s = check_still(&photo, (w, h));
    // The file MAVSDK's FtpServer served, byte for byte, under the index its capture gave.
    let stem = photo.file_stem().unwrap().to_string_lossy().into_owned();
    let still = photo.with_file_name(format!("{stem}.still.jpg"));
    assert_eq!(
        std::fs::read(&still).unwrap(),
        std::fs::read(&served).unwrap()
    );
    assert_eq!(s["image_index"], photos[0]["index"], "{s}");
    assert_eq!(s["file_url"], "mftp://[;comp=100]/still.jpg");
    // Its own score: the face in it, scored by the station's vision.
    assert!(s["score"]["E"].as_f64().is_some(), "{s}");
    let ev = events(&r);
    assert!(ev.iter().any(|e| e.1 == "still"), "{ev:?}");
    assert!(!ev.iter().any(|e| e.1 == "error"), "{ev:?}");
    assert_eq!(emu.stop(), Some(0));
}
