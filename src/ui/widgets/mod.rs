//! The panels of the main screen, each a function that draws one part of a snapshot.

pub mod dialog;
pub mod footer;
pub mod help;
pub mod log;
pub mod map;
pub mod preview;
pub mod review;
pub mod scores;
pub mod search;
pub mod status;
pub mod telemetry;

use super::styles::Palette;
use ratatui::widgets::{Block, BorderType, Borders};

/// A panel's frame with its title.
pub fn panel<'a>(title: &'a str, p: &Palette) -> Block<'a> {
    Block::default()
        .borders(Borders::ALL)
        .border_type(BorderType::Rounded)
        .border_style(p.border())
        .title(ratatui::text::Span::styled(
            format!(" {title} "),
            p.accent(),
        ))
        .style(p.base())
}

/// A bar for a value in [-1, 1], centred on zero, `width` cells wide.
pub(crate) fn signed_bar(v: f64, width: usize) -> String {
    let half = width / 2;
    let n = ((v.clamp(-1.0, 1.0).abs() * half as f64).round() as usize).min(half);
    let mut s: Vec<char> = vec!['·'; width];
    if half < width {
        s[half] = '│';
    }
    if v < 0.0 {
        for c in s.iter_mut().take(half).skip(half - n) {
            *c = '█';
        }
    } else {
        for c in s.iter_mut().skip(half + 1).take(n) {
            *c = '█';
        }
    }
    s.into_iter().collect()
}

/// A bar for a value in [0, 1], `width` cells wide.
pub fn bar(v: f64, width: usize) -> String {
    let n = ((v.clamp(0.0, 1.0) * width as f64).round() as usize).min(width);
    format!("{}{}", "█".repeat(n), "░".repeat(width - n))
}

/// Four decimals, or a dash for a term that is not defined.
pub fn num(v: Option<f64>) -> String {
    v.map_or_else(|| "  -   ".to_string(), |v| format!("{v:.3}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_fill_in_proportion() {
        assert_eq!(bar(0.5, 4), "██░░");
        assert_eq!(bar(2.0, 3), "███");
        assert_eq!(signed_bar(0.0, 5), "··│··");
        assert_eq!(signed_bar(1.0, 5), "··│██");
        assert_eq!(signed_bar(-0.5, 5), "·█│··");
    }
}
