//! The main screen's layout. Wide terminals get every panel; at 80x24 the panels
//! collapse (the map goes first, then the chart, the search's detail and the long
//! telemetry);
//! below the minimum a message says how big the terminal must be, and the keys keep
//! working.

use super::app::App;
use super::preview::Rendered;
use super::styles::Palette;
use super::widgets;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Wrap};
use ratatui::Frame;

/// The smallest terminal the screen is laid out for.
pub(crate) const MIN_WIDTH: u16 = 80;
/// The smallest terminal the screen is laid out for.
pub(crate) const MIN_HEIGHT: u16 = 24;
/// From this size on, every panel is shown in full.
const FULL: (u16, u16) = (120, 36);
/// The E chart's fewest rows in the full layout.
const MIN_CHART: u16 = 6;
/// The map's fewest rows: below this it is dropped, before any other panel.
const MIN_MAP: u16 = 8;
/// The map's most rows.
const MAX_MAP: u16 = 20;

/// Draws everything; returns the preview's inner area (None when not shown).
pub fn draw(f: &mut Frame, app: &App, rendered: Option<&Rendered>, p: &Palette) -> Option<Rect> {
    let area = f.area();
    f.render_widget(Paragraph::new("").style(p.base()), area);
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        too_small(f, area, p);
        return None;
    }
    let rows = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(10),
        Constraint::Length(1),
    ])
    .split(area);
    widgets::status::draw(f, rows[0], app, p);
    widgets::footer::draw(f, rows[2], app, p);
    let full = area.width >= FULL.0 && area.height >= FULL.1;
    let preview = if let Some(review) = &app.review {
        widgets::review::draw(f, rows[1], app, review, rendered, p)
    } else if full {
        draw_full(f, rows[1], app, rendered, p)
    } else {
        draw_compact(f, rows[1], app, rendered, p)
    };
    if app.help {
        widgets::help::draw(f, area, app, p);
    }
    if let Some(d) = app.dialog {
        widgets::dialog::draw(f, area, d, p);
    }
    Some(preview)
}

fn draw_full(
    f: &mut Frame,
    area: Rect,
    app: &App,
    rendered: Option<&Rendered>,
    p: &Palette,
) -> Rect {
    let cols =
        Layout::horizontal([Constraint::Percentage(58), Constraint::Percentage(42)]).split(area);
    // The preview panel is as tall as the frame drawn at its width (cells are about twice
    // as tall as wide); telemetry and the log share what is left.
    let aspect = app.snap.frame.as_ref().map_or(16.0 / 9.0, |f| {
        f.1.width() as f64 / f.1.height().max(1) as f64
    });
    let want = (cols[0].width.saturating_sub(2) as f64 / aspect / 2.0).ceil() as u16 + 2;
    let telemetry_h = widgets::telemetry::full_height(app);
    let preview_h = want.clamp(10, area.height.saturating_sub(6 + telemetry_h));
    let left = Layout::vertical([
        Constraint::Length(preview_h),
        Constraint::Length(telemetry_h),
        Constraint::Min(4),
    ])
    .split(cols[0]);
    // The map takes what the chart can spare; below MIN_MAP rows it is left out.
    let map_h = cols[1]
        .height
        .saturating_sub(8 + 10 + MIN_CHART)
        .min(MAX_MAP);
    let map_h = if map_h >= MIN_MAP { map_h } else { 0 };
    let right = Layout::vertical([
        Constraint::Length(8),
        Constraint::Min(MIN_CHART),
        Constraint::Length(map_h),
        Constraint::Length(10),
    ])
    .split(cols[1]);
    let inner = widgets::preview::draw(f, left[0], app, rendered, p);
    widgets::telemetry::draw(f, left[1], app, p, false);
    widgets::log::draw(f, left[2], app, p);
    widgets::scores::gauges(f, right[0], app, p, false);
    widgets::scores::chart(f, right[1], app, p);
    if map_h > 0 {
        widgets::map::draw(f, right[2], app, p);
    }
    widgets::search::draw(f, right[3], app, p, false);
    inner
}

// The compact layout places the same panels as the full one, each in its own place: the
// draw calls are alike, the areas are not.
fn draw_compact(
    f: &mut Frame,
    area: Rect,
    app: &App,
    rendered: Option<&Rendered>,
    p: &Palette,
) -> Rect {
    let v = Layout::vertical([Constraint::Min(12), Constraint::Length(5)]).split(area);
    let top =
        Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).split(v[0]);
    let right = Layout::vertical([
        Constraint::Length(6),
        Constraint::Min(5),
        Constraint::Length(5),
    ])
    .split(top[1]);
    let inner = widgets::preview::draw(f, top[0], app, rendered, p);
    widgets::scores::gauges(f, right[0], app, p, true);
    widgets::search::draw(f, right[1], app, p, true);
    widgets::telemetry::draw(f, right[2], app, p, true);
    widgets::log::draw(f, v[1], app, p);
    inner
}

fn too_small(f: &mut Frame, area: Rect, p: &Palette) {
    let lines = vec![
        Line::from(Span::styled("Terminal too small", p.bad())),
        Line::from(Span::styled(
            format!(
                "{}x{} here; skyframe needs at least {MIN_WIDTH}x{MIN_HEIGHT}. Enlarge the window.",
                area.width, area.height
            ),
            p.text(),
        )),
        Line::from(Span::styled(
            "The flight goes on: Space/Esc aborts to hover, L lands, Q quits.",
            p.warn(),
        )),
    ];
    let y = area.height.saturating_sub(lines.len() as u16) / 2;
    let at = Rect {
        y: area.y + y,
        height: area.height - y,
        ..area
    };
    f.render_widget(
        Paragraph::new(lines)
            .alignment(Alignment::Center)
            .wrap(Wrap { trim: true }),
        at,
    );
}
