//! The footer: the keys that matter in the current mode, from the key table.

use super::super::app::App;
use super::super::keymap::{key_name, relevant, Action};
use super::super::styles::Palette;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Short words for the footer.
fn short(name: &str) -> &str {
    match name {
        "help" => "help",
        "arm" => "arm",
        "takeoff" => "take off",
        "land" => "land",
        "auto" => "auto",
        "abort" => "ABORT",
        "capture" => "photo",
        "emergency" => "emergency",
        "quit" => "quit",
        other => other,
    }
}

/// Draws the footer into `area` (one row).
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let mode = app.snap.mode;
    let mut spans = Vec::new();
    let is_stick = |a: Action| matches!(a, Action::Stick(..));
    let stick_keys: String = app
        .keys
        .bindings
        .iter()
        .filter(|b| is_stick(b.action) && relevant(b.action, mode))
        .filter_map(|b| b.keys.first().map(|k| key_name(*k)))
        .collect();
    for b in &app.keys.bindings {
        if !relevant(b.action, mode) {
            continue;
        }
        if is_stick(b.action) {
            if !stick_keys.is_empty() && b.action == Action::Stick(3, 1) {
                spans.push(Span::styled(stick_keys.clone(), p.accent()));
                spans.push(Span::styled(" fly  ", p.bar()));
            }
            continue;
        }
        let keys: Vec<String> = b.keys.iter().take(2).map(|k| key_name(*k)).collect();
        let style = if b.name == "abort" {
            p.bad()
        } else {
            p.accent()
        };
        spans.push(Span::styled(keys.join("/"), style));
        spans.push(Span::styled(format!(" {}  ", short(b.name)), p.bar()));
    }
    f.render_widget(Paragraph::new(Line::from(spans)).style(p.bar()), area);
}
