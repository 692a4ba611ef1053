//! The theme as ratatui styles. With no colour (the mono theme, NO_COLOR) emphasis falls
//! back to bold and reverse video.

use crate::config::themes::Theme;
use ratatui::style::{Color, Modifier, Style};

/// Styles for the panels, from a theme.
#[derive(Debug, Clone)]
pub struct Palette {
    /// The theme.
    pub theme: Theme,
}

impl Palette {
    /// The palette of a theme.
    pub fn new(theme: Theme) -> Palette {
        Palette { theme }
    }

    fn fg(&self, c: Color) -> Style {
        Style::default().fg(c).bg(self.theme.colors.background)
    }

    /// Ordinary text.
    pub fn text(&self) -> Style {
        self.fg(self.theme.colors.text)
    }

    /// Labels.
    pub fn dim(&self) -> Style {
        let s = self.fg(self.theme.colors.dim);
        if self.theme.monochrome {
            s.add_modifier(Modifier::DIM)
        } else {
            s
        }
    }

    /// Titles and values in focus.
    pub fn accent(&self) -> Style {
        self.fg(self.theme.colors.accent)
            .add_modifier(Modifier::BOLD)
    }

    /// Healthy.
    pub fn good(&self) -> Style {
        self.fg(self.theme.colors.good)
    }

    /// Warnings.
    pub fn warn(&self) -> Style {
        let s = self.fg(self.theme.colors.warn);
        if self.theme.monochrome {
            s.add_modifier(Modifier::BOLD)
        } else {
            s
        }
    }

    /// Danger.
    pub fn bad(&self) -> Style {
        let s = self.fg(self.theme.colors.bad).add_modifier(Modifier::BOLD);
        if self.theme.monochrome {
            s.add_modifier(Modifier::REVERSED)
        } else {
            s
        }
    }

    /// Panel borders.
    pub fn border(&self) -> Style {
        self.fg(self.theme.colors.border)
    }

    /// The status and footer bars.
    pub fn bar(&self) -> Style {
        let s = Style::default()
            .fg(self.theme.colors.text)
            .bg(self.theme.colors.bar);
        if self.theme.monochrome {
            s.add_modifier(Modifier::REVERSED)
        } else {
            s
        }
    }

    /// Panel background.
    pub fn base(&self) -> Style {
        Style::default()
            .fg(self.theme.colors.text)
            .bg(self.theme.colors.background)
    }
}
