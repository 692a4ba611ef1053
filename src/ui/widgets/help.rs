//! The help overlay, generated from the key table: every binding, in columns that fit.

use super::super::app::App;
use super::super::keymap::key_name;
use super::super::styles::Palette;
use super::panel;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph};
use ratatui::Frame;

/// The help's rows: keys and what they do, one per binding.
pub fn rows(app: &App) -> Vec<(String, &'static str)> {
    app.keys
        .bindings
        .iter()
        .map(|b| {
            let keys: Vec<String> = b.keys.iter().map(|k| key_name(*k)).collect();
            (keys.join(" "), b.help)
        })
        .collect()
}

/// The overlay's last line.
const HINT: &str = "any key closes this; Space/Esc still aborts";

/// Draws the overlay over `area`.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let rows = rows(app);
    let key_w = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(4) + 2;
    let text_w = rows.iter().map(|r| r.1.chars().count()).max().unwrap_or(10);
    let col_w = key_w + text_w + 2;
    let avail_h = area.height.saturating_sub(4).max(1) as usize;
    let columns = rows.len().div_ceil(avail_h).max(1);
    let per_col = rows.len().div_ceil(columns);
    let width = ((col_w * columns).max(HINT.chars().count()) + 2).min(area.width as usize) as u16;
    let height = (per_col + 3).min(area.height as usize) as u16;
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let lines: Vec<Line> = (0..per_col)
        .map(|r| {
            let mut spans = Vec::new();
            for c in 0..columns {
                if let Some((keys, help)) = rows.get(c * per_col + r) {
                    spans.push(Span::styled(
                        format!("{keys:>w$}  ", w = key_w - 2),
                        p.accent(),
                    ));
                    spans.push(Span::styled(format!("{help:<text_w$}  "), p.text()));
                }
            }
            Line::from(spans)
        })
        .chain(std::iter::once(Line::from(Span::styled(HINT, p.dim()))))
        .collect();
    f.render_widget(Clear, popup);
    f.render_widget(Paragraph::new(lines).block(panel("Keys", p)), popup);
}
