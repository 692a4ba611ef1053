//! The event log: take-off, subjects found and lost, convergence, photos, warnings.

use super::super::app::App;
use super::super::styles::Palette;
use super::panel;
use crate::flight::EventKind;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// The style of an event kind.
fn style_of(kind: EventKind, p: &Palette) -> Style {
    use EventKind::*;
    match kind {
        Error | Emergency | LinkLost | BatteryCritical | OperatorLost | VisionStalled => p.bad(),
        BatteryLow | Geofence | SubjectLost | Manual => p.warn(),
        Captured | Converged | Landed | LinkRestored => p.good(),
        _ => p.text(),
    }
}

/// Draws the newest events that fit, newest last.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let rows = area.height.saturating_sub(2) as usize;
    let events = &app.snap.events;
    let start = events.len().saturating_sub(rows);
    let lines: Vec<Line> = if events.is_empty() {
        vec![Line::from(Span::styled(
            "nothing yet: arm (A), take off (T), then f for auto view finding",
            p.dim(),
        ))]
    } else {
        events[start..]
            .iter()
            .map(|e| {
                let kind = serde_json::to_value(e.kind)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default();
                Line::from(vec![
                    Span::styled(format!("{:7.1} ", e.t), p.dim()),
                    Span::styled(format!("{kind:<16}"), style_of(e.kind, p)),
                    Span::styled(e.detail.clone(), p.text()),
                ])
            })
            .collect()
    };
    f.render_widget(Paragraph::new(lines).block(panel("Events", p)), area);
}
