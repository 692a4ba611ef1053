//! `skyframe score --layout` and `skyframe list styles`, run as a user runs them.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn skyframe(args: &[&str], config_home: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .env("XDG_CONFIG_HOME", config_home)
        .env("HOME", config_home)
        .output()
        .expect("the binary runs")
}

fn run(args: &[&str]) -> Output {
    let home = tempfile::tempdir().unwrap();
    skyframe(args, home.path())
}

fn fixture(name: &str) -> String {
    format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

fn near(v: &Value, want: f64) {
    let got = v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"));
    assert!((got - want).abs() < 5e-5, "{got} vs {want}");
}

#[test]
fn worked_example_1_field_by_field() {
    let v = json(&[
        "score",
        "--layout",
        &fixture("layouts/example-1.json"),
        "--json",
    ]);
    assert_eq!(v["width"], 1280);
    assert_eq!(v["height"], 720);
    assert_eq!(v["style"], "single-thirds");
    assert!(v.get("image").is_none());
    near(&v["E"], 0.9544);
    near(&v["E_RT"], 0.9611);
    near(&v["E_point"], 0.9448);
    near(&v["E_line"], 0.9992);
    near(&v["E_VB"], 0.8590);
    near(&v["E_RS"], 0.9409);
    assert_eq!(
        v["subjects"][0]["box"],
        serde_json::json!([400.0, 200.0, 200.0, 300.0])
    );
    assert_eq!(v["subjects"][0]["face"], Value::Null);
    assert_eq!(
        v["subjects"][0]["anchor"],
        serde_json::json!([500.0, 240.0])
    );
    assert_eq!(v["lines"], serde_json::json!([[0.0, 480.0, 1280.0, 490.0]]));
}

#[test]
fn worked_examples_2_and_3() {
    let v = json(&[
        "score",
        "--layout",
        &fixture("layouts/example-2-no-line.json"),
        "--json",
    ]);
    assert_eq!(v["E_line"], Value::Null);
    near(&v["E_RT"], 0.9448);
    near(&v["E"], 0.9435);
    let v = json(&[
        "score",
        "--layout",
        &fixture("layouts/example-3-empty.json"),
        "--json",
    ]);
    assert_eq!(v["E"], 0.0);
    for k in ["E_RT", "E_point", "E_line", "E_VB", "E_RS"] {
        assert_eq!(v[k], Value::Null, "{k}");
    }
}

#[test]
fn a_named_style_changes_the_weights() {
    let v = json(&[
        "score",
        "--layout",
        &fixture("layouts/group-weighted.json"),
        "--style",
        "group",
        "--json",
    ]);
    assert_eq!(v["style"], "group");
    // The subject at x = 2000 is outside the frame: it is reported but carries no mass.
    assert_eq!(v["subjects"].as_array().unwrap().len(), 3);
    // Centroid of box centres, weights 2:1 -> u = (2*375 + 775) / 3 / 1280.
    let u = (2.0 * 375.0 + 775.0) / 3.0 / 1280.0;
    let d = (u - 0.5f64).hypot(400.0 / 720.0 - 0.5);
    near(&v["E_VB"], (-(d * d) / (2.0 * 0.04)).exp());
    // Only the near-vertical line counts (the diagonal one is left out).
    // The nearer third line is u = 2/3.
    let dl = ((2.0 / 3.0 - 640.0 / 1280.0) + (2.0 / 3.0 - 645.0 / 1280.0f64)) / 2.0;
    near(&v["E_line"], (-(dl * dl) / (2.0 * 0.17 * 0.17f64)).exp());
}

#[test]
fn the_table_shows_every_term() {
    let out = run(&[
        "score",
        "--layout",
        &fixture("layouts/example-2-no-line.json"),
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "E        0.9435",
        "E_point  0.9448",
        "E_line   null",
        "E_VB     0.8590",
        "E_RS     0.9409",
    ] {
        assert!(text.contains(want), "missing {want:?} in\n{text}");
    }
}

#[test]
fn bad_layouts_exit_2_naming_the_file_and_the_fix_over_the_parsers_words() {
    let cases = [
        ("malformed.json", "EOF while parsing"),
        ("missing-width.json", "missing field `width`"),
        (
            "negative-box.json",
            "field `subjects[0].w` is -5: sizes must be greater than 0",
        ),
        (
            "zero-width.json",
            "field `width` is 0: sizes must be greater than 0",
        ),
        (
            "infinite-height.json",
            "number out of range at line 1 column 31",
        ),
        ("unknown-field.json", "unknown field `wieght`"),
        (
            "negative-weight.json",
            "field `subjects[0].weight` is -1: weights must be 0 or more",
        ),
        ("nan.json", "expected value"),
        ("fractional-width.json", "whole numbers of pixels"),
    ];
    let dir = fixture("invalid/layouts");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        cases.len(),
        "every fixture has a case"
    );
    for (file, want) in cases {
        let path = format!("{dir}/{file}");
        let out = run(&["score", "--layout", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        // What is wrong with which file and what a layout is, then the parser's words
        // as the cause.
        let lines: Vec<&str> = err.trim().lines().collect();
        assert_eq!(lines.len(), 2, "{file}: the message and its cause: {err}");
        assert!(
            lines[0].starts_with(&format!("skyframe: {path}: not a layout; a layout is {{")),
            "{file}: the message names the file and the fix: {err}"
        );
        assert!(lines[0].contains("skyframe score --help"), "{file}: {err}");
        assert!(
            lines[1].starts_with("  caused by: ") && lines[1].contains(want),
            "{file}: {err}"
        );
    }
    let out = run(&["score", "--layout", "/no/such/layout.json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/layout.json: cannot read"));
}

#[test]
fn bad_style_files_name_the_file_the_key_and_the_fix() {
    let cases = [
        (
            "unknown-key.toml",
            ":4:1: unknown field `balance`, expected one of `rt`, `vb`, `rs`",
        ),
        (
            "wrong-type.toml",
            ":2:6: invalid type: string \"high\", expected f64",
        ),
        (
            "negative-weight.toml",
            "`weights.vb` = -0.5 is not allowed; use a number from 0 to 1000",
        ),
        (
            "zero-sigma.toml",
            "`balance.sigma` = 0 is not allowed; use a number greater than 0",
        ),
        (
            "all-weights-zero.toml",
            "`weights` = all 0 is not allowed; use at least one of weights.rt",
        ),
        (
            "peak-out-of-range.toml",
            "`size.peaks` = [0.5, 1.5] is not allowed; use a list of 1 to 8",
        ),
        (
            "unknown-base.toml",
            "no style named `no-such-style`; known: single-thirds",
        ),
        ("not-toml.toml", ":1:"),
        (
            "unknown-target.toml",
            ":2:10: unknown variant `middle`, expected `thirds` or `centre`",
        ),
        (
            "angle-out-of-range.toml",
            "`thirds.horizontal_max_deg` = 50 is not allowed; use degrees from 0 to 45",
        ),
    ];
    let dir = fixture("invalid/styles");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        cases.len(),
        "every fixture has a case"
    );
    for (file, want) in cases {
        let path = format!("{dir}/{file}");
        let out = run(&[
            "score",
            "--layout",
            &fixture("layouts/example-1.json"),
            "--style",
            &path,
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: {err}");
        assert!(err.contains(&path), "{file}: names the file: {err}");
    }
}

#[test]
fn styles_from_the_user_folder_are_listed_and_used() {
    let home = tempfile::tempdir().unwrap();
    let styles = home.path().join("skyframe/styles");
    std::fs::create_dir_all(&styles).unwrap();
    std::fs::write(styles.join("tight.toml"), "base = \"single-thirds\"\ndescription = \"tighter thirds\"\n[thirds]\nsigma_point = 0.05\n").unwrap();
    std::fs::write(styles.join("group.toml"), "[weights]\nvb = 3.0\n").unwrap();
    let out = skyframe(&["list", "styles"], home.path());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("tight"), "{text}");
    assert!(text.contains("tighter thirds"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("group") && l.contains("3.00") && l.contains("shipped+user")),
        "{text}"
    );

    let out = skyframe(
        &[
            "score",
            "--layout",
            &fixture("layouts/example-2-no-line.json"),
            "--style",
            "tight",
            "--json",
        ],
        home.path(),
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["style"], "tight");
    let d = 500.0 / 1280.0 - 1.0 / 3.0;
    near(&v["E_point"], (-(d * d) / (2.0 * 0.05 * 0.05_f64)).exp());
}

#[test]
fn list_styles_shows_the_four_shipped_styles() {
    let out = run(&["list", "styles"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in ["single-thirds", "single-center", "group", "validation"] {
        assert!(
            text.lines()
                .any(|l| l.starts_with(name) && l.contains("shipped")),
            "{name}: {text}"
        );
    }
}

#[test]
fn bad_usage_exits_2() {
    let out = run(&["score"]);
    assert_eq!(out.status.code(), Some(2));
}
