//! Why a command failed: bad input (exit code 2) or a failure while running (exit
//! code 1), with the error that says what failed on which input, and its causes kept
//! beneath it for `main` to print as a chain.

use crate::config::ConfigError;
use crate::vision::VisionError;
use std::fmt::{Debug, Display};

/// Which kind of failure, and so which exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// Bad input from the user (a file, a value): exit code 2.
    Input,
    /// Something failed while running: exit code 1.
    Runtime,
}

/// Why a command failed: its kind, and the error with every cause beneath it.
#[derive(Debug)]
pub struct Failure {
    kind: FailureKind,
    error: anyhow::Error,
}

impl Failure {
    /// Bad input, said in one message that names the input and the fix.
    pub fn input(message: impl Display + Debug + Send + Sync + 'static) -> Failure {
        Failure::of(FailureKind::Input, anyhow::Error::msg(message))
    }

    /// A failure while running, said in one message.
    pub fn runtime(message: impl Display + Debug + Send + Sync + 'static) -> Failure {
        Failure::of(FailureKind::Runtime, anyhow::Error::msg(message))
    }

    /// A failure of `kind` that is `error` (and its causes).
    pub fn of(kind: FailureKind, error: impl Into<anyhow::Error>) -> Failure {
        Failure {
            kind,
            error: error.into(),
        }
    }

    /// Bad input or a failure while running.
    pub fn kind(&self) -> FailureKind {
        self.kind
    }

    /// The process exit code for this failure.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            FailureKind::Input => 2,
            FailureKind::Runtime => 1,
        }
    }

    /// What failed, then each cause beneath it that the lines above do not already say
    /// (many messages quote their cause; it is not said twice).
    pub fn chain(&self) -> Vec<String> {
        let mut lines: Vec<String> = Vec::new();
        for cause in self.error.chain() {
            let said = cause.to_string();
            if !said.is_empty() && !lines.iter().any(|l| l.contains(&said)) {
                lines.push(said);
            }
        }
        lines
    }

    /// What stderr says: `skyframe: WHAT`, then a `  caused by: CAUSE` line for each cause.
    pub fn report(&self) -> String {
        let chain = self.chain();
        let mut text = format!("skyframe: {}", chain.first().map_or("", String::as_str));
        for cause in chain.iter().skip(1) {
            text.push_str("\n  caused by: ");
            text.push_str(cause);
        }
        text
    }

    /// The error itself, to look at its causes.
    pub fn error(&self) -> &anyhow::Error {
        &self.error
    }
}

impl Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.error)
    }
}

/// Says what failed, on which input, over an error that is kept as its cause.
pub trait Context<T> {
    /// Bad input: `what` names the input and the fix.
    fn input(self, what: impl Display + Send + Sync + 'static) -> Result<T, Failure>;
    /// Bad input, its message made only on failure.
    fn with_input<D: Display + Send + Sync + 'static>(
        self,
        what: impl FnOnce() -> D,
    ) -> Result<T, Failure>;
    /// A failure while running: `what` says what was being done.
    fn runtime(self, what: impl Display + Send + Sync + 'static) -> Result<T, Failure>;
    /// A failure while running, its message made only on failure.
    fn with_runtime<D: Display + Send + Sync + 'static>(
        self,
        what: impl FnOnce() -> D,
    ) -> Result<T, Failure>;
}

impl<T, E: Into<anyhow::Error>> Context<T> for Result<T, E> {
    fn input(self, what: impl Display + Send + Sync + 'static) -> Result<T, Failure> {
        self.with_input(|| what)
    }

    fn with_input<D: Display + Send + Sync + 'static>(
        self,
        what: impl FnOnce() -> D,
    ) -> Result<T, Failure> {
        self.map_err(|e| Failure::of(FailureKind::Input, e.into().context(what())))
    }

    fn runtime(self, what: impl Display + Send + Sync + 'static) -> Result<T, Failure> {
        self.with_runtime(|| what)
    }

    fn with_runtime<D: Display + Send + Sync + 'static>(
        self,
        what: impl FnOnce() -> D,
    ) -> Result<T, Failure> {
        self.map_err(|e| Failure::of(FailureKind::Runtime, e.into().context(what())))
    }
}

/// A bad config, profile, style, theme or scene file: the error names the file, the key
/// and the fix.
impl From<ConfigError> for Failure {
    fn from(e: ConfigError) -> Self {
        Failure::of(FailureKind::Input, e)
    }
}

/// A missing or wrong cascade, model or image is bad input; OpenCV or a thread failing
/// is a failure while running.
impl From<VisionError> for Failure {
    fn from(e: VisionError) -> Self {
        let kind = match e {
            VisionError::OpenCv(_)
            | VisionError::Worker(_)
            | VisionError::Spawn { .. }
            | VisionError::Thread { .. } => FailureKind::Runtime,
            VisionError::CascadeMissing { .. }
            | VisionError::CascadeInvalid { .. }
            | VisionError::ModelMissing { .. }
            | VisionError::ModelInvalid { .. }
            | VisionError::Image { .. } => FailureKind::Input,
        };
        Failure::of(kind, e)
    }
}

/// A headless flight that could not go on: its link, or the trace it writes.
impl From<crate::flight::headless_error::HeadlessError> for Failure {
    fn from(e: crate::flight::headless_error::HeadlessError) -> Self {
        Failure::of(FailureKind::Runtime, e)
    }
}

/// A flight core that could not be put together: a vision file or `--detector truth` off
/// the simulator is bad input; the rest failed while running.
impl From<crate::setup::SetupError> for Failure {
    fn from(e: crate::setup::SetupError) -> Self {
        use crate::setup::SetupError;
        match e {
            SetupError::Vision(v) => Failure::from(v),
            SetupError::TruthNeedsSim => Failure::of(FailureKind::Input, e),
            SetupError::Sim { .. } | SetupError::PhotoWriter(_) | SetupError::Headless(_) => {
                Failure::of(FailureKind::Runtime, e)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_keeps_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let f = Err::<(), _>(io)
            .input("/x/scene.toml: cannot read the scene file; give a scene name or path")
            .unwrap_err();
        assert_eq!(f.exit_code(), 2);
        assert_eq!(
            f.chain(),
            vec![
                "/x/scene.toml: cannot read the scene file; give a scene name or path".to_string(),
                "no such file".to_string()
            ]
        );
        // A message that already quotes its cause does not say it twice.
        let io = std::io::Error::other("disk full");
        let f = Err::<(), _>(io)
            .runtime("cannot write: disk full")
            .unwrap_err();
        assert_eq!(f.chain(), vec!["cannot write: disk full".to_string()]);
        assert_eq!(f.exit_code(), 1);
        assert_eq!(f.report(), "skyframe: cannot write: disk full");
    }

    #[test]
    fn the_report_has_a_line_for_each_cause() {
        let inner = anyhow::anyhow!("expected `=`, found newline at line 3");
        let f = Err::<(), _>(inner.context("scene.toml: not a scene file"))
            .input("--scene scene.toml: give a scene file `skyframe list scenes` shows")
            .unwrap_err();
        assert_eq!(
            f.report(),
            "skyframe: --scene scene.toml: give a scene file `skyframe list scenes` shows\n  \
             caused by: scene.toml: not a scene file\n  \
             caused by: expected `=`, found newline at line 3"
        );
    }
}
