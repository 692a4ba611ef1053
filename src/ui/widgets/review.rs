//! The photo review's panels: the list of photos, newest first, and the selected one
//! with its scores and what took it, drawn in the preview mode of the flight screen.

use super::super::app::App;
use super::super::preview::{Content, Rendered};
use super::super::review::Review;
use super::super::styles::Palette;
use super::panel;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Draws the review over `area`; returns the area the selected photo is drawn in.
pub fn draw(
    f: &mut Frame,
    area: Rect,
    app: &App,
    review: &Review,
    rendered: Option<&Rendered>,
    p: &Palette,
) -> Rect {
    let cols = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(50), Constraint::Percentage(50)])
        .split(area);
    list(f, cols[0], review, p);
    let right = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Min(6), Constraint::Length(7)])
        .split(cols[1]);
    let inner = photo(f, right[0], app, review, rendered, p);
    details(f, right[1], review, p);
    inner
}

fn term(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

/// A term in two decimals, for the list's narrow columns.
fn short(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.2}"))
}

fn list(f: &mut Frame, area: Rect, review: &Review, p: &Palette) {
    let title = format!(
        "Photos · {} this flight, {} in all",
        review.taken_now(),
        review.photos.len()
    );
    let rows = area.height.saturating_sub(3) as usize;
    // Keep the selection in view: the page it is on.
    let first = (review.selected / rows.max(1)) * rows.max(1);
    // Every column where the panel is wide enough, else the time, E and the style.
    let wide = area.width.saturating_sub(2) >= 76;
    let head = if wide {
        "  time (UTC)          E     E_RT E_VB E_RS style          strategy detector"
    } else {
        "  time (UTC)          E     style"
    };
    let mut lines = vec![Line::from(Span::styled(head, p.dim()))];
    if review.photos.is_empty() {
        lines.push(Line::from(Span::styled(
            format!("no photos in {} yet (c takes one)", review.dir.display()),
            p.dim(),
        )));
    }
    for (i, ph) in review.photos.iter().enumerate().skip(first).take(rows) {
        let mark = if review.this_flight(ph) { "●" } else { " " };
        let text = if wide {
            format!(
                "{mark} {:<19} {:.3} {:>4} {:>4} {:>4} {:<14} {:<8} {}",
                ph.time,
                ph.score.e,
                short(ph.score.e_rt),
                short(ph.score.e_vb),
                short(ph.score.e_rs),
                ph.style,
                ph.strategy.as_deref().unwrap_or("-"),
                ph.detector.as_deref().unwrap_or("-"),
            )
        } else {
            format!("{mark} {:<19} {:.3} {}", ph.time, ph.score.e, ph.style)
        };
        let style = if i == review.selected {
            p.accent().add_modifier(ratatui::style::Modifier::REVERSED)
        } else {
            p.text()
        };
        lines.push(Line::from(Span::styled(text, style)));
    }
    f.render_widget(Paragraph::new(lines).block(panel(&title, p)), area);
}

// Its parameters are `draw`'s: the panels take the same frame, state and palette.
fn photo(
    f: &mut Frame,
    area: Rect,
    app: &App,
    review: &Review,
    rendered: Option<&Rendered>,
    p: &Palette,
) -> Rect {
    let name = review
        .current()
        .and_then(|ph| ph.photo.file_name())
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let title = format!("Photo · {} · {name}", app.preview.name());
    let block = panel(&title, p);
    let inner = block.inner(area);
    f.render_widget(block, area);
    // A terminal picture is drawn over text cells: not under the help or a dialog.
    let covered = (app.help || app.dialog.is_some()) && app.preview.graphics();
    let usable = rendered
        .filter(|r| r.frame == review.frame_key() && r.mode == app.preview)
        .filter(|_| review.image().is_some() && !covered);
    match usable {
        Some(r) => {
            let at = Rect {
                width: inner.width.min(r.cols),
                height: inner.height.min(r.rows),
                ..inner
            };
            match &r.content {
                Content::Text(lines) => {
                    f.render_widget(Paragraph::new(lines.clone()).style(p.text()), at)
                }
                Content::Image(proto) => f.render_widget(ratatui_image::Image::new(proto), at),
            }
        }
        None => {
            let why = match (&review.problem, review.current()) {
                (Some(problem), _) => problem.clone(),
                (None, None) => "nothing to show".into(),
                (None, Some(_)) => "drawing…".into(),
            };
            f.render_widget(
                Paragraph::new(Line::from(Span::styled(why, p.dim())))
                    .wrap(ratatui::widgets::Wrap { trim: true }),
                inner,
            );
        }
    }
    inner
}

fn details(f: &mut Frame, area: Rect, review: &Review, p: &Palette) {
    let lines = match review.current() {
        None => vec![],
        Some(ph) => {
            let s = &ph.score;
            let flown = ph
                .flight_time_s
                .map_or(String::new(), |t| format!(" · T+{t:.1} s"));
            vec![
                Line::from(vec![
                    Span::styled("E ", p.dim()),
                    Span::styled(format!("{:.3}", s.e), p.good()),
                    Span::styled(
                        format!(
                            "   E_RT {} (point {}, line {})   E_VB {}   E_RS {}",
                            term(s.e_rt),
                            term(s.e_point),
                            term(s.e_line),
                            term(s.e_vb),
                            term(s.e_rs)
                        ),
                        p.text(),
                    ),
                ]),
                Line::from(Span::styled(
                    format!(
                        "style {} · strategy {} · detector {}",
                        ph.style,
                        ph.strategy.as_deref().unwrap_or("- (kept from a video)"),
                        ph.detector.as_deref().unwrap_or("-")
                    ),
                    p.text(),
                )),
                Line::from(Span::styled(
                    format!(
                        "{} UTC · {}{flown}",
                        ph.time,
                        ph.source.as_deref().unwrap_or("-")
                    ),
                    p.text(),
                )),
                Line::from(Span::styled(ph.photo.display().to_string(), p.dim())),
            ]
        }
    };
    f.render_widget(
        Paragraph::new(lines)
            .wrap(ratatui::widgets::Wrap { trim: true })
            .block(panel("Selected", p)),
        area,
    );
}
