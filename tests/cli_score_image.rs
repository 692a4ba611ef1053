//! `skyframe score IMAGE`: detection, scoring, annotation and bad inputs, as a user runs it.

mod support;

use serde_json::Value;
use skyframe::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
use support::cli::skyframe;

fn portrait(name: &str) -> String {
    format!("{}/src/assets/faces/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn layout_of(v: &Value) -> Layout {
    Layout {
        width: v["width"].as_f64().unwrap(),
        height: v["height"].as_f64().unwrap(),
        subjects: v["subjects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                let b = arr(&s["box"]);
                let a = arr(&s["anchor"]);
                Subject {
                    anchor: Some(Point::new(a[0], a[1])),
                    ..Subject::boxed(Rect::new(b[0], b[1], b[2], b[3]))
                }
            })
            .collect(),
        lines: v["lines"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| {
                let l = arr(l);
                Segment::new(l[0], l[1], l[2], l[3])
            })
            .collect(),
    }
}

#[test]
fn the_json_matches_the_scorer_on_the_detected_layout() {
    let a = portrait("astronaut.png");
    let h = portrait("grace_hopper.jpg");
    for style in ["single-thirds", "group"] {
        let out = skyframe(&["score", &a, &h, "--json", "--style", style]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let all: Value = serde_json::from_slice(&out.stdout).unwrap();
        let all = all.as_array().expect("several images give an array");
        assert_eq!(all.len(), 2);
        for (v, path) in all.iter().zip([&a, &h]) {
            assert_eq!(v["image"], path.as_str());
            assert_eq!(v["style"], style);
            assert_eq!(v["subjects"].as_array().unwrap().len(), 1);
            let face = arr(&v["subjects"][0]["face"]);
            let anchor = arr(&v["subjects"][0]["anchor"]);
            // The learned detector (auto's choice) anchors the face between the eyes: in
            // the face box, above its middle.
            assert!(
                anchor[0] > face[0] + 0.3 * face[2] && anchor[0] < face[0] + 0.7 * face[2],
                "{path}: anchor {anchor:?}, face {face:?}"
            );
            assert!(
                anchor[1] > face[1] && anchor[1] < face[1] + face[3] / 2.0,
                "{path}: anchor {anchor:?}, face {face:?}"
            );
            let want = score(&layout_of(v), &Style::builtin(style).unwrap());
            let got = v["E"].as_f64().unwrap();
            assert!((got - want.e).abs() < 1e-9, "{path}: {got} vs {}", want.e);
            for (k, t) in [
                ("E_RT", want.e_rt),
                ("E_VB", want.e_vb),
                ("E_RS", want.e_rs),
                ("E_line", want.e_line),
            ] {
                match t {
                    Some(t) => assert!((v[k].as_f64().unwrap() - t).abs() < 1e-9, "{k}"),
                    None => assert_eq!(v[k], Value::Null, "{k}"),
                }
            }
        }
    }
}

#[test]
fn annotate_writes_a_marked_copy_with_the_legend_in_a_band_below() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("marked.png");
    let a = portrait("astronaut.png");
    let out = skyframe(&["score", &a, "--annotate", out_path.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let marked = opencv::imgcodecs::imread_def(out_path.to_str().unwrap()).unwrap();
    let orig = opencv::imgcodecs::imread_def(&a).unwrap();
    use opencv::core::{Mat, Rect as CvRect};
    use opencv::prelude::*;
    // Same width; the legend's band adds rows below the picture.
    assert_eq!(marked.cols(), orig.cols());
    assert!(marked.rows() > orig.rows() + 60, "{} rows", marked.rows());
    let picture = Mat::roi(&marked, CvRect::new(0, 0, orig.cols(), orig.rows())).unwrap();
    let mut diff = Mat::default();
    opencv::core::absdiff(&picture, &orig, &mut diff).unwrap();
    let changed = opencv::core::sum_elems(&diff).unwrap();
    assert!(
        changed[0] + changed[1] + changed[2] > 1e5,
        "the overlay is drawn"
    );
    // The top-left corner, where a legend box would hide a face, is the photo's own:
    // only the overlay's thin lines may differ there.
    let corner = CvRect::new(0, 0, 250, 100);
    let mut grey = Mat::default();
    opencv::imgproc::cvt_color_def(
        &Mat::roi(&diff, corner).unwrap(),
        &mut grey,
        opencv::imgproc::COLOR_BGR2GRAY,
    )
    .unwrap();
    let mut moved = Mat::default();
    opencv::imgproc::threshold(
        &grey,
        &mut moved,
        40.0,
        255.0,
        opencv::imgproc::THRESH_BINARY,
    )
    .unwrap();
    let share = opencv::core::count_non_zero(&moved).unwrap() as f64 / (250.0 * 100.0);
    assert!(share < 0.05, "{share} of the corner is covered");
    // The band holds the legend: bright text on black.
    let band = Mat::roi(
        &marked,
        CvRect::new(0, orig.rows(), orig.cols(), marked.rows() - orig.rows()),
    )
    .unwrap();
    let lit = opencv::core::sum_elems(&band).unwrap()[0];
    assert!(lit > 1e5, "the legend is written in the band");

    let out = skyframe(&["score", &a, &a, "--annotate", out_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("exactly one IMAGE"));
}

#[test]
fn bad_images_exit_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.jpg");
    std::fs::write(&empty, b"").unwrap();
    let text = dir.path().join("notes.png");
    std::fs::write(&text, b"these are my notes, not a picture").unwrap();
    let huge = dir.path().join("huge.png");
    let mut png = b"\x89PNG\r\n\x1a\n\x00\x00\x00\x0dIHDR".to_vec();
    png.extend_from_slice(&100_000u32.to_be_bytes());
    png.extend_from_slice(&100_000u32.to_be_bytes());
    png.extend_from_slice(&[8, 2, 0, 0, 0, 0, 0, 0, 0]);
    std::fs::write(&huge, &png).unwrap();
    let cases = [
        ("/no/such/photo.jpg".to_string(), "cannot read it"),
        (empty.display().to_string(), "the file is empty"),
        (text.display().to_string(), "not an image OpenCV can read"),
        (
            huge.display().to_string(),
            "100000 x 100000 pixels, larger than skyframe scores",
        ),
    ];
    for (path, want) in cases {
        let out = skyframe(&["score", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{path}: {err}");
        assert!(err.contains(want) && err.contains(&path), "{path}: {err}");
        assert!(!err.contains("panicked"));
    }
    let out = skyframe(&[
        "score",
        &portrait("astronaut.png"),
        "--detector",
        "haar",
        "--cascade",
        "/tmp/no-cascade.xml",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/tmp/no-cascade.xml") && err.contains("opencv-data"),
        "{err}"
    );
    // A missing or wrong face model names the file and the fix.
    let not_a_model = portrait("astronaut.png");
    for (model, says) in [
        ("/tmp/no-model.onnx", "does not exist"),
        (not_a_model.as_str(), "not a YuNet face model"),
    ] {
        let out = skyframe(&[
            "score",
            &portrait("astronaut.png"),
            "--detector",
            "yunet",
            "--model",
            model,
        ]);
        assert_eq!(out.status.code(), Some(2), "{model}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(model) && err.contains(says) && err.contains("scripts/setup"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}
