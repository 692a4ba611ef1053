//! Named configuration files in layers, and the one resolver that styles, themes and
//! profiles share: the copy shipped inside the binary, then the user's file of the same
//! name, or a file given by path; over the chain of `base`s they name, or over what the
//! kind starts from; each layer's keys checked by `check::Check` as they are laid on.

use super::check::Check;
use super::error::ConfigError;
use super::paths::looks_like_path;
use super::toml_file;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// How many `base`s a chain may have.
const MAX_BASES: usize = 4;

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
    /// The user's file of this name, if there is one.
    pub fn user_file(&self, name: &str) -> Option<PathBuf> {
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

/// What a chain of layers starts from when none names a base.
pub enum Bottom<T> {
    /// This value.
    Value(T),
    /// The value of this name (a profile or theme over the default one).
    Named(&'static str),
}

impl<T> Bottom<T> {
    /// The bottom for a kind with a default file (profiles, themes): the default's own
    /// chain starts from `value`, and every other name's from the default. The default
    /// never stands on itself, whatever layers the user adds to it.
    pub fn over_default(arg: &str, default: &'static str, value: impl FnOnce() -> T) -> Self {
        if arg == default {
            Bottom::Value(value())
        } else {
            Bottom::Named(default)
        }
    }
}

/// A value made of layered files: a style, a theme, a profile.
pub trait Layered: Sized {
    /// What one file holds.
    type File: DeserializeOwned;
    /// The base the file names, if any.
    fn base(file: &Self::File) -> Option<&str>;
    /// What `arg`'s chain starts from when no layer names a base.
    fn bottom(arg: &str) -> Bottom<Self>;
    /// Lays the file's keys over `self`, checking each.
    fn apply(&mut self, file: &Self::File, check: Check) -> Result<(), ConfigError>;
    /// After every layer: names the value after `arg` where no layer gave a name.
    fn settle(&mut self, arg: &str, files: &[&Self::File]);
}

/// Resolves `arg` (a name or a path) of `kind` into a value.
pub fn resolve<T: Layered>(kind: &Kind, arg: &str) -> Result<T, ConfigError> {
    resolve_at(kind, arg, 0)
}

fn resolve_at<T: Layered>(kind: &Kind, arg: &str, depth: usize) -> Result<T, ConfigError> {
    let layers = kind.resolve(arg)?;
    let files: Vec<(Layer, T::File)> = layers
        .into_iter()
        .map(|l| {
            let f = toml_file::parse::<T::File>(&l.shown, &l.text)?;
            Ok((l, f))
        })
        .collect::<Result<_, ConfigError>>()?;
    let first = files[0].0.shown.clone();
    let bad_base = |allowed: String, b: &str| ConfigError::Value {
        file: first.clone(),
        key: "base".into(),
        value: format!("{b:?}"),
        allowed,
    };
    let base = files
        .iter()
        .find_map(|(_, f)| T::base(f).map(str::to_string));
    let mut value = match base {
        Some(b) if b == arg => {
            return Err(bad_base(format!("the name of another {}", kind.noun), &b))
        }
        Some(b) if depth < MAX_BASES => {
            resolve_at(kind, &b, depth + 1).map_err(|e| e.in_base_of(&first))?
        }
        Some(b) => {
            return Err(bad_base(
                format!("a chain of at most {MAX_BASES} bases"),
                &b,
            ))
        }
        None => match T::bottom(arg) {
            Bottom::Value(v) => v,
            Bottom::Named(name) => resolve_at(kind, name, depth + 1)?,
        },
    };
    for (layer, file) in &files {
        value.apply(file, Check::new(&layer.shown))?;
    }
    let files: Vec<&T::File> = files.iter().map(|(_, f)| f).collect();
    value.settle(arg, &files);
    Ok(value)
}
