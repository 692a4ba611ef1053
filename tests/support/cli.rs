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
