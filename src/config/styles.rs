//! Style files: the shipped ones, the user's, and any given by path.
//!
//! A style is resolved in layers: the built-in constants of `composition.md`, then the
//! file shipped in `profiles/styles/` (compiled into the binary), then the user's
//! `<config>/styles/NAME.toml`. A path given on the command line is read over the style
//! its `base` key names (or over the bare constants). Every layer only needs the keys it
//! changes; each value is range-checked in the layer that set it, so the error names that
//! file.

use super::error::ConfigError;
use super::paths::{looks_like_path, user_styles_dir};
use super::toml_file;
use crate::compose::{Style, Target};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The style files shipped in `profiles/styles/`, compiled in.
pub const SHIPPED: [(&str, &str); 4] = [
    (
        "single-thirds",
        include_str!("../../profiles/styles/single-thirds.toml"),
    ),
    (
        "single-center",
        include_str!("../../profiles/styles/single-center.toml"),
    ),
    ("group", include_str!("../../profiles/styles/group.toml")),
    (
        "validation",
        include_str!("../../profiles/styles/validation.toml"),
    ),
];

/// One style file as written: every key optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StyleFile {
    name: Option<String>,
    description: Option<String>,
    base: Option<String>,
    target: Option<Target>,
    circles: Option<bool>,
    #[serde(default)]
    weights: WeightsFile,
    #[serde(default)]
    thirds: ThirdsFile,
    #[serde(default)]
    balance: SigmaFile,
    #[serde(default)]
    size: SizeFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightsFile {
    rt: Option<f64>,
    vb: Option<f64>,
    rs: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThirdsFile {
    point: Option<f64>,
    line: Option<f64>,
    sigma_point: Option<f64>,
    sigma_line: Option<f64>,
    horizontal_max_deg: Option<f64>,
    vertical_min_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SigmaFile {
    sigma: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SizeFile {
    sigma: Option<f64>,
    peaks: Option<Vec<f64>>,
}

/// Where a style came from, for `skyframe list styles`.
#[derive(Debug, Clone, PartialEq)]
pub enum StyleSource {
    /// Shipped with skyframe.
    Shipped,
    /// Shipped, with the user's file of the same name over it.
    UserOverride(PathBuf),
    /// Only in the user's folder.
    User(PathBuf),
}

/// A style and where it came from.
#[derive(Debug, Clone)]
pub struct StyleEntry {
    /// The resolved style.
    pub style: Style,
    /// Its origin.
    pub source: StyleSource,
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: &str, value: impl ToString, allowed: &str) -> ConfigError {
        ConfigError::Value {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    fn weight(&self, key: &str, v: Option<f64>, into: &mut f64) -> Result<(), ConfigError> {
        if let Some(v) = v {
            if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
                return Err(self.err(key, v, "a number from 0 to 1000"));
            }
            *into = v;
        }
        Ok(())
    }

    fn sigma(&self, key: &str, v: Option<f64>, into: &mut f64) -> Result<(), ConfigError> {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return Err(self.err(key, v, "a number greater than 0 and at most 10"));
            }
            *into = v;
        }
        Ok(())
    }

    fn degrees(
        &self,
        key: &str,
        v: Option<f64>,
        range: std::ops::RangeInclusive<f64>,
        into: &mut f64,
    ) -> Result<(), ConfigError> {
        if let Some(v) = v {
            if !(v.is_finite() && range.contains(&v)) {
                let allowed = format!("degrees from {} to {}", range.start(), range.end());
                return Err(self.err(key, v, &allowed));
            }
            *into = v;
        }
        Ok(())
    }
}

impl StyleFile {
    /// Parses a style file's text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<StyleFile, ConfigError> {
        toml_file::parse(file, text)
    }

    /// Lays this file's keys over `base`, checking each value it sets.
    pub fn apply(&self, file: &str, mut base: Style) -> Result<Style, ConfigError> {
        let c = Checker { file };
        if let Some(name) = &self.name {
            base.name = name.clone();
        }
        if let Some(d) = &self.description {
            base.description = d.clone();
        }
        if let Some(t) = self.target {
            base.target = t;
        }
        if let Some(c) = self.circles {
            base.circles = c;
        }
        c.weight("weights.rt", self.weights.rt, &mut base.weights.rt)?;
        c.weight("weights.vb", self.weights.vb, &mut base.weights.vb)?;
        c.weight("weights.rs", self.weights.rs, &mut base.weights.rs)?;
        c.weight("thirds.point", self.thirds.point, &mut base.thirds.point)?;
        c.weight("thirds.line", self.thirds.line, &mut base.thirds.line)?;
        c.sigma(
            "thirds.sigma_point",
            self.thirds.sigma_point,
            &mut base.sigma_point,
        )?;
        c.sigma(
            "thirds.sigma_line",
            self.thirds.sigma_line,
            &mut base.sigma_line,
        )?;
        c.sigma("balance.sigma", self.balance.sigma, &mut base.sigma_balance)?;
        c.sigma("size.sigma", self.size.sigma, &mut base.sigma_size)?;
        c.degrees(
            "thirds.horizontal_max_deg",
            self.thirds.horizontal_max_deg,
            0.0..=45.0,
            &mut base.horizontal_max_deg,
        )?;
        c.degrees(
            "thirds.vertical_min_deg",
            self.thirds.vertical_min_deg,
            45.0..=90.0,
            &mut base.vertical_min_deg,
        )?;
        if let Some(peaks) = &self.size.peaks {
            let ok = (1..=8).contains(&peaks.len())
                && peaks
                    .iter()
                    .all(|p| p.is_finite() && (0.0..=1.0).contains(p));
            if !ok {
                return Err(c.err(
                    "size.peaks",
                    format!("{peaks:?}"),
                    "a list of 1 to 8 area fractions, each from 0 to 1",
                ));
            }
            base.size_peaks = peaks.clone();
        }
        if base.horizontal_max_deg >= base.vertical_min_deg {
            return Err(c.err(
                "thirds.horizontal_max_deg",
                base.horizontal_max_deg,
                "a value below thirds.vertical_min_deg",
            ));
        }
        let w = base.weights;
        if w.rt + w.vb + w.rs <= 0.0 {
            return Err(c.err(
                "weights",
                "all 0",
                "at least one of weights.rt, weights.vb and weights.rs greater than 0",
            ));
        }
        Ok(base)
    }
}

fn shipped_text(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

fn shipped(name: &str) -> Result<Option<Style>, ConfigError> {
    let (Some(text), Some(builtin)) = (shipped_text(name), Style::builtin(name)) else {
        return Ok(None);
    };
    let file = format!("profiles/styles/{name}.toml");
    StyleFile::parse(&file, text)?
        .apply(&file, builtin)
        .map(Some)
}

fn user_file(dir: Option<&Path>, name: &str) -> Option<PathBuf> {
    let path = dir?.join(format!("{name}.toml"));
    path.is_file().then_some(path)
}

/// Reads a style file from disk over the style its `base` names (or the bare constants).
fn from_path(
    path: &Path,
    over: Option<Style>,
    user_dir: Option<&Path>,
) -> Result<Style, ConfigError> {
    let shown = path.display().to_string();
    let file = StyleFile::parse(&shown, &toml_file::read(path)?)?;
    let base = match (&file.base, over) {
        (Some(base), _) => {
            resolve_named(base, user_dir)
                .map_err(|e| e.in_base_of(&shown))?
                .style
        }
        (None, Some(over)) => over,
        (None, None) => Style::constants(),
    };
    let mut style = file.apply(&shown, base)?;
    if file.name.is_none() {
        style.name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "custom".into());
    }
    Ok(style)
}

fn resolve_named(name: &str, user_dir: Option<&Path>) -> Result<StyleEntry, ConfigError> {
    let base = shipped(name)?;
    match (base, user_file(user_dir, name)) {
        (Some(style), None) => Ok(StyleEntry {
            style,
            source: StyleSource::Shipped,
        }),
        (Some(style), Some(path)) => Ok(StyleEntry {
            style: from_path(&path, Some(style), user_dir)?,
            source: StyleSource::UserOverride(path),
        }),
        (None, Some(path)) => Ok(StyleEntry {
            style: from_path(&path, None, user_dir)?,
            source: StyleSource::User(path),
        }),
        (None, None) => Err(ConfigError::Unknown {
            kind: "style",
            name: name.to_string(),
            known: names(user_dir).join(", "),
        }),
    }
}

/// The names of every style: the shipped ones, then the user's, sorted.
fn names(user_dir: Option<&Path>) -> Vec<String> {
    let mut out: Vec<String> = SHIPPED.iter().map(|(n, _)| n.to_string()).collect();
    let mut user: Vec<String> = user_dir
        .and_then(|d| std::fs::read_dir(d).ok())
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .filter(|n| !out.contains(n))
        .collect();
    user.sort();
    out.extend(user);
    out
}

/// Loads the style `arg` names: a built-in or user style by name, or a file by path,
/// with the user's folder at `user_dir`.
pub fn load_in(arg: &str, user_dir: Option<&Path>) -> Result<Style, ConfigError> {
    if looks_like_path(arg) {
        from_path(Path::new(arg), None, user_dir)
    } else {
        resolve_named(arg, user_dir).map(|e| e.style)
    }
}

/// Loads a style by name or path, with the user's platform configuration folder.
pub fn load(arg: &str) -> Result<Style, ConfigError> {
    load_in(arg, user_styles_dir().as_deref())
}

/// Every style that `--style NAME` can reach, in the folder `user_dir`.
pub fn list_in(user_dir: Option<&Path>) -> Vec<Result<StyleEntry, ConfigError>> {
    names(user_dir)
        .iter()
        .map(|n| resolve_named(n, user_dir))
        .collect()
}

/// Every style, with the user's platform configuration folder.
pub fn list() -> Vec<Result<StyleEntry, ConfigError>> {
    list_in(user_styles_dir().as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_files_restate_the_builtin_table() {
        for (name, _) in SHIPPED {
            let style = shipped(name).unwrap().unwrap();
            assert_eq!(style, Style::builtin(name).unwrap(), "{name}");
        }
    }

    #[test]
    fn a_user_file_changes_only_its_keys() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("group.toml"), "[weights]\nvb = 2.0\n").unwrap();
        let style = load_in("group", Some(dir.path())).unwrap();
        let mut want = Style::builtin("group").unwrap();
        want.weights.vb = 2.0;
        assert_eq!(style, want);
    }

    #[test]
    fn a_new_user_style_needs_a_weight() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("mine.toml"), "description = \"x\"\n").unwrap();
        let err = load_in("mine", Some(dir.path())).unwrap_err().to_string();
        assert!(err.contains("`weights` = all 0"), "{err}");
        std::fs::write(dir.path().join("mine.toml"), "base = \"group\"\n").unwrap();
        let style = load_in("mine", Some(dir.path())).unwrap();
        assert_eq!(style.weights, Style::builtin("group").unwrap().weights);
        assert_eq!(style.name, "mine");
    }

    #[test]
    fn unknown_names_list_the_known_ones() {
        let err = load_in("portrait-ish", None).unwrap_err().to_string();
        assert_eq!(
            err,
            "no style named `portrait-ish`; known: single-thirds, single-center, group, validation. \
             Give a known name or the path of a .toml file"
        );
    }
}
