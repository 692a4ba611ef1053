//! What each sub-command does, called by `main.rs` once clap has parsed the line.

pub mod bench;
pub mod emulate;
pub mod fly;
pub mod help;
pub mod list;
pub mod log;
pub mod oracle;
pub mod plot;
pub mod replay;
pub mod score;
pub mod score_video;
pub mod setup;
pub mod station;
pub mod table;

/// Why a command failed, and so which exit code it ends with.
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// Bad input from the user (a file, a value): exit code 2.
    #[error("{0}")]
    Input(String),
    /// Something failed while running: exit code 1.
    #[error("{0}")]
    Runtime(String),
    /// Something failed while running, the room's error kept as the source: exit code 1.
    #[error(transparent)]
    Cause(Box<dyn std::error::Error + Send + Sync>),
}

impl Failure {
    /// The process exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Input(_) => 2,
            Failure::Runtime(_) | Failure::Cause(_) => 1,
        }
    }

    /// A runtime failure that keeps its cause.
    pub fn cause(e: impl std::error::Error + Send + Sync + 'static) -> Failure {
        Failure::Cause(Box::new(e))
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
