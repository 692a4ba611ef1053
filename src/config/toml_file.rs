//! Reading one TOML document into a typed value, with errors that point at a line.

use super::error::ConfigError;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads a file from disk as text.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    super::input_file::read_text(path, super::input_file::CONFIG_MAX).map_err(|source| {
        ConfigError::Read {
            file: path.to_path_buf(),
            source,
        }
    })
}

/// Parses `text` (from `file`, for messages) into `T`.
pub fn parse<T: DeserializeOwned>(file: &str, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let offset = e.span().map(|s| s.start).unwrap_or(0).min(text.len());
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ConfigError::Syntax {
            file: file.to_string(),
            line,
            column,
            message: e.message().trim().replace('\n', " "),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        a: f64,
    }

    #[test]
    fn points_at_the_line_of_the_problem() {
        let e = parse::<Doc>("x.toml", "a = 1.0\nb = 2\n").unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("x.toml:2:1: unknown field `b`"), "{msg}");
        let e = parse::<Doc>("x.toml", "a = \"one\"\n").unwrap_err();
        assert!(e.to_string().starts_with("x.toml:1:5: invalid type"), "{e}");
    }
}
