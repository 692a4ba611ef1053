//! The status bar: link and health, mode and phase, style, strategy, battery, time.

use super::super::app::App;
use super::super::styles::Palette;
use crate::drone::FlightState;
use crate::flight::Mode;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Whether telemetry counts as fresh, s.
const STALE_S: f64 = 1.0;

/// Draws the status bar into `area` (one row). When the row is short the least needed
/// parts go first: photos, the name, time, style and strategy, the profile; link, mode,
/// the vehicle's state and warnings stay.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette) {
    let s = &app.snap;
    let (link_style, link_word) = match &s.telemetry {
        Some(t) if t.health.since_telemetry_s <= STALE_S => (p.good(), "ok"),
        Some(_) => (p.bad(), "LOST"),
        None => (p.warn(), "waiting"),
    };
    let mode_style = match s.mode {
        Mode::Emergency => p.bad(),
        Mode::Auto => p.accent(),
        Mode::Disarmed | Mode::Armed => p.bar(),
        _ => p.good(),
    };
    // (priority: lower stays longer, spans)
    let mut parts: Vec<(u8, Vec<Span>)> = vec![
        (4, vec![Span::styled(" skyframe ", p.accent())]),
        (
            0,
            vec![
                Span::styled(s.link.clone(), p.bar()),
                Span::raw(" "),
                Span::styled(link_word, link_style),
            ],
        ),
        (
            0,
            vec![
                Span::styled(mode_name(s.mode), mode_style),
                Span::styled(format!(" · {}", s.phase.name()), p.bar()),
            ],
        ),
        (
            1,
            vec![Span::styled(
                vehicle_state(s.telemetry.as_ref().map(|t| t.state)),
                p.bar(),
            )],
        ),
        (
            3,
            vec![Span::styled(
                format!("{} · {}", s.style, s.strategy.name()),
                p.bar(),
            )],
        ),
    ];
    if !s.profile.is_empty() {
        // Before the style and strategy, at their priority: a notice outranks both.
        let at = parts.len() - 1;
        parts.insert(
            at,
            (
                3,
                vec![Span::styled(format!("profile {}", s.profile), p.bar())],
            ),
        );
    }
    if let Some(t) = &s.telemetry {
        let [warn, land] = s.battery_thresholds;
        let style = if t.battery <= land {
            p.bad()
        } else if t.battery <= warn {
            p.warn()
        } else {
            p.bar()
        };
        parts.push((
            1,
            vec![Span::styled(format!("bat {:.0}%", t.battery), style)],
        ));
    }
    let secs = s.flight_time_s.max(0.0) as u64;
    parts.push((
        4,
        vec![Span::styled(
            format!("T+{:02}:{:02}", secs / 60, secs % 60),
            p.bar(),
        )],
    ));
    parts.push((
        5,
        vec![Span::styled(format!("photos {}", s.photos), p.bar())],
    ));
    if s.recording.is_some() {
        parts.push((0, vec![Span::styled("● REC", p.bad())]));
    }
    if let Some(left) = s.operator_lost_landing_in {
        parts.push((
            0,
            vec![Span::styled(
                format!("OPERATOR LOST: landing in {left:.0} s"),
                p.bad(),
            )],
        ));
    } else if s.auto_queued {
        parts.push((
            0,
            vec![Span::styled("auto queued: starts at the hover", p.warn())],
        ));
    } else if let Some(n) = &app.notice {
        // Replaying, the notice is the player's line: it stays.
        let priority = if app.replay_footer.is_some() { 0 } else { 2 };
        parts.push((priority, vec![Span::styled(n.clone(), p.warn())]));
    }
    let width = |spans: &[Span]| {
        spans
            .iter()
            .map(|s| s.content.chars().count())
            .sum::<usize>()
            + 3
    };
    let mut budget = area.width as usize;
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|i| parts[*i].0);
    let mut keep = vec![false; parts.len()];
    for i in order {
        let w = width(&parts[i].1);
        if w <= budget {
            budget -= w;
            keep[i] = true;
        }
    }
    let mut spans = Vec::new();
    for (i, (_, part)) in parts.into_iter().enumerate() {
        if keep[i] {
            if !spans.is_empty() {
                spans.push(Span::styled(" │ ", p.bar()));
            }
            spans.extend(part);
        }
    }
    f.render_widget(Paragraph::new(Line::from(spans)).style(p.bar()), area);
}

/// What the vehicle itself reports it is doing (its telemetry), beside our mode.
pub(crate) fn vehicle_state(state: Option<FlightState>) -> &'static str {
    match state {
        None => "no telemetry",
        Some(FlightState::Landed) => "on the ground",
        Some(FlightState::TakingOff) => "taking off",
        Some(FlightState::Flying) => "flying",
        Some(FlightState::Landing) => "landing",
        Some(FlightState::Emergency) => "motors cut",
    }
}

/// The mode as the status bar shows it.
pub fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Disarmed => "DISARMED",
        Mode::Armed => "ARMED",
        Mode::TakingOff => "TAKING OFF",
        Mode::Manual => "MANUAL",
        Mode::Auto => "AUTO",
        Mode::Landing => "LANDING",
        Mode::Emergency => "EMERGENCY",
    }
}
