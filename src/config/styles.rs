//! Style files: the shipped ones, the user's, and any given by path.
//!
//! A style is resolved in layers by the resolver styles, themes and profiles share
//! (`layers`): the built-in constants of `composition.md`, then the file shipped in
//! `profiles/styles/` (compiled into the binary), then the user's
//! `<config>/styles/NAME.toml`; all of them over the style a `base` key names, if one
//! does. A path given on the command line is read over its `base` (or over the bare
//! constants). Every layer only needs the keys it
//! changes; each value is range-checked in the layer that set it, so the error names that
//! file.

use super::check::Check;
use super::error::ConfigError;
use super::layers::{self, Bottom, Kind, Layered};
use super::paths::user_styles_dir;
use super::toml_file;
use crate::compose::{Style, Target};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The style files shipped in `profiles/styles/`, compiled in.
pub(crate) const SHIPPED: [(&str, &str); 5] = [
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
    (
        "paper-strict",
        include_str!("../../profiles/styles/paper-strict.toml"),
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

impl StyleFile {
    /// Parses a style file's text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<StyleFile, ConfigError> {
        toml_file::parse(file, text)
    }

    /// Lays this file's keys over `base`, checking each value it sets.
    pub fn apply(&self, file: &str, mut base: Style) -> Result<Style, ConfigError> {
        let c = Check::new(file);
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
        c.num(
            "weights.rt",
            self.weights.rt,
            0.0,
            1000.0,
            false,
            &mut base.weights.rt,
        )?;
        c.num(
            "weights.vb",
            self.weights.vb,
            0.0,
            1000.0,
            false,
            &mut base.weights.vb,
        )?;
        c.num(
            "weights.rs",
            self.weights.rs,
            0.0,
            1000.0,
            false,
            &mut base.weights.rs,
        )?;
        c.num(
            "thirds.point",
            self.thirds.point,
            0.0,
            1000.0,
            false,
            &mut base.thirds.point,
        )?;
        c.num(
            "thirds.line",
            self.thirds.line,
            0.0,
            1000.0,
            false,
            &mut base.thirds.line,
        )?;
        c.num(
            "thirds.sigma_point",
            self.thirds.sigma_point,
            0.0,
            10.0,
            true,
            &mut base.sigma_point,
        )?;
        c.num(
            "thirds.sigma_line",
            self.thirds.sigma_line,
            0.0,
            10.0,
            true,
            &mut base.sigma_line,
        )?;
        c.num(
            "balance.sigma",
            self.balance.sigma,
            0.0,
            10.0,
            true,
            &mut base.sigma_balance,
        )?;
        c.num(
            "size.sigma",
            self.size.sigma,
            0.0,
            10.0,
            true,
            &mut base.sigma_size,
        )?;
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

fn kind(user_dir: Option<&Path>) -> Kind<'static> {
    Kind {
        noun: "style",
        shipped_dir: "profiles/styles",
        shipped: &SHIPPED,
        user_dir: user_dir.map(Path::to_path_buf),
    }
}

impl Layered for Style {
    type File = StyleFile;

    fn base(file: &StyleFile) -> Option<&str> {
        file.base.as_deref()
    }

    /// A shipped style starts from its row of the built-in table, any other from the
    /// bare constants.
    fn bottom(arg: &str) -> Bottom<Style> {
        Bottom::Value(Style::builtin(arg).unwrap_or_else(Style::constants))
    }

    fn apply(&mut self, file: &StyleFile, check: Check) -> Result<(), ConfigError> {
        *self = file.apply(check.file(), self.clone())?;
        Ok(())
    }

    /// A style no layer names is named after its file.
    fn settle(&mut self, arg: &str, files: &[&StyleFile]) {
        if files.iter().all(|f| f.name.is_none()) {
            self.name = Path::new(arg)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "custom".into());
        }
    }
}

fn entry(kind: &Kind, name: &str) -> Result<StyleEntry, ConfigError> {
    let style = layers::resolve(kind, name)?;
    let source = match (shipped_text(name), kind.user_file(name)) {
        (Some(_), Some(path)) => StyleSource::UserOverride(path),
        (None, Some(path)) => StyleSource::User(path),
        _ => StyleSource::Shipped,
    };
    Ok(StyleEntry { style, source })
}

/// Loads the style `arg` names: a built-in or user style by name, or a file by path,
/// with the user's folder at `user_dir`.
pub(crate) fn load_in(arg: &str, user_dir: Option<&Path>) -> Result<Style, ConfigError> {
    layers::resolve(&kind(user_dir), arg)
}

/// Loads a style by name or path, with the user's platform configuration folder.
pub fn load(arg: &str) -> Result<Style, ConfigError> {
    load_in(arg, user_styles_dir().as_deref())
}

/// Every style that `--style NAME` can reach, in the folder `user_dir`.
pub(crate) fn list_in(user_dir: Option<&Path>) -> Vec<Result<StyleEntry, ConfigError>> {
    let kind = kind(user_dir);
    kind.names().iter().map(|n| entry(&kind, n)).collect()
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
            let style = load_in(name, None).unwrap();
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
    fn a_user_style_chooses_the_papers_size_peaks_by_its_size_peaks() {
        // paper-strict is single-thirds with other size peaks, and nothing but its
        // peaks tells it apart: a user style that sets them scores as it does.
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("mine.toml"),
            "base = \"single-thirds\"\n[size]\npeaks = [0.10, 0.56, 0.80]\n",
        )
        .unwrap();
        let mine = load_in("mine", Some(dir.path())).unwrap();
        let strict = load_in("paper-strict", None).unwrap();
        assert_eq!(mine.size_peaks, crate::compose::PAPER_SIZE_PEAKS.to_vec());
        assert_eq!(
            Style {
                name: strict.name.clone(),
                description: strict.description.clone(),
                ..mine.clone()
            },
            strict
        );
        // A file based on paper-strict keeps its peaks.
        std::fs::write(dir.path().join("mine.toml"), "base = \"paper-strict\"\n").unwrap();
        let based = load_in("mine", Some(dir.path())).unwrap();
        assert_eq!(based.size_peaks, strict.size_peaks);
        assert_ne!(
            based.size_peaks,
            Style::builtin("single-thirds").unwrap().size_peaks
        );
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
            "no style named `portrait-ish`; known: single-thirds, single-center, group, validation, paper-strict. \
             Give a known name or the path of a .toml file"
        );
    }
}
