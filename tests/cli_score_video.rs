//! `skyframe score VIDEO`, as a user runs it: every frame scored with tracking, the best
//! kept as photos with sidecars, and bad files refused by name.

mod support;

use serde_json::Value;
use std::path::Path;
use std::sync::{Mutex, MutexGuard};
use support::cli::{json_of, skyframe};

/// One clip at a time: Haar's full passes run on a thread that gets the time the frames
/// leave, so how soon the timed bench finds the portraits depends on what else runs.
/// The tests here each run a whole clip through vision; run side by side, they starve
/// the timed one (it then found nobody at 1280x720 in the 4 s clip).
static ONE_CLIP: Mutex<()> = Mutex::new(());

fn one_clip() -> MutexGuard<'static, ()> {
    ONE_CLIP.lock().unwrap_or_else(|e| e.into_inner())
}

fn clip(name: &str) -> String {
    format!("{}/tests/fixtures/video/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn jpegs(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "jpg")
        })
        .count()
}

#[test]
fn the_best_frames_of_a_clip_are_kept_a_second_apart_with_sidecars() {
    let _one = one_clip();
    let dir = tempfile::tempdir().unwrap();
    let shown = dir.path().display().to_string();
    let video = clip("pan_two_portraits.avi");
    let out = skyframe(&["score", &video, "--json", "--best", "2", "--photos", &shown]);
    let r = json_of(&out);
    assert_eq!(r["video"], video.as_str());
    assert_eq!(r["frames"], 40, "every frame is scored");
    assert_eq!(r["fps"], 10.0);
    assert_eq!(
        (r["width"].as_u64(), r["height"].as_u64()),
        (Some(640), Some(360))
    );
    assert_eq!(r["style"], "single-thirds");
    let best = r["best"].as_array().unwrap();
    assert_eq!(best.len(), 2, "{r}");
    let e = |b: &Value| b["score"]["E"].as_f64().unwrap();
    assert!(
        e(&best[0]) >= e(&best[1]) && e(&best[1]) > 0.0,
        "best first: {r}"
    );
    let frames: Vec<i64> = best.iter().map(|b| b["frame"].as_i64().unwrap()).collect();
    assert!(
        (frames[0] - frames[1]).abs() >= 10,
        "a second apart: {frames:?}"
    );
    for b in best {
        assert!((b["t"].as_f64().unwrap() - b["frame"].as_f64().unwrap() / 10.0).abs() < 1e-9);
        assert!(
            !b["score"]["subjects"].as_array().unwrap().is_empty(),
            "{b}"
        );
        let photo = Path::new(b["photo"].as_str().unwrap());
        assert!(photo.starts_with(dir.path()) && photo.is_file(), "{b}");
        let side: Value =
            serde_json::from_slice(&std::fs::read(photo.with_extension("json")).unwrap()).unwrap();
        assert_eq!(side["frame"], b["frame"]);
        assert_eq!(side["score"]["E"], b["score"]["E"]);
        assert_eq!(side["video"], video.as_str());
        let img = opencv::imgcodecs::imread_def(photo.to_str().unwrap()).unwrap();
        use opencv::prelude::*;
        assert_eq!((img.cols(), img.rows()), (640, 360));
    }
    assert_eq!(jpegs(dir.path()), 2);

    // The text form names the frames and the photos.
    let dir2 = tempfile::tempdir().unwrap();
    let out = skyframe(&["score", &video, "--photos", dir2.path().to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("40 frames at 10.00 fps") && text.contains("best 3: frame"),
        "{text}"
    );
    assert_eq!(jpegs(dir2.path()), 3, "three by default");
}

#[test]
fn real_footage_with_faces_too_small_keeps_no_frame() {
    let _one = one_clip();
    let dir = tempfile::tempdir().unwrap();
    let out = skyframe(&[
        "score",
        &clip("vtest_2s.avi"),
        "--json",
        "--photos",
        dir.path().to_str().unwrap(),
    ]);
    let r = json_of(&out);
    assert_eq!(r["frames"], 20);
    assert_eq!(
        (r["width"].as_u64(), r["height"].as_u64()),
        (Some(768), Some(576))
    );
    assert!(r["best"].as_array().unwrap().is_empty(), "{r}");
    assert_eq!(jpegs(dir.path()), 0);
}

#[test]
fn a_video_that_cannot_be_read_is_refused_by_name() {
    let _one = one_clip();
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("flight.mp4");
    std::fs::write(&bad, b"this is not a video at all").unwrap();
    let shown = bad.to_str().unwrap();
    let photos = dir.path().join("photos");
    let out = skyframe(&["score", shown, "--photos", photos.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(shown) && err.contains("MP4"), "{err}");

    let missing = dir.path().join("gone.mov");
    let out = skyframe(&[
        "score",
        missing.to_str().unwrap(),
        "--photos",
        photos.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("gone.mov") && err.contains("no such video"),
        "{err}"
    );

    let out = skyframe(&["score", &clip("vtest_2s.avi"), "--best", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--best 0"));

    let out = skyframe(&["score", &clip("vtest_2s.avi"), "--annotate", "/tmp/x.png"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a video"));
}

#[test]
fn bench_vision_times_the_pipeline_on_a_video() {
    let _one = one_clip();
    let out = skyframe(&[
        "bench",
        "vision",
        "--video",
        &clip("pan_two_portraits.avi"),
        "--json",
    ]);
    let both = json_of(&out);
    let both = both["detectors"].as_array().unwrap();
    assert_eq!(both.len(), 2, "yunet and haar side by side");
    for r in both {
        assert_eq!(r["frames"], 40);
        assert!(r["labels"].is_null(), "no labels asked for");
        // YuNet runs in line: it sees the portraits on (nearly) every frame. Haar's full
        // passes run on a thread that has the time the frames leave, so how soon it
        // first finds them depends on the machine's load: alone it has them on 14 to 23
        // frames at the clip's own size, and on a machine at load 6 the 4 s clip can end
        // before one pass is back (0 frames, at either size). What it finds in line is
        // `vision::the_cascade_finds_the_two_portraits_of_a_panning_clip_and_keeps_them`.
        let least = match r["detector"].as_str().unwrap() {
            "yunet" => [Some(30), Some(30)],
            _ => [None, None],
        };
        for (run, least) in [&r["native"], &r["hd"]].into_iter().zip(least) {
            assert!(run["fps"].as_f64().unwrap() > 0.0);
            assert!(
                run["latency_ms"]["p99"].as_f64().unwrap()
                    >= run["latency_ms"]["median"].as_f64().unwrap()
            );
            // Never more people than the two portraits.
            assert!(run["mean_subjects"].as_f64().unwrap() <= 2.0, "{r}");
            if let Some(least) = least {
                assert!(
                    run["frames_with_subjects"].as_u64().unwrap() >= least,
                    "{r}"
                );
            }
        }
        assert_eq!(
            (r["native"]["width"].as_u64(), r["hd"]["width"].as_u64()),
            (Some(640), Some(1280))
        );
    }
}

#[test]
fn bench_vision_measures_precision_and_recall_on_a_labelled_clip() {
    let _one = one_clip();
    let labels = clip("Megamind.labels.toml");
    let out = skyframe(&[
        "bench",
        "vision",
        "--video",
        &clip("Megamind.avi"),
        "--labels",
        &labels,
        "--detector",
        "yunet",
        "--json",
    ]);
    let r = json_of(&out);
    let r = &r["detectors"][0];
    assert_eq!(r["detector"], "yunet");
    let l = &r["labels"];
    assert_eq!(l["frames"], 27, "{l}");
    assert_eq!(l["labelled"], 35, "{l}");
    // The target: recall at least 0.9 on the labelled frames.
    assert!(l["recall"].as_f64().unwrap() >= 0.9, "{l}");
    assert!(l["precision"].as_f64().unwrap() >= 0.9, "{l}");

    // A label past the clip's end, or a bad box, names the file and the fix.
    let dir = tempfile::tempdir().unwrap();
    for (text, says) in [
        ("[[frame]]\nindex = 900\n", "frame 900 is labelled"),
        (
            "[[frame]]\nindex = 0\nfaces = [[1, 2, -3, 4]]\n",
            "positive width",
        ),
        ("[[frame]]\nindex = 0\nface = []\n", "unknown field"),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, text).unwrap();
        let out = skyframe(&[
            "bench",
            "vision",
            "--video",
            &clip("vtest_2s.avi"),
            "--labels",
            bad.to_str().unwrap(),
            "--detector",
            "haar",
        ]);
        assert_eq!(out.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("bad.toml") && err.contains(says), "{err}");
    }
}

#[test]
fn a_progress_bar_goes_to_a_terminal_and_not_to_a_pipe() {
    let _one = one_clip();
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let video = clip("pan_two_portraits.avi");
    let mut station = support::pty::Station::start(
        &["score", &video, "--photos", photos.to_str().unwrap()],
        home.path(),
        100,
        30,
    );
    assert_eq!(station.wait_exit(60), Some(0));
    std::thread::sleep(std::time::Duration::from_millis(200));
    let raw = String::from_utf8_lossy(&station.raw.lock().unwrap()).into_owned();
    assert!(
        raw.contains("scoring [") && raw.contains("100% 40/40 frames"),
        "{raw}"
    );

    let out = skyframe(&["score", &video, "--photos", photos.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("scoring ["));
}
