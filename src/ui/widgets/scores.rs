//! The scores: E, E_RT (E_point, E_line), E_VB, E_RS as gauges with numbers, and the
//! chart of E over time against tau (the paper's Fig. 6d).

use super::super::app::{App, HISTORY_S};
use super::super::styles::Palette;
use super::{bar, num, panel};
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph};
use ratatui::Frame;

/// Draws the gauges; `compact` leaves out E_point and E_line.
pub(crate) fn gauges(f: &mut Frame, area: Rect, app: &App, p: &Palette, compact: bool) {
    let s = &app.snap.score;
    let inner_w = area.width.saturating_sub(2) as usize;
    let bar_w = inner_w.saturating_sub(14).max(4);
    let e_style = if app.snap.layout.is_none() {
        p.dim()
    } else if s.e >= app.snap.tau {
        p.good()
    } else {
        p.accent()
    };
    let row = |name: &'static str, v: Option<f64>, style: Style| {
        Line::from(vec![
            Span::styled(format!("{name:<8}"), p.dim()),
            Span::styled(format!("{} ", num(v)), style),
            Span::styled(bar(v.unwrap_or(0.0), bar_w), style),
        ])
    };
    let e = app.snap.layout.as_ref().map(|_| s.e);
    let mut lines = vec![row("E", e, e_style), row("E_RT", s.e_rt, p.text())];
    if !compact {
        lines.push(row("  point", s.e_point, p.dim()));
        lines.push(row("  line", s.e_line, p.dim()));
    }
    lines.push(row("E_VB", s.e_vb, p.text()));
    lines.push(row("E_RS", s.e_rs, p.text()));
    let subjects = app.snap.layout.as_ref().map_or(0, |l| l.subjects.len());
    let lines_n = app.snap.layout.as_ref().map_or(0, |l| l.lines.len());
    let by = app
        .snap
        .detector
        .map_or(String::new(), |d| format!(" · {}", d.name()));
    let title = format!(
        "Scores{by} · {subjects} subj · {lines_n} lines · tau {:.2}",
        app.snap.tau
    );
    f.render_widget(Paragraph::new(lines).block(panel(&title, p)), area);
}

/// Draws the chart of E over the last minute with the tau line.
pub fn chart(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let t1 = app.snap.t.max(1.0);
    let t0 = (t1 - HISTORY_S).max(0.0);
    let points: Vec<(f64, f64)> = app.history.iter().copied().collect();
    let tau = [(t0, app.snap.tau), (t1, app.snap.tau)];
    let mut data = vec![
        Dataset::default()
            .name("tau")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(p.warn())
            .data(&tau),
        Dataset::default()
            .name("E")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(p.accent())
            .data(&points),
    ];
    // Replaying: the flight's own scores too, as dots under today's line.
    let replaying = !app.recorded_history.is_empty();
    if replaying {
        data.insert(
            1,
            Dataset::default()
                .name("recorded")
                .marker(Marker::Dot)
                .graph_type(GraphType::Scatter)
                .style(p.dim())
                .data(&app.recorded_history),
        );
    }
    let title = if replaying {
        "E over time · today's line, recorded dots · tau line"
    } else {
        "E over time · tau line"
    };
    let chart = Chart::new(data)
        .legend_position(None)
        .block(panel(title, p))
        .style(p.base())
        .x_axis(
            Axis::default()
                .bounds([t0, t1])
                .style(p.dim())
                .labels([format!("{t0:.0} s"), format!("{t1:.0} s")]),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, 1.0])
                .style(p.dim())
                .labels(["0", "0.5", "1"]),
        );
    f.render_widget(chart, area);
}
