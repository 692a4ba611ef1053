//! Why a headless flight could not go on: the drone never spoke, its link failed, or
//! the trace could not be written. Each keeps its cause.

use crate::link::LinkError;
use std::path::PathBuf;

/// A headless flight that stopped before its mission ended.
#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    /// No telemetry came from the drone in time.
    #[error(
        "no telemetry from {link} within {seconds:.0} s: is the drone (or `skyframe emulate`) there?"
    )]
    NoTelemetry {
        /// The link, as it describes itself.
        link: String,
        /// How long the flight waited, s.
        seconds: f64,
    },
    /// The link to the drone failed.
    #[error(
        "the link to the drone failed during the headless flight; check the drone and its \
         radio or network, then fly again"
    )]
    Link(#[from] LinkError),
    /// The trace (`--trace FILE`) could not be created or written.
    #[error(
        "cannot write the trace {}; give --trace a file in a folder that exists and can be written",
        path.display()
    )]
    Trace {
        /// The trace file.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
}

impl HeadlessError {
    /// The trace at `path` (if one was asked for) failed with `source`.
    pub fn trace(path: Option<&PathBuf>, source: std::io::Error) -> HeadlessError {
        HeadlessError::Trace {
            path: path.cloned().unwrap_or_default(),
            source,
        }
    }
}
