//! Face detection on real, hand-labelled photos (tests/fixtures/photos, PROVENANCE.md),
//! as a user measures it with `skyframe bench vision --photos` and scores with
//! `skyframe score`.

mod support;

use serde_json::Value;
use support::cli::skyframe;

fn photos() -> String {
    format!("{}/tests/fixtures/photos", env!("CARGO_MANIFEST_DIR"))
}

/// `bench vision --photos` with `extra`: each detector's report, by name.
fn bench(extra: &[&str]) -> Vec<Value> {
    let dir = photos();
    let mut args = vec!["bench", "vision", "--photos", dir.as_str(), "--json"];
    args.extend_from_slice(extra);
    let out = skyframe(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    v["detectors"]
        .as_array()
        .expect("a report per detector")
        .clone()
}

fn of<'a>(reports: &'a [Value], detector: &str) -> &'a Value {
    reports
        .iter()
        .find(|r| r["detector"] == detector)
        .unwrap_or_else(|| panic!("no {detector} report: {reports:?}"))
}

#[test]
fn the_labelled_photos_meet_the_precision_and_recall_targets() {
    // Both detectors side by side, the learned one (auto's choice) first.
    let both = bench(&[]);
    assert_eq!(both.len(), 2, "{both:?}");
    assert_eq!(both[0]["detector"], "yunet");
    for r in &both {
        assert_eq!(r["photos"], 20);
        // Faces from 20 px up count: small_faces.jpg holds twelve of 20 to 40 px.
        assert_eq!(r["labelled"], 23, "{r}");
    }
    let figures = |r: &Value| {
        (
            r["precision"].as_f64().unwrap(),
            r["recall"].as_f64().unwrap(),
        )
    };
    let (p, rec) = figures(of(&both, "yunet"));
    assert!(
        p >= 0.95 && rec >= 0.95,
        "yunet: precision {p}, recall {rec}"
    );
    // The cascade keeps its precision; faces under its 36 px floor are beyond it.
    let haar = of(&both, "haar");
    let (p, rec) = figures(haar);
    assert!(p >= 0.95, "haar: precision {p}: {haar}");
    assert!(rec >= 0.65, "haar: recall {rec}: {haar}");
    let small = haar["each"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["file"] == "small_faces.jpg")
        .unwrap();
    assert!(small["found"].as_u64().unwrap() < 12, "{small}");
}

#[test]
fn without_the_eye_check_the_cascade_alone_finds_false_faces() {
    // The paper's detector alone: the same faces, and many things that are not faces.
    let r = bench(&["--detector", "haar", "--no-eye-check", "--no-profiles"]);
    assert_eq!(r.len(), 1, "--detector names one");
    let r = &r[0];
    assert!(r["false_faces"].as_u64().unwrap() >= 5, "{r}");
    assert!(r["precision"].as_f64().unwrap() < 0.8, "{r}");
    // Without the profile cascade the cameraman, side-on, is missed.
    let each = r["each"].as_array().unwrap();
    let camera = each.iter().find(|p| p["file"] == "camera.png").unwrap();
    assert_eq!(camera["found"], 0, "{camera}");
}

fn faces_in(photo: &str) -> usize {
    let path = format!("{}/{photo}", photos());
    let out = skyframe(&["score", &path, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    v["subjects"].as_array().unwrap().len()
}

#[test]
fn score_finds_one_subject_per_person_in_real_photos() {
    // Each of these gave an extra, false subject before the eye check: on a chest, a
    // jersey, a shirt, a collar and a chandelier.
    assert_eq!(faces_in("two_portraits.jpg"), 2);
    assert_eq!(faces_in("messi5.jpg"), 1);
    assert_eq!(faces_in("basketball1.png"), 1);
    assert_eq!(faces_in("obama3.jpg"), 1);
    assert_eq!(faces_in("starry_night.jpg"), 0);
}

#[test]
fn a_bad_labels_file_names_the_file_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let shown = dir.path().display().to_string();
    let out = skyframe(&["bench", "vision", "--photos", &shown]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("faces.toml") && err.contains("[[photo]]"),
        "{err}"
    );

    std::fs::write(
        dir.path().join("faces.toml"),
        "[[photo]]\nfile = \"a.jpg\"\nfaces = [[1, 2, 0, 4]]\n",
    )
    .unwrap();
    let out = skyframe(&["bench", "vision", "--photos", &shown]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("photo 1 (a.jpg)") && err.contains("positive width"),
        "{err}"
    );

    std::fs::write(
        dir.path().join("faces.toml"),
        "[[photo]]\nfile = \"a.jpg\"\nface = []\n",
    )
    .unwrap();
    let out = skyframe(&["bench", "vision", "--photos", &shown]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("faces.toml:3") && err.contains("unknown field"),
        "{err}"
    );
}
