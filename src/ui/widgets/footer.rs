//! The footer: the keys that matter in the current mode, from the key table.

use super::super::app::App;
use super::super::keymap::{key_name, relevant, Action};
use super::super::styles::Palette;
use crate::drone::{Axis, Sign};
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
        "record" => "rec",
        "emergency" => "emergency",
        "quit" => "quit",
        "photos" => "photos",
        other => other,
    }
}

/// Which footer items stay when the row is short: lower first.
fn priority(name: &str) -> u8 {
    match name {
        "abort" => 0,
        "quit" | "land" => 1,
        "auto" | "takeoff" | "arm" => 2,
        "help" => 3,
        "fly" => 4,
        "capture" => 5,
        _ => 6,
    }
}

/// Draws the footer into `area` (one row): the keys for this mode, the least needed
/// dropped first when the row is too short.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    if let Some(text) = &app.replay_footer {
        f.render_widget(
            Paragraph::new(Line::from(Span::styled(text.clone(), p.bar()))).style(p.bar()),
            area,
        );
        return;
    }
    let mode = app.snap.mode;
    let is_stick = |a: Action| matches!(a, Action::Stick(..));
    let stick_keys: String = app
        .keys
        .bindings
        .iter()
        .filter(|b| is_stick(b.action) && relevant(b.action, mode))
        .filter_map(|b| b.keys.first().map(|k| key_name(*k)))
        .collect();
    // (table order, priority, keys, word)
    let mut items: Vec<(usize, u8, String, &str)> = Vec::new();
    for (i, b) in app.keys.bindings.iter().enumerate() {
        if !relevant(b.action, mode) {
            continue;
        }
        if is_stick(b.action) {
            if !stick_keys.is_empty() && b.action == Action::Stick(Axis::Pitch, Sign::Plus) {
                items.push((i, priority("fly"), stick_keys.clone(), "fly"));
            }
            continue;
        }
        let keys: Vec<String> = b.keys.iter().take(2).map(|k| key_name(*k)).collect();
        items.push((i, priority(b.name), keys.join("/"), short(b.name)));
    }
    if app.review.is_some() {
        // The review's own keys first; `v` closes it, in any mode.
        items.retain(|it| it.3 != "photos");
        let v = app
            .keys
            .bindings
            .iter()
            .position(|b| b.action == Action::Photos);
        let v_keys = v.map_or(String::new(), |i| {
            app.keys.bindings[i]
                .keys
                .iter()
                .map(|k| key_name(*k))
                .collect::<Vec<_>>()
                .join("/")
        });
        items.insert(0, (usize::MAX - 1, 0, "j/k".into(), "move"));
        items.insert(1, (usize::MAX, 0, v_keys, "close"));
    }
    let width = |it: &(usize, u8, String, &str)| it.2.chars().count() + it.3.chars().count() + 3;
    let mut kept = items.clone();
    kept.sort_by_key(|it| it.1);
    let mut used = 0;
    kept.retain(|it| {
        used += width(it);
        used <= area.width as usize
    });
    items.retain(|it| kept.iter().any(|k| k.0 == it.0));
    let mut spans = Vec::new();
    for (_, _, keys, word) in items {
        let style = if word == "ABORT" { p.bad() } else { p.accent() };
        spans.push(Span::styled(keys, style));
        spans.push(Span::styled(format!(" {word}  "), p.bar()));
    }
    f.render_widget(Paragraph::new(Line::from(spans)).style(p.bar()), area);
}
