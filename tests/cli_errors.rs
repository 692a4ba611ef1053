//! Errors keep their cause: stderr says what failed on which input and what to do, then
//! a `caused by:` line for each cause beneath it, and the log keeps the whole chain on
//! one line. A headless flight's own failures (its trace, a drone that never speaks)
//! come through the same chain with their exit code.

mod support;

use skyframe::flight::headless::HeadlessOptions;
use skyframe::flight::headless_error::HeadlessError;
use skyframe::setup::{self, SetupError, SimFlight};
use std::error::Error;
use std::path::Path;
use std::process::{Command, Output};

/// `skyframe ARGS` with its home, config, data and state folders (so its log) in `home`.
fn skyframe_in(home: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .envs(support::pty::station_env(home))
        .output()
        .expect("the binary runs")
}

fn stderr_lines(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .map(str::to_string)
        .collect()
}

fn log_of(home: &Path) -> String {
    std::fs::read_to_string(home.join(".local/state/skyframe/skyframe.log")).unwrap_or_default()
}

#[test]
fn a_bad_field_in_a_layout_names_the_file_the_fix_then_the_field_as_the_cause() {
    let home = tempfile::tempdir().unwrap();
    let path = format!(
        "{}/tests/fixtures/invalid/layouts/negative-weight.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = skyframe_in(home.path(), &["score", "--layout", &path]);
    assert_eq!(out.status.code(), Some(2), "bad input exits 2");
    let lines = stderr_lines(&out);
    assert_eq!(lines.len(), 2, "{lines:#?}");
    // The file and the fix (what a layout is, where it is described)...
    assert!(
        lines[0].starts_with(&format!("skyframe: {path}: not a layout; a layout is {{")),
        "{lines:#?}"
    );
    assert!(
        lines[0].contains("(see `skyframe score --help`)"),
        "{lines:#?}"
    );
    // ...then the field and what it must be, as the cause.
    assert_eq!(
        lines[1], "  caused by: field `subjects[0].weight` is -1: weights must be 0 or more",
        "{lines:#?}"
    );
    // The log has the whole chain on one line.
    let log = log_of(home.path());
    assert!(
        log.lines().any(|l| l.contains("skyframe fails: ")
            && l.contains(&path)
            && l.contains("not a layout; a layout is")
            && l.ends_with(": field `subjects[0].weight` is -1: weights must be 0 or more")),
        "{log}"
    );
}

#[test]
fn a_missing_layout_file_names_it_and_keeps_what_the_system_said() {
    let home = tempfile::tempdir().unwrap();
    let path = home.path().join("no-such-layout.json");
    let shown = path.display().to_string();
    let out = skyframe_in(home.path(), &["score", "--layout", &shown]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        stderr_lines(&out),
        vec![
            format!("skyframe: {shown}: cannot read the layout file; give a JSON layout file"),
            "  caused by: No such file or directory (os error 2)".to_string(),
        ]
    );
}

#[test]
fn a_headless_trace_that_cannot_be_written_exits_1_with_the_file_the_fix_and_the_cause() {
    let home = tempfile::tempdir().unwrap();
    let trace = home.path().join("no-such-folder").join("trace.jsonl");
    let shown = trace.display().to_string();
    let photos = home.path().join("photos").display().to_string();
    let out = skyframe_in(
        home.path(),
        &[
            "fly",
            "--headless",
            "--auto",
            "--detector",
            "truth",
            "--photos",
            &photos,
            "--trace",
            &shown,
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "a failure while running exits 1"
    );
    let lines = stderr_lines(&out);
    assert_eq!(
        lines[..2],
        [
            format!(
                "skyframe: cannot write the trace {shown}; give --trace a file in a folder that \
                 exists and can be written"
            ),
            "  caused by: No such file or directory (os error 2)".to_string(),
        ],
        "{lines:#?}"
    );
    // A runtime failure says where the log is, which has the chain too.
    assert!(
        lines[2].starts_with("skyframe: the log is ") && lines[2].ends_with("skyframe.log"),
        "{lines:#?}"
    );
    assert_eq!(lines.len(), 3, "{lines:#?}");
    assert!(
        log_of(home.path()).contains(&format!(
            "skyframe fails: cannot write the trace {shown}; give --trace a file in a folder \
             that exists and can be written: No such file or directory (os error 2)"
        )),
        "{}",
        log_of(home.path())
    );
    // The flight never took off: nothing was written.
    assert!(!trace.exists() && !trace.parent().unwrap().exists());
}

#[test]
fn a_headless_flight_keeps_the_trace_errors_cause_as_its_source() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("gone").join("trace.jsonl");
    let scene = skyframe::sim::scene::Scene::builtin("portrait")
        .unwrap()
        .unwrap();
    let f = SimFlight::new(
        scene,
        skyframe::compose::Style::builtin("single-thirds").unwrap(),
        skyframe::config::settings::StrategyKind::Servo,
        skyframe::vision::Detector::Truth,
    );
    let opts = HeadlessOptions {
        max_time: 5.0,
        trace: Some(trace.clone()),
        captures: 1,
        look_while_landing: false,
    };
    let err = setup::fly(&f, None, &opts).unwrap_err();
    let SetupError::Headless(HeadlessError::Trace { path, source }) = &err else {
        panic!("not a trace error: {err:?}");
    };
    assert_eq!(path, &trace);
    assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
    // The chain: the setup error is the headless error (its words, its source), whose
    // source is what the system said.
    assert!(err.to_string().contains("cannot write the trace"), "{err}");
    let io = err.source().map(|s| s.to_string());
    assert_eq!(
        io.as_deref(),
        Some("No such file or directory (os error 2)")
    );
}

#[test]
fn a_headless_flight_whose_drone_never_speaks_exits_1_saying_so() {
    // Nothing serves the Tello's ports on loopback: the link never hears a state line.
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos").display().to_string();
    let out = skyframe_in(
        home.path(),
        &[
            "fly",
            "--headless",
            "--auto",
            "--link",
            "tello",
            "--addr",
            "127.0.0.1",
            "--detector",
            "haar",
            "--photos",
            &photos,
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let lines = stderr_lines(&out);
    assert!(
        lines[0].starts_with("skyframe: no telemetry from ")
            && lines[0].ends_with(" within 10 s: is the drone (or `skyframe emulate`) there?"),
        "{lines:#?}"
    );
    assert!(
        lines[0].contains("127.0.0.1"),
        "names the address: {lines:#?}"
    );
    assert!(
        lines.iter().any(|l| l.starts_with("skyframe: the log is ")),
        "{lines:#?}"
    );
}

#[test]
fn a_serial_mavlink_address_is_refused_with_the_bridge_to_use() {
    // This build has no serial transport: it says so, and how to reach a radio instead.
    let home = tempfile::tempdir().unwrap();
    let out = skyframe_in(
        home.path(),
        &[
            "fly",
            "--headless",
            "--auto",
            "--link",
            "mavlink",
            "--addr",
            "serial:/dev/ttyUSB0:57600",
        ],
    );
    assert_ne!(out.status.code(), Some(0));
    let text = stderr_lines(&out).join("\n");
    assert!(
        text.contains("serial:/dev/ttyUSB0:57600: this build opens no serial port")
            && text.contains("mavlink-routerd -e 127.0.0.1:14550 /dev/ttyUSB0:57600")
            && text.contains("--addr udpin:127.0.0.1:14550"),
        "{text}"
    );
    assert!(!text.contains("Protocol unsupported"), "{text}");
}
