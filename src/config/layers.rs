//! Named configuration files in layers: the copy shipped inside the binary, then the
//! user's file of the same name, or a file given by path. Themes and profiles resolve
//! this way (styles have their own resolver, older, with the same order).

use super::error::ConfigError;
use super::paths::looks_like_path;
use super::toml_file;
use std::path::{Path, PathBuf};

/// One file's text and the name it is shown by in errors.
#[derive(Debug, Clone)]
pub struct Layer {
    /// The file as the user knows it: `themes/dark.toml`, or a path.
    pub shown: String,
    /// Its TOML text.
    pub text: String,
}

/// A kind of named file: where the shipped ones are and where the user keeps theirs.
pub struct Kind<'a> {
    /// "theme", "profile": for messages.
    pub noun: &'static str,
    /// The shipped folder as the user sees it in the repository: "themes".
    pub shipped_dir: &'static str,
    /// The shipped files: name and text.
    pub shipped: &'a [(&'static str, &'static str)],
    /// The user's folder of such files, if the platform has one.
    pub user_dir: Option<PathBuf>,
}

impl Kind<'_> {
    fn user_file(&self, name: &str) -> Option<PathBuf> {
        let path = self.user_dir.as_ref()?.join(format!("{name}.toml"));
        path.is_file().then_some(path)
    }

    /// Every name: shipped first, then the user's own, sorted.
    pub fn names(&self) -> Vec<String> {
        let mut out: Vec<String> = self.shipped.iter().map(|(n, _)| n.to_string()).collect();
        let mut user: Vec<String> = self
            .user_dir
            .as_ref()
            .and_then(|d| std::fs::read_dir(d).ok())
            .into_iter()
            .flatten()
            .filter_map(|e| {
                let p = e.ok()?.path();
                if p.extension()? != "toml" {
                    return None;
                }
                Some(p.file_stem()?.to_string_lossy().into_owned())
            })
            .filter(|n| !out.contains(n))
            .collect();
        user.sort();
        out.extend(user);
        out
    }

    /// The layers for a name, lowest first: the shipped copy, then the user's file.
    pub fn named(&self, name: &str) -> Result<Vec<Layer>, ConfigError> {
        let mut layers = Vec::new();
        if let Some((_, text)) = self.shipped.iter().find(|(n, _)| *n == name) {
            layers.push(Layer {
                shown: format!("{}/{name}.toml", self.shipped_dir),
                text: text.to_string(),
            });
        }
        if let Some(path) = self.user_file(name) {
            layers.push(read(&path)?);
        }
        if layers.is_empty() {
            return Err(ConfigError::Unknown {
                kind: self.noun,
                name: name.to_string(),
                known: self.names().join(", "),
            });
        }
        Ok(layers)
    }

    /// The layers for a `--theme`/`--profile` argument: a name, or a path.
    pub fn resolve(&self, arg: &str) -> Result<Vec<Layer>, ConfigError> {
        if looks_like_path(arg) {
            Ok(vec![read(Path::new(arg))?])
        } else {
            self.named(arg)
        }
    }
}

/// Reads one file from disk.
pub fn read(path: &Path) -> Result<Layer, ConfigError> {
    Ok(Layer {
        shown: path.display().to_string(),
        text: toml_file::read(path)?,
    })
}
