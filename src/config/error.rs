//! The one error type of the configuration room.

use std::path::PathBuf;

impl ConfigError {
    /// This error, met while resolving the `base` that `file` names: an unknown name or
    /// an unreadable path becomes an error about that file's `base` key.
    pub fn in_base_of(self, file: &str) -> ConfigError {
        match self {
            ConfigError::Unknown { kind, name, known } => ConfigError::Value {
                file: file.to_string(),
                key: "base".into(),
                value: format!("{name:?}"),
                allowed: format!(
                    "the name of a {kind} or the path of a .toml file (no {kind} named `{name}`; known: {known})"
                ),
            },
            ConfigError::Read { file: base, source } => ConfigError::Value {
                file: file.to_string(),
                key: "base".into(),
                value: format!("{:?}", base.display().to_string()),
                allowed: format!("a base that can be read ({source})"),
            },
            other => other,
        }
    }
}

/// What went wrong with a configuration file, said so that the user can fix it.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read it: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML, an unknown key or a value of the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The file, as shown to the user.
        file: String,
        /// 1-based line of the problem.
        line: usize,
        /// 1-based column of the problem.
        column: usize,
        /// What the parser said, in one line.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{file}: `{key}` = {value} is not allowed; use {allowed}")]
    Value {
        /// The file, as shown to the user.
        file: String,
        /// The dotted key, such as `weights.rt`.
        key: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// No file or built-in of that name.
    #[error(
        "no {kind} named `{name}`; known: {known}. Give a known name or the path of a .toml file"
    )]
    Unknown {
        /// What was looked for: "style", "scene", ...
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names that exist, comma-separated.
        known: String,
    },
}
