//! Running the binary as a user would, with a config folder of its own.

use std::process::{Command, Output};

/// Runs `skyframe ARGS` with an empty config folder and waits for it.
pub fn skyframe(args: &[&str]) -> Output {
    let home = tempfile::tempdir().unwrap();
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .env("XDG_CONFIG_HOME", home.path())
        .output()
        .expect("the binary runs")
}

/// The JSON a run printed, after checking that it succeeded (its stderr if not).
pub fn json_of(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("the run printed JSON")
}
