//! The MAVLink emulators' camera against software nobody here wrote: MAVSDK's Camera
//! plugin finds the camera component, takes photos and receives each capture's
//! information; its Ftp plugin lists the camera's card and downloads each still (by
//! burst reads and by plain reads), and the still decodes here, with OpenCV, at the
//! camera's 4000x2250, the size the camera's listing gave. A vehicle started with
//! `--no-camera` has none for MAVSDK. Each emulator on a loopback port of its own.

mod support;

use serde_json::Value;
use support::process::{run_peer, Emulator};

/// Runs `mavsdk_camera.py PORT MODE DIR PHOTOS` against `protocol`'s emulator started
/// with `extra`; the script's JSON and the folder the stills went to.
fn camera_peer(
    protocol: &str,
    port: u16,
    mode: &str,
    photos: u32,
    extra: &[&str],
) -> (Value, tempfile::TempDir) {
    let emu = Emulator::mavlink_on(protocol, port, extra);
    let gcs = port.to_string();
    let dir = tempfile::tempdir().unwrap();
    let photos = photos.to_string();
    let report = run_peer(
        "mavsdk_camera.py",
        &[&gcs, mode, dir.path().to_str().unwrap(), &photos],
        emu,
        protocol,
    );
    (report, dir)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn photos_against(protocol: &str, port: u16) {
    let photos = 5;
    let (r, _dir) = camera_peer(protocol, port, "camera", photos, &[]);
    let info = &r["information"];
    assert_eq!(
        info["resolution"],
        serde_json::json!([4000, 2250]),
        "{info}"
    );
    // The optics it reports see the simulator's 80 degrees across.
    let f = info["focal_length_mm"].as_f64().unwrap();
    let w = info["sensor_mm"][0].as_f64().unwrap();
    let hfov = 2.0 * (w / 2.0 / f).atan().to_degrees();
    assert!((hfov - 80.0).abs() < 0.05, "{hfov}");
    let captures = r["captures"].as_array().unwrap();
    assert_eq!(captures.len(), photos as usize);
    let listing = r["listing"].as_array().unwrap();
    for (i, c) in captures.iter().enumerate() {
        assert_eq!(c["index"], i, "{c}");
        assert_eq!(c["success"], true, "{c}");
        assert_eq!(c["component"], 100, "{c}");
        let name = format!("IMG_{i:04}.jpg");
        assert_eq!(c["file_url"], format!("mftp://[;comp=100]/DCIM/{name}"));
        // Where the vehicle is (the emulator's home, Zurich), looking down 8 degrees.
        assert!((c["lat"].as_f64().unwrap() - 47.3977).abs() < 1e-3, "{c}");
        assert!((c["pitch_deg"].as_f64().unwrap() + 8.0).abs() < 0.01, "{c}");
        assert!(c["time_utc_us"].as_u64().unwrap() > 1_700_000_000_000_000);
        // The file MAVSDK wrote is the one the camera served, and a 4000x2250 JPEG.
        let d = &r["downloads"][i];
        let served = listing
            .iter()
            .find(|e| e["name"] == name.as_str())
            .unwrap_or_else(|| panic!("{name} not listed: {listing:?}"));
        assert_eq!(d["bytes"], served["bytes"], "{d} {served}");
        let local = d["local"].as_str().unwrap();
        assert_eq!(
            std::fs::metadata(local).unwrap().len(),
            d["bytes"].as_u64().unwrap()
        );
        let img = opencv::imgcodecs::imread_def(local).unwrap();
        use opencv::prelude::*;
        assert_eq!((img.cols(), img.rows()), (4000, 2250), "{local}");
    }
    let timings = |burst: bool| {
        r["downloads"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["burst"] == burst)
            .map(|d| d["trigger_to_disk_s"].as_f64().unwrap())
            .collect::<Vec<_>>()
    };
    // A figure for docs/PERFORMANCE.md, not a test of speed.
    eprintln!(
        "{protocol}: trigger to still on disk, burst reads, median of {}: {:.3} s; plain reads: {:?}; capture information after {:?} s",
        timings(true).len(),
        median(timings(true)),
        timings(false),
        captures.iter().map(|c| c["capture_info_s"].as_f64().unwrap()).collect::<Vec<_>>(),
    );
}

#[test]
fn mavsdk_takes_photos_with_the_px4_emulator_s_camera_and_downloads_them() {
    photos_against("mavlink-px4", 14660);
}

#[test]
fn mavsdk_takes_photos_with_the_ardupilot_emulator_s_camera_and_downloads_them() {
    photos_against("mavlink", 14670);
}

#[test]
fn a_vehicle_started_with_no_camera_has_none_for_mavsdk() {
    let (r, _dir) = camera_peer("mavlink-px4", 14680, "none", 0, &["--no-camera"]);
    let steps: Vec<&str> = r["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["step"].as_str().unwrap())
        .collect();
    for want in ["autopilot", "no_camera_found", "take_photo_refused"] {
        assert!(steps.contains(&want), "{want} not done: {steps:?}");
    }
}
