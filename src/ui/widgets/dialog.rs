//! The confirmation dialogs: emergency motor stop, and quit while flying.

use super::super::app::Dialog;
use super::super::styles::Palette;
use super::panel;
use ratatui::layout::{Alignment, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Wrap};
use ratatui::Frame;

/// Draws the dialog centred in `area`.
pub fn draw(f: &mut Frame, area: Rect, d: Dialog, p: &Palette) {
    let (title, body, style) = match d {
        Dialog::Emergency => (
            "EMERGENCY STOP",
            "Cut the motors now? The drone will fall.",
            p.bad(),
        ),
        Dialog::Quit => ("Quit", "The drone is flying. Land it, then quit?", p.warn()),
    };
    let width = 50.min(area.width);
    let height = 6.min(area.height);
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let lines = vec![
        Line::from(Span::styled(body, style)),
        Line::from(""),
        Line::from(vec![
            Span::styled("y", p.accent()),
            Span::styled(": yes   any other key: no   Space/Esc: abort", p.text()),
        ]),
    ];
    f.render_widget(Clear, popup);
    f.render_widget(
        Paragraph::new(lines)
            .alignment(Alignment::Center)
            .wrap(Wrap { trim: true })
            .block(panel(title, p)),
        popup,
    );
}
