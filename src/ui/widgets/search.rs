//! The search: the strategy's state. Sticks x_t, x_r, x_y, x_p as bars; the paper's
//! lambdas against delta; the simplex's vertices with their E; the best E and its pose.

use super::super::app::App;
use super::super::styles::Palette;
use super::{panel, signed_bar};
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Draws the search panel; `compact` keeps the operation, sticks and best only.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette, compact: bool) {
    let s = &app.snap;
    let d = &s.display;
    let inner_w = area.width.saturating_sub(2) as usize;
    let mut lines = vec![Line::from(vec![
        Span::styled(format!("{} ", s.strategy.name()), p.accent()),
        Span::styled(format!("{} · ", s.phase.name()), p.text()),
        Span::styled(
            if d.operation.is_empty() {
                "-".to_string()
            } else {
                d.operation.clone()
            },
            p.text(),
        ),
        Span::styled(format!("  it {}", d.iteration), p.dim()),
    ])];
    let bar_w = if compact { 7 } else { 15 };
    let stick = [
        ("x_t", s.stick.throttle),
        ("x_r", s.stick.roll),
        ("x_y", s.stick.yaw),
        ("x_p", s.stick.pitch),
    ];
    let per_line = if inner_w >= 4 * (bar_w + 11) { 4 } else { 2 };
    for chunk in stick.chunks(per_line) {
        let mut spans = Vec::new();
        for (name, v) in chunk {
            spans.push(Span::styled(format!("{name} "), p.dim()));
            spans.push(Span::styled(signed_bar(*v, bar_w), p.accent()));
            spans.push(Span::styled(format!(" {v:+.2}  "), p.text()));
        }
        lines.push(Line::from(spans));
    }
    if let Some(t) = s.tilt {
        lines.push(tilt_line(t, p));
    }
    if let Some((e, pose)) = d.best {
        lines.push(Line::from(vec![
            Span::styled("best ", p.dim()),
            Span::styled(format!("E {e:.3}"), p.good()),
            Span::styled(
                format!(
                    " at ({:.1}, {:.1}, {:.1}) {:.0}°",
                    pose.x, pose.y, pose.z, pose.yaw_deg
                ),
                p.text(),
            ),
        ]));
    }
    if !compact {
        if let Some(l) = d.lambdas {
            let mut spans = vec![Span::styled("λ ", p.dim())];
            for (i, v) in l.iter().enumerate() {
                let style = if v.abs() < 0.1 { p.good() } else { p.warn() };
                spans.push(Span::styled(format!("{}:{v:+.2} ", i + 1), style));
            }
            lines.push(Line::from(spans));
        }
        if let Some((m, e)) = d.plan {
            lines.push(Line::from(vec![
                Span::styled("plan ", p.dim()),
                Span::styled(
                    format!(
                        "dz {:+.2} m  lat {:+.2} m  yaw {:+.0}°  fwd {:+.2} m → E {e:.3}",
                        m[0], m[1], m[2], m[3]
                    ),
                    p.text(),
                ),
            ]));
        }
        for (i, (v, e)) in d.vertices.iter().enumerate() {
            lines.push(Line::from(vec![
                Span::styled(format!("v{i} "), p.dim()),
                Span::styled(
                    format!(
                        "dz {:+.2} lat {:+.2} yaw {:+.0} fwd {:+.2}  ",
                        v[0], v[1], v[2], v[3]
                    ),
                    p.text(),
                ),
                Span::styled(
                    e.map_or("E  -".to_string(), |e| format!("E {e:.3}")),
                    p.accent(),
                ),
            ]));
        }
    }
    f.render_widget(Paragraph::new(lines).block(panel("Search", p)), area);
}

/// The gimbal's tilt: asked and reported, or that it does not answer.
fn tilt_line(t: crate::flight::TiltShown, p: &Palette) -> Line<'static> {
    let deg = |d: Option<f64>| d.map_or("-".to_string(), |d| format!("{d:+.1}°"));
    let mut spans = vec![
        Span::styled("tilt ", p.dim()),
        Span::styled(format!("asked {} ", deg(t.asked_deg)), p.text()),
        Span::styled(format!("at {}", deg(t.pitch_deg)), p.accent()),
    ];
    if !t.answering {
        spans.push(Span::styled(
            "  gimbal not answering: throttle only",
            p.warn(),
        ));
    }
    Line::from(spans)
}
