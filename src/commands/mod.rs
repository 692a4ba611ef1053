//! What each sub-command does, called by `main.rs` once clap has parsed the line.

pub mod bench;
pub mod emulate;
pub mod fly;
pub mod list;
pub mod log;
pub mod oracle;
pub mod replay;
pub mod score;
pub mod setup;
pub mod station;

use std::fmt;

/// Why a command failed, and so which exit code it ends with.
#[derive(Debug)]
pub enum Failure {
    /// Bad input from the user (a file, a value): exit code 2.
    Input(String),
    /// Something failed while running: exit code 1.
    Runtime(String),
}

impl Failure {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Input(_) => 2,
            Failure::Runtime(_) => 1,
        }
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Input(m) | Failure::Runtime(m) => f.write_str(m),
        }
    }
}

impl From<crate::config::ConfigError> for Failure {
    fn from(e: crate::config::ConfigError) -> Self {
        Failure::Input(e.to_string())
    }
}

/// Formats an optional term: four decimals, or `null`.
pub fn term(v: Option<f64>) -> String {
    v.map_or_else(|| "null".to_string(), |v| format!("{v:.4}"))
}
