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

/// The column the kind is written in (`search_restarted`, `battery_critical`).
const KIND_WIDTH: usize = 16;

/// The style of an event kind.
fn style_of(kind: EventKind, p: &Palette) -> Style {
    use EventKind::*;
    match kind {
        Error | Emergency | LinkLost | BatteryCritical | OperatorLost | VisionStalled => p.bad(),
        BatteryLow | Geofence | SubjectLost | Manual | Warning => p.warn(),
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
                let room = (area.width as usize).saturating_sub(2 + 8 + KIND_WIDTH + 1);
                Line::from(vec![
                    Span::styled(format!("{:7.1} ", e.t), p.dim()),
                    // The longest kinds fill the column: a space always follows.
                    Span::styled(format!("{kind:<KIND_WIDTH$} "), style_of(e.kind, p)),
                    Span::styled(fit_detail(&e.detail, room), p.text()),
                ])
            })
            .collect()
    };
    f.render_widget(Paragraph::new(lines).block(panel("Events", p)), area);
}

/// The detail as it fits in `room` columns: when it is too long, every path of a file in
/// it (its last part has a dot: `a/b/photo.jpg`) is shortened to the file's name; a
/// folder (`/home/op/Pictures/skyframe/`) is kept whole (the log file keeps the whole
/// line).
pub(crate) fn fit_detail(detail: &str, room: usize) -> String {
    if detail.chars().count() <= room {
        return detail.to_string();
    }
    detail
        .split(' ')
        .map(|word| match word.rsplit_once('/') {
            Some((_, name)) if name.contains('.') => name,
            _ => word,
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::fit_detail;

    #[test]
    fn a_path_too_long_for_the_panel_shows_its_file_name() {
        let d =
            "/home/op/Pictures/skyframe/skyframe-20261216-070102-000123.jpg (converged, E 0.991)";
        assert_eq!(
            fit_detail(d, 40),
            "skyframe-20261216-070102-000123.jpg (converged, E 0.991)"
        );
        assert_eq!(fit_detail(d, 200), d, "a line that fits is left whole");
        assert_eq!(fit_detail("no path here at all", 5), "no path here at all");
        let d = "photo 2 in /home/op/Pictures/skyframe/: /home/op/Pictures/skyframe/a.jpg (c)";
        assert_eq!(
            fit_detail(d, 40),
            "photo 2 in /home/op/Pictures/skyframe/: a.jpg (c)",
            "the folder stays whole"
        );
    }
}
