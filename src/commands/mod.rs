//! What each sub-command does, called by `main.rs` once clap has parsed the line.

pub mod bench;
pub mod emulate;
pub mod failure;
pub mod fly;
pub mod help;
pub mod list;
pub mod log;
pub mod oracle;
pub mod plot;
pub mod replay;
pub mod score;
pub mod score_video;
pub mod station;
pub mod table;

pub use failure::{Context, Failure, FailureKind};

/// `v` as one line of JSON, for a command's `--json`.
pub(crate) fn to_json(v: &impl serde::Serialize) -> Result<String, Failure> {
    serde_json::to_string(v).runtime("cannot write the report as JSON")
}

/// Formats an optional term: four decimals, or `null`.
pub fn term(v: Option<f64>) -> String {
    v.map_or_else(|| "null".to_string(), |v| format!("{v:.4}"))
}
