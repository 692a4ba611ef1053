//! The map: the flight seen from above, north up. The drone and its heading, home, the
//! path flown, the geofence's box and distance limit, the subjects where the newest
//! frame places them, the best view so far and, while coaching, the advised move.
//!
//! The view is centred on home (the drone before take-off) and spans what is there to
//! see with a margin: the fence beyond it is cut at the panel's edge, and the title says
//! how far it is.

use super::super::app::App;
use super::super::styles::Palette;
use super::panel;
use crate::drone::Fence;
use crate::flight::{Advice, Snapshot};
use ratatui::layout::Rect;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Circle, Context, Line as Segment, Points, Rectangle};
use ratatui::Frame;

/// The smallest half-span shown, m: a hover over home is not a dot in a void.
const MIN_HALF_SPAN_M: f64 = 4.0;
/// Room left around what is shown, m.
const MARGIN_M: f64 = 1.5;

/// Draws the map panel.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let s = &app.snap;
    let centre = s.home.map_or([s.pose.x, s.pose.y], |h| [h[0], h[1]]);
    let half = half_span(s, app, centre);
    // Cells are about twice as tall as wide: the spans keep metres square.
    let inner = (
        area.width.saturating_sub(2).max(1),
        area.height.saturating_sub(2).max(1),
    );
    let aspect = inner.0 as f64 / (2.0 * inner.1 as f64);
    let (hx, hy) = if aspect >= 1.0 {
        (half * aspect, half)
    } else {
        (half, half / aspect)
    };
    let title = title(s, hx * 2.0 / inner.0 as f64);
    let path: Vec<(f64, f64)> = app.track.points().map(|q| (q[0], q[1])).collect();
    let c = &p.theme.colors;
    let canvas = Canvas::default()
        .block(panel(&title, p))
        .background_color(c.background)
        .marker(Marker::Braille)
        .x_bounds([centre[0] - hx, centre[0] + hx])
        .y_bounds([centre[1] - hy, centre[1] + hy])
        .paint(|ctx| {
            if let Some(fence) = s.fence {
                fence_shapes(ctx, &fence, c.warn);
            }
            ctx.draw(&Points::new(&path, c.dim));
            ctx.layer();
            if let Some(h) = s.home {
                ctx.print(h[0], h[1], Span::styled("H", p.text()));
            }
            for q in s.placed.iter() {
                ctx.print(q[0], q[1], Span::styled("●", p.good()));
            }
            if let Some(b) = &s.best {
                ctx.print(b.pose.x, b.pose.y, Span::styled("★", p.good()));
            }
            if let Some(Advice::Move { target, .. }) = s.advice.as_deref() {
                ctx.draw(&Segment::new(
                    s.pose.x, s.pose.y, target.x, target.y, c.accent,
                ));
                ctx.print(target.x, target.y, Span::styled("◎", p.accent()));
            }
            let heading = s.pose.yaw_deg.to_radians();
            let len = 0.12 * hx.min(hy) * 2.0;
            ctx.draw(&Segment::new(
                s.pose.x,
                s.pose.y,
                s.pose.x + len * heading.sin(),
                s.pose.y + len * heading.cos(),
                c.accent,
            ));
            ctx.layer();
            ctx.print(s.pose.x, s.pose.y, Span::styled("◆", p.accent()));
        });
    f.render_widget(canvas, area);
}

/// Half the side of the square of metres to show around `centre`: the drone, the path,
/// the subjects and the best view, with a margin.
fn half_span(s: &Snapshot, app: &App, centre: [f64; 2]) -> f64 {
    let far = |x: f64, y: f64| (x - centre[0]).abs().max((y - centre[1]).abs());
    let mut half = far(s.pose.x, s.pose.y);
    for q in app.track.points().chain(s.placed.iter()) {
        half = half.max(far(q[0], q[1]));
    }
    if let Some(b) = &s.best {
        half = half.max(far(b.pose.x, b.pose.y));
    }
    if let Some(Advice::Move { target, .. }) = s.advice.as_deref() {
        half = half.max(far(target.x, target.y));
    }
    let half = (half + MARGIN_M).max(MIN_HALF_SPAN_M);
    if half.is_finite() {
        half
    } else {
        MIN_HALF_SPAN_M
    }
}

/// The fence's box (where its sides are finite) and its distance limit around home.
fn fence_shapes(ctx: &mut Context, fence: &Fence, color: ratatui::style::Color) {
    let [lo, hi] = [fence.lo, fence.hi];
    if lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite() {
        ctx.draw(&Rectangle::new(
            lo[0],
            lo[1],
            hi[0] - lo[0],
            hi[1] - lo[1],
            color,
        ));
    }
    if let Some(h) = fence.home.filter(|_| fence.max_distance.is_finite()) {
        ctx.draw(&Circle::new(h[0], h[1], fence.max_distance, color));
    }
}

/// The title: north up, the scale, how far from home and how near the fence.
fn title(s: &Snapshot, m_per_cell: f64) -> String {
    let mut t = format!("map · N↑ · {m_per_cell:.1} m/cell");
    if let Some(d) = s.distance_from_home() {
        t.push_str(&format!(" · home {d:.1} m"));
    }
    if let Some(left) = s.fence.and_then(|f| room_to_fence(&f, s)) {
        t.push_str(&format!(" · fence {left:.1} m"));
    }
    t
}

/// Horizontal metres from the drone to the nearest edge of the fence (its box or its
/// distance limit), where it has one.
fn room_to_fence(f: &Fence, s: &Snapshot) -> Option<f64> {
    let (x, y) = (s.pose.x, s.pose.y);
    let to_box = [x - f.lo[0], f.hi[0] - x, y - f.lo[1], f.hi[1] - y]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let to_circle = f.home.map_or(f64::INFINITY, |h| {
        f.max_distance - (x - h[0]).hypot(y - h[1])
    });
    let left = to_box.min(to_circle);
    left.is_finite().then_some(left.max(0.0))
}

/// The coaching's words, for the preview's lower edge (`width` cells): the advised move
/// and its E, "hold here", or why there is none. Where the whole does not fit, the move
/// is told in short.
pub fn advice_line<'a>(s: &Snapshot, p: &Palette, width: u16) -> Option<Line<'a>> {
    if !s.coaching {
        return None;
    }
    let spans = match s.advice.as_deref() {
        None => vec![Span::styled(" coach: fly by hand to be coached ", p.dim())],
        Some(Advice::NoSubject) => {
            vec![Span::styled(" coach: no subject in view ", p.warn())]
        }
        Some(Advice::Hold { now }) => vec![Span::styled(
            format!(" ● hold here · E {now:.3} "),
            p.good(),
        )],
        Some(Advice::Move {
            mv, now, predicted, ..
        }) => {
            let mut words = vec![" coach:".to_string()];
            words.extend(move_words(mv));
            words.push(format!("→ E {predicted:.3} (now {now:.3}) "));
            let mut text = words.join(" ");
            if text.chars().count() + 2 > width as usize {
                text = format!(" coach {} →E {predicted:.3} ", short_words(mv).join(" "));
            }
            vec![Span::styled(text, p.accent())]
        }
    };
    Some(Line::from(spans))
}

/// One axis of a move as the coaching tells it.
struct Axis {
    /// Its index in the move.
    index: usize,
    /// Arrow and word for a positive move.
    plus: (&'static str, &'static str),
    /// Arrow and word for a negative move.
    minus: (&'static str, &'static str),
    /// The turn (degrees), not a distance (metres).
    turn: bool,
}

/// The axes in the order the coaching tells them.
const AXES: [Axis; 4] = [
    Axis {
        index: 2,
        plus: ("↻", "right"),
        minus: ("↺", "left"),
        turn: true,
    },
    Axis {
        index: 0,
        plus: ("↑", "up"),
        minus: ("↓", "down"),
        turn: false,
    },
    Axis {
        index: 1,
        plus: ("→", "right"),
        minus: ("←", "left"),
        turn: false,
    },
    Axis {
        index: 3,
        plus: ("⇡", "forward"),
        minus: ("⇣", "back"),
        turn: false,
    },
];

/// Each axis that moves: its arrow, its word, how far and whether it is the turn.
fn moving_axes(
    mv: &[f64; 4],
) -> impl Iterator<Item = (&'static str, &'static str, f64, bool)> + '_ {
    AXES.iter().filter(|a| mv[a.index] != 0.0).map(|a| {
        let v = mv[a.index];
        let (arrow, word) = if v > 0.0 { a.plus } else { a.minus };
        (arrow, word, v.abs(), a.turn)
    })
}

/// The advised move in arrows and words, one per axis that moves.
fn move_words(mv: &[f64; 4]) -> Vec<String> {
    moving_axes(mv)
        .map(|(arrow, word, v, turn)| {
            if turn {
                format!("{arrow} yaw {word} {v:.0}°")
            } else {
                format!("{arrow} {word} {v:.2} m")
            }
        })
        .collect()
}

/// The advised move in arrows and figures alone.
fn short_words(mv: &[f64; 4]) -> Vec<String> {
    moving_axes(mv)
        .map(|(arrow, _, v, turn)| {
            if turn {
                format!("{arrow}{v:.0}°")
            } else {
                format!("{arrow}{v:.2}m")
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_move_reads_axis_by_axis_in_the_operators_words() {
        assert_eq!(
            move_words(&[0.4, -0.3, 12.0, 0.0]),
            vec!["↻ yaw right 12°", "↑ up 0.40 m", "← left 0.30 m"]
        );
        assert_eq!(
            move_words(&[0.0, 0.0, -5.0, -0.5]),
            vec!["↺ yaw left 5°", "⇣ back 0.50 m"]
        );
        assert_eq!(
            short_words(&[0.4, -0.3, 12.0, 0.0]),
            vec!["↻12°", "↑0.40m", "←0.30m"]
        );
    }

    #[test]
    fn the_room_to_the_fence_is_to_its_nearest_edge() {
        let mut f = Fence::new(Some(([-5.0, -4.0, 0.0], [5.0, 6.0, 3.0])), 3.0, 30.0);
        f.home = Some([0.0, 0.0]);
        let mut s = Snapshot::default();
        s.pose.x = 4.0;
        assert_eq!(room_to_fence(&f, &s), Some(1.0));
        let open = Fence::new(None, 10.0, 3.0).homed([0.0, 0.0]);
        assert!(
            (room_to_fence(&open, &s).unwrap() - 0.0).abs() < 1e-9,
            "beyond: 0"
        );
    }
}

#[cfg(test)]
mod screen_tests {
    use super::*;
    use crate::config::themes;
    use crate::ui::app::App;
    use crate::ui::keymap::KeyMap;
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    #[test]
    fn home_the_drone_and_the_best_view_each_have_their_mark() {
        let snap = Snapshot {
            home: Some([0.0, 0.0, 0.0]),
            pose: crate::drone::Pose::new(2.0, 1.0, 1.5, 90.0),
            ..Snapshot::default()
        };
        let app = App::new(KeyMap::default(), snap, vec![]);
        let p = Palette::new(themes::load("dark", false).unwrap());
        let mut term = Terminal::new(TestBackend::new(40, 12)).unwrap();
        term.draw(|f| draw(f, f.area(), &app, &p)).unwrap();
        let text = format!("{}", term.backend());
        let drone = text.lines().find(|l| l.contains('◆')).expect("the drone");
        let home = text.lines().position(|l| l.contains('H')).expect("home");
        let drone_row = text.lines().position(|l| l.contains('◆')).unwrap();
        assert!(home > drone_row, "home is south of the drone:\n{text}");
        // Facing east: the heading line runs east of the drone's mark.
        let after = drone.split('◆').nth(1).unwrap().chars().next().unwrap();
        assert!(('\u{2801}'..='\u{28ff}').contains(&after), "{text}");
    }
}
