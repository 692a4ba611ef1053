//! Themes: the colours of the ground station, from `themes/*.toml` (compiled in), the
//! user's `<config>/themes/`, or a path. A theme file only needs the keys it changes
//! over its `base` (the default theme, `dark`, when it names none). `NO_COLOR` in the
//! environment turns every colour off whatever the theme says.

use super::check::Check;
use super::error::ConfigError;
use super::layers::{self, Bottom, Kind, Layered};
use super::paths::user_config_dir;
use ratatui::style::Color;
use serde::Deserialize;

/// The themes shipped in `themes/`, compiled in.
pub(crate) const SHIPPED: [(&str, &str); 4] = [
    ("dark", include_str!("../../themes/dark.toml")),
    ("light", include_str!("../../themes/light.toml")),
    ("sunlight", include_str!("../../themes/sunlight.toml")),
    ("mono", include_str!("../../themes/mono.toml")),
];

/// The theme used when none is named.
pub const DEFAULT: &str = "dark";

/// The colours of the panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Colors {
    /// Panel background.
    pub background: Color,
    /// Ordinary text.
    pub text: Color,
    /// Labels and hints.
    pub dim: Color,
    /// Panel borders.
    pub border: Color,
    /// Titles, focused values, the E chart.
    pub accent: Color,
    /// Healthy, above tau, captured.
    pub good: Color,
    /// Warnings.
    pub warn: Color,
    /// Errors and danger.
    pub bad: Color,
    /// Status and footer bars' background.
    pub bar: Color,
}

/// The colours drawn on the preview frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OverlayColors {
    /// Rule-of-thirds grid.
    pub grid: Color,
    /// Body boxes.
    pub body: Color,
    /// Face boxes.
    pub face: Color,
    /// Subject anchors.
    pub anchor: Color,
    /// Merged prominent lines.
    pub line: Color,
    /// The style's target point.
    pub target: Color,
}

/// A resolved theme.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Theme {
    /// Its name.
    pub name: String,
    /// One line about it.
    pub description: String,
    /// Panel colours.
    pub colors: Colors,
    /// Overlay colours.
    pub overlay: OverlayColors,
    /// No colour at all (the mono theme, or NO_COLOR): emphasis by bold and reverse only.
    pub monochrome: bool,
}

/// One theme file, as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThemeFile {
    base: Option<String>,
    name: Option<String>,
    description: Option<String>,
    monochrome: Option<bool>,
    #[serde(default)]
    colors: ColorsFile,
    #[serde(default)]
    overlay: OverlayFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ColorsFile {
    background: Option<String>,
    text: Option<String>,
    dim: Option<String>,
    border: Option<String>,
    accent: Option<String>,
    good: Option<String>,
    warn: Option<String>,
    bad: Option<String>,
    bar: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct OverlayFile {
    grid: Option<String>,
    body: Option<String>,
    face: Option<String>,
    anchor: Option<String>,
    line: Option<String>,
    target: Option<String>,
}

fn kind() -> Kind<'static> {
    Kind {
        noun: "theme",
        shipped_dir: "themes",
        shipped: &SHIPPED,
        user_dir: user_config_dir().map(|d| d.join("themes")),
    }
}

/// The names of every theme: shipped, then the user's.
pub fn names() -> Vec<String> {
    kind().names()
}

/// Loads a theme by name or path; `no_color` (the NO_COLOR variable) turns colour off.
pub fn load(arg: &str, no_color: bool) -> Result<Theme, ConfigError> {
    let mut theme: Theme = layers::resolve(&kind(), arg)?;
    if no_color {
        theme.monochrome = true;
    }
    if theme.monochrome {
        theme.colors = Colors {
            background: Color::Reset,
            text: Color::Reset,
            dim: Color::Reset,
            border: Color::Reset,
            accent: Color::Reset,
            good: Color::Reset,
            warn: Color::Reset,
            bad: Color::Reset,
            bar: Color::Reset,
        };
    }
    Ok(theme)
}

/// Whether the environment asks for no colour (<https://no-color.org>: set and not empty).
pub fn no_color_env() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

impl Layered for Theme {
    type File = ThemeFile;

    fn base(file: &ThemeFile) -> Option<&str> {
        file.base.as_deref()
    }

    fn bottom(arg: &str) -> Bottom<Theme> {
        Bottom::over_default(arg, DEFAULT, blank)
    }

    fn apply(&mut self, file: &ThemeFile, check: Check) -> Result<(), ConfigError> {
        file.apply(check, self)
    }

    fn settle(&mut self, arg: &str, _files: &[&ThemeFile]) {
        if self.name.is_empty() {
            self.name = arg.to_string();
        }
    }
}

fn blank() -> Theme {
    let c = Color::Reset;
    Theme {
        name: String::new(),
        description: String::new(),
        colors: Colors {
            background: c,
            text: c,
            dim: c,
            border: c,
            accent: c,
            good: c,
            warn: c,
            bad: c,
            bar: c,
        },
        overlay: OverlayColors {
            grid: Color::White,
            body: Color::White,
            face: Color::White,
            anchor: Color::White,
            line: Color::White,
            target: Color::White,
        },
        monochrome: false,
    }
}

impl ThemeFile {
    fn apply(&self, c: Check, t: &mut Theme) -> Result<(), ConfigError> {
        if let Some(n) = &self.name {
            t.name = n.clone();
        }
        if let Some(d) = &self.description {
            t.description = d.clone();
        }
        if let Some(m) = self.monochrome {
            t.monochrome = m;
        }
        let (f, k) = (&self.colors, &mut t.colors);
        c.color("colors.background", &f.background, &mut k.background)?;
        c.color("colors.text", &f.text, &mut k.text)?;
        c.color("colors.dim", &f.dim, &mut k.dim)?;
        c.color("colors.border", &f.border, &mut k.border)?;
        c.color("colors.accent", &f.accent, &mut k.accent)?;
        c.color("colors.good", &f.good, &mut k.good)?;
        c.color("colors.warn", &f.warn, &mut k.warn)?;
        c.color("colors.bad", &f.bad, &mut k.bad)?;
        c.color("colors.bar", &f.bar, &mut k.bar)?;
        let (o, k) = (&self.overlay, &mut t.overlay);
        c.color("overlay.grid", &o.grid, &mut k.grid)?;
        c.color("overlay.body", &o.body, &mut k.body)?;
        c.color("overlay.face", &o.face, &mut k.face)?;
        c.color("overlay.anchor", &o.anchor, &mut k.anchor)?;
        c.color("overlay.line", &o.line, &mut k.line)?;
        c.color("overlay.target", &o.target, &mut k.target)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_theme_loads_and_differs() {
        let dark = load("dark", false).unwrap();
        assert_eq!(dark.colors.text, Color::Rgb(0xd8, 0xde, 0xe9));
        assert!(!dark.monochrome);
        let light = load("light", false).unwrap();
        assert_eq!(light.name, "light");
        assert_ne!(light.colors.text, dark.colors.text);
        // light only sets some keys: the rest come from its base.
        assert_eq!(light.colors.background, dark.colors.background);
        let sun = load("sunlight", false).unwrap();
        assert_eq!(sun.colors.background, Color::Rgb(255, 255, 255));
        assert!(load("mono", false).unwrap().monochrome);
    }

    #[test]
    fn monochrome_is_a_key_that_a_theme_on_mono_inherits_whatever_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("field.toml");
        std::fs::write(&path, "base = \"mono\"\nname = \"field\"\n").unwrap();
        let t = load(path.to_str().unwrap(), false).unwrap();
        assert_eq!(t.name, "field");
        assert!(t.monochrome, "the name no longer decides");
        std::fs::write(
            &path,
            "base = \"mono\"\nname = \"mono\"\nmonochrome = false\n",
        )
        .unwrap();
        assert!(!load(path.to_str().unwrap(), false).unwrap().monochrome);
    }

    #[test]
    fn no_color_turns_every_colour_off() {
        let t = load("sunlight", true).unwrap();
        assert!(t.monochrome);
        assert_eq!(t.colors.bad, Color::Reset);
        assert_eq!(t.colors.background, Color::Reset);
    }
}
