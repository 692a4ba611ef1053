//! Recordings: a recorded headless flight replays to the same frames and scores, a
//! recorder killed with SIGKILL at random moments always leaves a recording that
//! replays whole lines and whole frames, and broken recordings say what was skipped.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn skyframe(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn replay_json(dir: &Path) -> (serde_json::Value, String) {
    let out = skyframe(&["replay", dir.to_str().unwrap(), "--headless", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(0), "{}: {err}", dir.display());
    (serde_json::from_slice(&out.stdout).unwrap(), err)
}

fn lines(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_recorded_flight_replays_to_the_same_frames_and_scores() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("recs");
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--json",
        "--record",
        "one",
        "--record-dir",
        rec.to_str().unwrap(),
        "--record-every",
        "0",
        "--photos",
        tmp.path().join("photos").to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let flight: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let dir = rec.join("one");
    assert_eq!(flight["recording"], dir.to_str().unwrap());
    let l = lines(&dir);
    let count = |t: &str| l.iter().filter(|x| x["type"] == t).count();
    let frames_on_disk = std::fs::read_dir(dir.join("frames")).unwrap().count();
    assert!(
        frames_on_disk > 100,
        "every processed frame kept: {frames_on_disk}"
    );
    assert_eq!(count("frame"), frames_on_disk);
    assert_eq!(count("tick") as u64, flight["ticks"].as_u64().unwrap());
    assert!(count("intent") >= 4, "arm, take-off, auto, land");
    assert!(l
        .iter()
        .any(|x| x["type"] == "event" && x["event"]["kind"] == "captured"));
    let (r, err) = replay_json(&dir);
    assert!(err.is_empty(), "no warning for a whole recording: {err}");
    assert_eq!(r["warning"], serde_json::Value::Null);
    assert_eq!(
        r["frames"].as_u64().unwrap() as usize,
        frames_on_disk,
        "the same number of frames"
    );
    assert_eq!(
        r["observations"].as_u64().unwrap() as usize,
        count("observation")
    );
    // The same scorer on the same observations: no difference at all.
    assert_eq!(
        r["rescored"]["compared"].as_u64().unwrap() as usize,
        count("observation")
    );
    assert_eq!(r["rescored"]["max_abs_dE"], 0.0);
    // Vision on the JPEG frames is close to what the flight saw on the raw ones.
    assert!(
        r["recomputed"]["mean_abs_dE"].as_f64().unwrap() < 0.05,
        "{}",
        r["recomputed"]
    );
    assert!(r["best"]["score"]["E"].as_f64().unwrap() > 0.95);
}

/// Runs killed at once: separate processes with folders of their own, so two at a time
/// test the same thing in about half the wall time (each still has a core of its own on
/// a two-core machine, so each flight reaches its capture as soon as it would alone).
const KILLED_AT_ONCE: usize = 2;

#[test]
fn sigkill_at_random_moments_never_leaves_half_a_line_or_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let waits: Vec<u64> = (0..20)
        .map(|_| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            400 + rng % 8000
        })
        .collect();
    let runs: Vec<usize> = (0..waits.len()).collect();
    for batch in runs.chunks(KILLED_AT_ONCE) {
        std::thread::scope(|s| {
            for &i in batch {
                let (tmp, wait_ms) = (tmp.path(), waits[i]);
                s.spawn(move || killed_run(tmp, i, wait_ms));
            }
        });
    }
    // Some runs lived long enough to capture: the checks were about real photos.
    let photo_dirs: Vec<_> = runs
        .iter()
        .map(|i| tmp.path().join(format!("photos{i}")))
        .collect();
    assert!(
        photo_dirs.iter().any(|d| !files(d, ".jpg").is_empty()),
        "no run captured a photo"
    );
    // A crash's temporary files are swept when the store next opens.
    for dir in photo_dirs.iter().filter(|d| !files(d, ".part").is_empty()) {
        let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
            .args(["fly", "--headless", "--auto", "--photos"])
            .arg(dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0));
        assert_eq!(files(dir, ".part"), Vec::<String>::new());
    }
}

/// Run `i`: a recording, capturing flight killed with SIGKILL after `wait_ms`, then its
/// recording replayed and its photos checked.
fn killed_run(tmp: &Path, i: usize, wait_ms: u64) {
    let rec = tmp.join("recs");
    let photos = tmp.join(format!("photos{i}"));
    let name = format!("k{i}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args([
            "fly",
            "--headless",
            "--auto",
            "--record",
            &name,
            "--record-dir",
            rec.to_str().unwrap(),
            "--record-every",
            "0",
            "--photos",
            photos.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(wait_ms));
    let _ = child.kill(); // SIGKILL
    let _ = child.wait();
    let dir = rec.join(&name);
    if !dir.join("recording.json").exists() {
        // Killed before the recording began: nothing to replay, nothing half-made.
        assert!(
            !dir.join("events.jsonl").exists()
                || std::fs::read(dir.join("events.jsonl")).unwrap().is_empty()
        );
        return;
    }
    let (r, _) = replay_json(&dir);
    // Every frame the replay names is a whole JPEG (it decoded, or it would not count).
    let listed = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    let whole: Vec<&str> = listed
        .split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .collect();
    let frame_lines = whole
        .iter()
        .filter(|l| l.contains("\"type\":\"frame\""))
        .count();
    assert_eq!(
        r["frames"].as_u64().unwrap() as usize,
        frame_lines,
        "run {i} after {wait_ms} ms"
    );
    for l in &whole {
        serde_json::from_str::<serde_json::Value>(l)
            .unwrap_or_else(|e| panic!("run {i}: half a line {l:?}: {e}"));
    }
    for f in std::fs::read_dir(dir.join("frames")).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".jpg") {
            let bytes = std::fs::read(dir.join("frames").join(&name)).unwrap();
            assert!(bytes.ends_with(&[0xff, 0xd9]), "run {i}: {name} is cut off");
        }
    }
    photos_are_whole(&photos, i);
}

/// The names in `dir` ending with `suffix`.
fn files(dir: &std::path::Path, suffix: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(suffix))
                .collect()
        })
        .unwrap_or_default()
}

/// Every photo is a whole JPEG, and every sidecar has its photo.
fn photos_are_whole(dir: &std::path::Path, run: usize) {
    for name in files(dir, ".jpg") {
        let bytes = std::fs::read(dir.join(&name)).unwrap();
        assert!(
            bytes.starts_with(&[0xff, 0xd8]) && bytes.ends_with(&[0xff, 0xd9]),
            "run {run}: photo {name} is cut off"
        );
    }
    for name in files(dir, ".json") {
        let photo = name.trim_end_matches(".json").to_string() + ".jpg";
        assert!(
            dir.join(&photo).is_file(),
            "run {run}: {name} without {photo}"
        );
        let text = std::fs::read_to_string(dir.join(&name)).unwrap();
        serde_json::from_str::<serde_json::Value>(&text)
            .unwrap_or_else(|e| panic!("run {run}: sidecar {name} is cut off: {e}"));
    }
}

#[test]
fn a_clean_flight_leaves_no_temporary_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (rec, photos) = (tmp.path().join("recs"), tmp.path().join("photos"));
    let out = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args([
            "fly",
            "--headless",
            "--auto",
            "--record",
            "clean",
            "--record-dir",
        ])
        .arg(&rec)
        .arg("--photos")
        .arg(&photos)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(files(&photos, ".jpg").len(), 1);
    let mut left = Vec::new();
    for dir in [
        photos.clone(),
        rec.join("clean"),
        rec.join("clean").join("frames"),
    ] {
        for name in files(&dir, "") {
            if name.starts_with('.') || name.ends_with(".part") || name.ends_with(".tmp") {
                left.push(dir.join(name));
            }
        }
    }
    assert!(left.is_empty(), "temporary files left: {left:?}");
    assert!(files(&rec.join("clean").join("frames"), ".jpg").len() > 10);
}

fn fixture(name: &str) -> String {
    format!(
        "{}/tests/fixtures/recordings/{name}",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn broken_recordings_replay_what_is_readable_with_one_warning() {
    let cases = [
        ("truncated", "skipped: its last line was cut off (the recording ended mid-write)"),
        (
            "corrupt",
            "skipped: 2 line(s) that are not recording lines; 1 frame(s) whose file is missing",
        ),
        (
            "future-version",
            "it is format version 99, newer than this skyframe reads (1): lines it does not know were skipped",
        ),
        ("no-header", "skipped: its recording.json is missing"),
    ];
    for (name, want) in cases {
        let (r, err) = replay_json(Path::new(&fixture(name)));
        assert_eq!(err.lines().count(), 1, "{name}: one warning: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(r["warning"].as_str().unwrap().contains(want));
        assert_eq!(r["frames"], 1, "{name}: the readable frame is replayed");
    }
    // A kept frame that is not an image is said, by name, on stderr and in the JSON.
    let (r, err) = replay_json(Path::new(&fixture("unreadable-frame")));
    assert_eq!(r["frames"], 1, "the readable frame is replayed");
    assert!(
        err.contains("frame not replayed") && err.contains("000002.jpg"),
        "{err}"
    );
    assert_eq!(r["dropped_frames"].as_array().unwrap().len(), 1, "{r}");
    assert!(r["warning"]
        .as_str()
        .unwrap()
        .contains("1 frame(s) could not be replayed"));
    let out = skyframe(&["replay", &fixture("not-a-recording"), "--headless"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not a skyframe recording"), "{err}");
    let out = skyframe(&["replay", "/no/such/recording", "--headless"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such recording"));
}

#[test]
fn the_sample_recordings_replay_and_each_ends_in_a_capture() {
    for name in ["portrait-single-thirds", "group-search"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("recordings")
            .join(name);
        let (r, err) = replay_json(&dir);
        assert!(err.is_empty(), "{name}: {err}");
        assert!(r["frames"].as_u64().unwrap() >= 20, "{name}");
        assert_eq!(r["rescored"]["max_abs_dE"], 0.0, "{name}");
        assert!(
            lines(&dir)
                .iter()
                .any(|x| x["type"] == "event" && x["event"]["kind"] == "captured"),
            "{name} ends in a capture"
        );
    }
}

#[test]
fn a_recording_is_logged_by_name_and_folder_and_replays_by_that_name() {
    let home = tempfile::tempdir().unwrap();
    let at = |sub: &str| home.path().join(sub);
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_skyframe"))
            .args(args)
            .current_dir(home.path())
            .env("HOME", home.path())
            .env("XDG_CONFIG_HOME", at(".config"))
            .env("XDG_DATA_HOME", at(".local/share"))
            .env("XDG_STATE_HOME", at(".local/state"))
            .output()
            .expect("the binary runs")
    };
    // No --record-dir: the recording goes to the data folder's recordings/.
    let photos = at("photos");
    let out = run(&[
        "fly",
        "--headless",
        "--auto",
        "--json",
        "--record",
        "evening",
        "--photos",
        photos.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let flight: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let folder = at(".local/share/skyframe/recordings");
    let logged: Vec<&str> = flight["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "recording")
        .map(|e| e["detail"].as_str().unwrap())
        .collect();
    assert_eq!(logged.len(), 1, "{logged:?}");
    assert!(
        logged[0].contains("recording evening in")
            && logged[0].contains(&format!("{}/", folder.display())),
        "{logged:?}"
    );
    // `list recordings` lists it by that name, with what it holds.
    let out = run(&["list", "recordings", "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let listed: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(listed.len(), 1, "{listed:?}");
    let r = &listed[0];
    assert_eq!(r["name"], "evening", "{r}");
    assert!(r["link"].as_str().unwrap().contains("portrait"), "{r}");
    assert_eq!(r["photos"], 1, "{r}");
    assert!(
        r["frames"].as_u64().unwrap() > 0 && r["bytes"].as_u64().unwrap() > 0,
        "{r}"
    );
    assert!(r["duration_s"].as_f64().unwrap() > 1.0, "{r}");
    assert!(r["warning"].is_null(), "{r}");
    let table = String::from_utf8_lossy(&run(&["list", "recordings"]).stdout).into_owned();
    assert!(table.lines().next().unwrap().starts_with("name"), "{table}");
    assert!(
        table.contains("evening") && table.contains("1 recording in"),
        "{table}"
    );
    // The name it was logged under finds it, from a folder that has no `evening`.
    let out = run(&["replay", "evening", "--headless", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        r["recording"],
        folder.join("evening").to_str().unwrap(),
        "{r}"
    );
    // A name that is nowhere says where it looked.
    let out = run(&["replay", "morning", "--headless"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("morning: no such recording here or in")
            && err.contains(folder.to_str().unwrap()),
        "{err}"
    );
}
