//! `skyframe plot`: a real flight's trace drawn to PNG and SVG, and the traces it refuses.

mod support;

use std::path::{Path, PathBuf};
use support::cli::skyframe;

/// Flies the portrait headless (truth, seed 1) and returns its trace.
fn flown(dir: &Path) -> PathBuf {
    let trace = dir.join("trace.jsonl");
    let out = skyframe(&[
        "fly",
        "--headless",
        "--auto",
        "--scene",
        "portrait",
        "--detector",
        "truth",
        "--photos",
        dir.join("photos").to_str().unwrap(),
        "--trace",
        trace.to_str().unwrap(),
        "--max-time",
        "30",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    trace
}

fn plot(trace: &Path, out: &Path) -> std::process::Output {
    skyframe(&[
        "plot",
        trace.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_flights_trace_is_drawn_as_png_and_as_svg() {
    let dir = tempfile::tempdir().unwrap();
    let trace = flown(dir.path());
    // The trace carries what the figure marks: the terms, tau, and the capture.
    let text = std::fs::read_to_string(&trace).unwrap();
    assert!(text.contains(r#""tau":0.95"#) && text.contains(r#""E_RT":"#));
    let captured = text.lines().any(|l| {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        v["events"]
            .as_array()
            .is_some_and(|e| e.iter().any(|k| k == "captured"))
    });
    assert!(captured, "no capture in the trace");

    let png = dir.path().join("flight.png");
    let out = plot(&trace, &png);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("ticks drawn from"));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: 1200 x 860.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 1200);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 860);

    let svg = dir.path().join("flight.SVG");
    let out = plot(&trace, &svg);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert!(
        drawn.starts_with("<svg"),
        "{}",
        &drawn[..80.min(drawn.len())]
    );
    for label in [
        "E_RT",
        "E_VB",
        "E_RS",
        "tau = 0.95",
        "converged",
        "photo",
        "yaw x_y",
    ] {
        assert!(drawn.contains(label), "no {label:?} in the figure");
    }
}

#[test]
fn an_older_trace_without_terms_is_drawn_with_e_and_the_sticks_alone() {
    let dir = tempfile::tempdir().unwrap();
    let trace = flown(dir.path());
    // What `--trace` wrote before the figures: no terms, tau, step or events.
    let old: Vec<String> = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            let o = v.as_object_mut().unwrap();
            for k in ["E_RT", "E_VB", "E_RS", "tau", "step", "events"] {
                o.remove(k);
            }
            v.to_string()
        })
        .collect();
    let old_trace = dir.path().join("old.jsonl");
    std::fs::write(&old_trace, old.join("\n")).unwrap();
    let svg = dir.path().join("old.svg");
    let out = plot(&old_trace, &svg);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("older skyframe"));
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert!(drawn.contains("an older trace") && !drawn.contains("E_VB"));
}

#[test]
fn a_missing_cut_or_malformed_trace_is_refused_naming_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let out_png = dir.path().join("x.png");
    let missing = dir.path().join("nowhere.jsonl");
    let out = plot(&missing, &out_png);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("cannot read the trace") && stderr(&out).contains("nowhere.jsonl")
    );

    let trace = flown(dir.path());
    let text = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // A trace cut short in its 11th line, as a killed flight leaves it.
    let cut = dir.path().join("cut.jsonl");
    std::fs::write(
        &cut,
        format!("{}\n{}", lines[..10].join("\n"), &lines[10][..30]),
    )
    .unwrap();
    let out = plot(&cut, &out_png);
    assert_eq!(out.status.code(), Some(2));
    let msg = stderr(&out);
    assert!(
        msg.contains("cut.jsonl, line 11: not a trace line"),
        "{msg}"
    );
    assert!(msg.contains("fly --headless --auto --trace"), "{msg}");
    // A line that is JSON but no trace line.
    let odd = dir.path().join("odd.jsonl");
    std::fs::write(&odd, format!("{}\n{{\"t\": \"soon\"}}\n", lines[0])).unwrap();
    let out = plot(&odd, &out_png);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("odd.jsonl, line 2"),
        "{}",
        stderr(&out)
    );
    // An empty file.
    let empty = dir.path().join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    let out = plot(&empty, &out_png);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("empty.jsonl is empty"),
        "{}",
        stderr(&out)
    );
    // A figure name that is neither PNG nor SVG.
    let out = plot(&trace, &dir.path().join("x.jpg"));
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("name the figure FILE.png or FILE.svg"));
    assert!(!out_png.exists(), "nothing is drawn from a bad trace");
}
