//! `skyframe fly --headless --auto`, run as a user runs it: JSON, exit codes, photos.

mod support;

use serde_json::Value;
use std::process::Command;

fn skyframe(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .output()
        .unwrap()
}

/// `skyframe ARGS` with its state folder (and so its log) in `state`.
fn skyframe_logging_to(state: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .env("XDG_STATE_HOME", state)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_headless_flight_captures_and_keeps_the_photo_with_its_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let photos = dir.path().join("photos");
    let trace = dir.path().join("trace.jsonl");
    let out = skyframe_logging_to(
        &dir.path().join("state"),
        &[
            "fly",
            "--headless",
            "--auto",
            "--json",
            "--scene",
            "portrait",
            "--photos",
            photos.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
            "--max-time",
            "30",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "scene",
        "style",
        "strategy",
        "seed",
        "phase",
        "captured",
        "time_to_capture_s",
        "ticks",
        "path_m",
        "final",
        "best",
        "photo",
        "start",
        "end",
        "events",
    ] {
        assert!(v.get(key).is_some(), "no {key} in {v}");
    }
    assert_eq!(v["scene"], "portrait");
    assert_eq!(v["strategy"], "servo");
    assert_eq!(v["phase"], "converged");
    assert_eq!(v["captured"], true);
    assert!(v["time_to_capture_s"].as_f64().unwrap() <= 15.0);
    let photo = std::path::PathBuf::from(v["photo"].as_str().unwrap());
    assert!(photo.starts_with(&photos) && photo.exists());
    let jpeg = std::fs::read(&photo).unwrap();
    assert_eq!(&jpeg[..2], &[0xFF, 0xD8], "a JPEG");
    let img = opencv::imgcodecs::imread_def(photo.to_str().unwrap()).unwrap();
    use opencv::prelude::*;
    assert_eq!((img.cols(), img.rows()), (1280, 720), "full resolution");
    let side: Value =
        serde_json::from_slice(&std::fs::read(photo.with_extension("json")).unwrap()).unwrap();
    // A headless flight keeps its log too.
    let log = std::fs::read_to_string(dir.path().join("state/skyframe/skyframe.log")).unwrap();
    for line in [
        "intent=TakeOff",
        "intent=StartAuto",
        "kind=Captured",
        "mode=Auto",
    ] {
        assert!(log.contains(line), "no {line:?} in the log:\n{log}");
    }
    // Every line says which process wrote it: several share the file.
    assert!(
        log.lines()
            .all(|l| l.starts_with("pid ") && l.contains(" fly: ")),
        "{log}"
    );
    // The photo says what it is to any photo tool.
    let e = support::exif::read(&photo);
    use exif::Tag;
    let t = |tag| support::exif::text(&e, tag).unwrap_or_default();
    assert_eq!(t(Tag::Make), "skyframe");
    assert_eq!(t(Tag::Model), "sim:portrait");
    assert_eq!(
        t(Tag::Software),
        format!("skyframe {}", env!("CARGO_PKG_VERSION"))
    );
    let desc = t(Tag::ImageDescription);
    assert!(
        desc.contains("single-thirds") && desc.contains("servo") && desc.contains("E 0."),
        "{desc}"
    );
    let taken = t(Tag::DateTimeOriginal);
    assert_eq!(taken.len(), 19, "{taken}");
    assert_eq!(&taken[4..5], ":", "{taken}");
    assert_eq!(t(Tag::OffsetTimeOriginal), "+00:00");
    assert!(
        e.get_field(Tag::GPSLatitude, exif::In::PRIMARY).is_none(),
        "the simulator has no position fix"
    );
    // Flight time counts from take-off; the link's own clock is beside it.
    let flight = side["flight_time_s"].as_f64().unwrap();
    let link = side["link_time_s"].as_f64().unwrap();
    let to_capture = v["time_to_capture_s"].as_f64().unwrap();
    assert!(flight > 0.0 && flight <= link, "{flight} {link}");
    assert!(
        (flight - to_capture).abs() < 3.0,
        "flight time {flight} s for a capture {to_capture} s after take-off"
    );
    assert_eq!(
        side["score"]["E"], v["final"]["E"],
        "the sidecar holds the score reported"
    );
    assert_eq!(side["style"], "single-thirds");
    assert_eq!(side["strategy"], "servo");
    // The detector `auto` chose (the model is installed: scripts/setup), in the sidecar
    // and, with why, in the event log.
    assert_eq!(side["detector"], "yunet");
    let chose = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "detector")
        .expect("the detector in the event log");
    let said = chose["detail"].as_str().unwrap();
    assert!(
        said.contains("auto: yunet") && said.contains("face_detection_yunet_2023mar.onnx"),
        "{said}"
    );
    assert!(
        side["frame"].as_u64().unwrap() > 0
            && side["telemetry"].is_object()
            && side["pose"].is_array()
    );
    let left: Vec<_> = std::fs::read_dir(&photos)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        left.len(),
        2,
        "a photo and its sidecar, no temporary file: {left:?}"
    );
    let kinds: Vec<&str> = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"captured") && kinds.contains(&"landed"),
        "{kinds:?}"
    );
    let lines = std::fs::read_to_string(&trace).unwrap();
    assert!(lines.lines().count() as u64 == v["ticks"].as_u64().unwrap());
}

#[test]
fn an_unwritable_photo_folder_is_refused_before_take_off() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-folder");
    std::fs::write(&file, b"x").unwrap();
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--photos",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot write photos to") && err.contains("--photos DIR"),
        "{err}"
    );
}

#[test]
fn a_search_that_cannot_finish_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("empty.toml");
    std::fs::write(&scene, "name = \"empty\"\n[start]\nx = 0.0\ny = 0.0\nz = 1.5\nyaw_deg = 0.0\n[volume]\nmin = [-3.0, -3.0, 0.5]\nmax = [3.0, 3.0, 3.0]\n").unwrap();
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--json",
        "--scene",
        scene.to_str().unwrap(),
        "--photos",
        dir.path().to_str().unwrap(),
        "--max-time",
        "5",
    ]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["captured"], false);
    assert_eq!(v["phase"], "scanning");
}

#[test]
fn bad_fly_arguments_exit_2() {
    for (args, want) in [
        (vec!["fly", "--headless"], "--auto"),
        (
            vec!["fly", "--headless", "--auto", "--start", "1,2"],
            "four",
        ),
        (
            vec!["fly", "--headless", "--auto", "--start", "50,0,1,0"],
            "outside the scene's flight volume",
        ),
        (
            vec!["fly", "--headless", "--auto", "--strategy", "random"],
            "invalid value 'random'",
        ),
        (
            vec!["fly", "--headless", "--auto", "--max-time", "0"],
            "out of range",
        ),
        (
            vec!["fly", "--headless", "--auto", "--inject", "smoke@3"],
            "\"smoke\" is not a fault: write NAME@SECONDS[+DURATION]",
        ),
        (
            vec![
                "fly",
                "--headless",
                "--auto",
                "--inject",
                "vision-stall@soon",
            ],
            "the time \"soon\"",
        ),
        (
            vec![
                "fly",
                "--headless",
                "--auto",
                "--link",
                "tello",
                "--inject",
                "link-silence@3",
            ],
            "happens on the drone's side: give it to `skyframe emulate --inject`",
        ),
        (
            // Only the simulator loads a scene: a drone's flight never reads one.
            vec![
                "fly",
                "--headless",
                "--auto",
                "--link",
                "tello",
                "--scene",
                "no-such-scene",
            ],
            "--scene is for the simulator; a drone on --link tello flies from where it is",
        ),
        (
            vec![
                "fly",
                "--headless",
                "--auto",
                "--link",
                "ardrone",
                "--start",
                "0,0,1,0",
            ],
            "--start is for the simulator",
        ),
        (
            vec![
                "emulate",
                "--protocol",
                "tello",
                "--inject",
                "vision-panic@2",
            ],
            "happens in the ground station; give it to `skyframe fly --inject`",
        ),
    ] {
        let out = skyframe(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(want),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn an_unwritable_state_folder_is_a_warning_not_a_grounding() {
    let dir = tempfile::tempdir().unwrap();
    // A file where the state folder should be: the log cannot be created.
    let state = dir.path().join("state");
    std::fs::write(&state, "not a folder").unwrap();
    let out = skyframe_logging_to(
        &state,
        &[
            "score",
            "--layout",
            &format!(
                "{}/tests/fixtures/layouts/example-1.json",
                env!("CARGO_MANIFEST_DIR")
            ),
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("skyframe.log") && err.contains("going on without a log"),
        "{err}"
    );
}

#[test]
fn auto_takes_the_cascade_and_says_so_where_the_model_is_not_installed() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .env("XDG_DATA_HOME", dir.path().join("data"))
        .env("XDG_STATE_HOME", dir.path().join("state"))
        .args([
            "fly",
            "--headless",
            "--auto",
            "--json",
            "--max-time",
            "20",
            "--photos",
            dir.path().join("photos").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let v = support::cli::json_of(&out);
    let chose = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "detector")
        .expect("the choice in the event log");
    let said = chose["detail"].as_str().unwrap();
    let missing = dir
        .path()
        .join("data/skyframe/models/face_detection_yunet_2023mar.onnx");
    assert!(
        said.contains("auto: haar")
            && said.contains(missing.to_str().unwrap())
            && said.contains("scripts/setup"),
        "{said}"
    );
    assert_eq!(v["captured"], true, "{v}");
    let photo = std::path::PathBuf::from(v["photo"].as_str().unwrap());
    let side: Value =
        serde_json::from_slice(&std::fs::read(photo.with_extension("json")).unwrap()).unwrap();
    assert_eq!(side["detector"], "haar");

    // Asked for by name, a missing model is an error naming the file and the fix.
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--detector",
        "yunet",
        "--model",
        "/nonexistent/yunet.onnx",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/yunet.onnx") && err.contains("scripts/setup"),
        "{err}"
    );
}

#[test]
fn a_profile_names_the_detector_and_a_bad_one_is_refused_by_key() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("haar.toml");
    std::fs::write(&good, "base = \"sim\"\n[vision]\ndetector = \"haar\"\n").unwrap();
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--json",
        "--max-time",
        "20",
        "--profile",
        good.to_str().unwrap(),
        "--photos",
        dir.path().join("photos").to_str().unwrap(),
    ]);
    let v = support::cli::json_of(&out);
    let photo = std::path::PathBuf::from(v["photo"].as_str().unwrap());
    let side: Value =
        serde_json::from_slice(&std::fs::read(photo.with_extension("json")).unwrap()).unwrap();
    assert_eq!(side["detector"], "haar", "the profile's detector");
    assert!(
        !v["events"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["kind"] == "detector"),
        "nothing to say when no auto choice was made: {v}"
    );

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "base = \"sim\"\n[vision]\ndetector = \"dnn\"\n").unwrap();
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--profile",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml")
            && err.contains("vision.detector")
            && err.contains("auto, yunet, haar, truth"),
        "{err}"
    );
}

#[test]
fn people_9_m_away_are_found_with_the_cascade_and_captured() {
    // The drone takes off 9 m from two people: their faces are 17 px, under the frontal
    // cascade's smallest window. The far pass finds them by their upper bodies.
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "{}/tests/fixtures/scenes/far-friends.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--scene",
        &scene,
        "--style",
        "group",
        "--detector",
        "haar",
        "--max-time",
        "45",
        "--seed",
        "1",
        "--json",
        "--photos",
        dir.path().to_str().unwrap(),
    ]);
    let r = support::cli::json_of(&out);
    assert_eq!(r["captured"], true, "{r}");
    let found = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["kind"] == "subject_found")
        .expect("found from 9 m");
    assert!(found["t"].as_f64().unwrap() < 5.0, "{found}");
    let start = r["start"].as_array().unwrap();
    assert!(
        start[1].as_f64().unwrap() < -8.5,
        "it took off 9 m away: {r}"
    );
}
