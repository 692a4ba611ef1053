//! Telemetry: altitude, attitude, velocities, battery, distance from home, link health.

use super::super::app::App;
use super::super::styles::Palette;
use super::panel;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::Frame;

/// Draws the telemetry panel; `compact` packs it into fewer lines.
pub fn draw(f: &mut Frame, area: Rect, app: &App, p: &Palette, compact: bool) {
    let s = &app.snap;
    let label = |t: &'static str| Span::styled(t, p.dim());
    let val = |t: String| Span::styled(t, p.text());
    let lines: Vec<Line> = match &s.telemetry {
        None => vec![Line::from(Span::styled("no telemetry yet", p.warn()))],
        Some(t) => {
            let v = t.velocity;
            let h = &t.health;
            let home = s
                .distance_from_home()
                .map_or("-".into(), |d| format!("{d:.1} m"));
            let left = s.battery_left_s.map(time_left);
            let rtt = h.rtt_ms.map_or("-".into(), |r| format!("{r:.0} ms"));
            let link_style = if h.since_telemetry_s > 1.0 {
                p.bad()
            } else {
                p.text()
            };
            // Senders other than the drone, ignored: another station, or worse.
            let others = if h.foreign > 0 {
                format!("  others {}", h.foreign)
            } else {
                String::new()
            };
            let link = Span::styled(
                format!(
                    "rtt {rtt}  loss {:.1}%  {:.0} fps  age {:.1} s{others}",
                    h.loss * 100.0,
                    h.fps,
                    h.since_telemetry_s
                ),
                link_style,
            );
            if compact {
                vec![
                    Line::from(vec![
                        label("alt "),
                        val(format!("{:.2} m  ", t.altitude)),
                        label("hdg "),
                        val(format!("{:.0}°  ", t.yaw_deg)),
                        label("home "),
                        val(home),
                    ]),
                    Line::from(vec![
                        label("v "),
                        val(format!("{:+.1} {:+.1} {:+.1} m/s  ", v[0], v[1], v[2])),
                        label("bat "),
                        val(format!("{:.0}%", t.battery)),
                        val(left.as_ref().map_or(String::new(), |l| format!(" ~{l}"))),
                    ]),
                    Line::from(link),
                ]
            } else {
                vec![
                    Line::from(vec![
                        label("altitude  "),
                        val(format!("{:.2} m", t.altitude)),
                    ]),
                    Line::from(vec![
                        label("attitude  "),
                        val(format!(
                            "roll {:+.1}°  pitch {:+.1}°  yaw {:.1}°",
                            t.roll_deg, t.pitch_deg, t.yaw_deg
                        )),
                    ]),
                    Line::from(vec![
                        label("velocity  "),
                        val(format!(
                            "E {:+.2}  N {:+.2}  U {:+.2} m/s",
                            v[0], v[1], v[2]
                        )),
                    ]),
                    Line::from(vec![
                        label("battery   "),
                        val(format!("{:.0} %", t.battery)),
                        val(left.as_ref().map_or(String::new(), |l| {
                            format!("  ~{l} to {:.0} %", s.battery_thresholds[1])
                        })),
                    ]),
                    Line::from(vec![label("from home "), val(home)]),
                    Line::from(vec![label("link      "), link]),
                ]
                .into_iter()
                .chain(vehicle_line(t).map(|v| Line::from(vec![label("vehicle   "), val(v)])))
                .collect()
            }
        }
    };
    f.render_widget(Paragraph::new(lines).block(panel("Telemetry", p)), area);
}

/// What the vehicle says of itself, where it does (MAVLink): its own flight mode, its
/// satellite fix and count, and its position.
pub(crate) fn vehicle_line(t: &crate::drone::Telemetry) -> Option<String> {
    let v = t.vehicle?;
    let mut parts = Vec::new();
    if let Some(m) = v.mode {
        parts.push(m.as_str().to_string());
    }
    match (v.fix, v.satellites) {
        (Some(fix), Some(n)) => parts.push(format!("{}, {n} sats", fix.name())),
        (Some(fix), None) => parts.push(fix.name().to_string()),
        (None, _) => {}
    }
    if let Some(g) = t.gps {
        let (ns, ew) = (
            if g.lat_deg >= 0.0 { 'N' } else { 'S' },
            if g.lon_deg >= 0.0 { 'E' } else { 'W' },
        );
        parts.push(format!(
            "{:.5}{ns} {:.5}{ew}",
            g.lat_deg.abs(),
            g.lon_deg.abs()
        ));
    }
    if let Some(g) = v.gimbal {
        let at = g
            .pitch_deg
            .map_or("pitch ?".to_string(), |p| format!("{p:+.0}°"));
        let whose = match (g.ours, g.controlled) {
            (true, _) => " ours",
            (false, true) => " held by another station",
            (false, false) => "",
        };
        parts.push(format!(
            "gimbal {at} of {:+.0}..{:+.0}°{whose}",
            g.pitch_min_deg, g.pitch_max_deg
        ));
    }
    if v.camera.is_some() {
        parts.push("camera".to_string());
    }
    (!parts.is_empty()).then(|| parts.join(" · "))
}

/// The panel's height in the full layout: one row more for the vehicle's own report.
pub(crate) fn full_height(app: &App) -> u16 {
    let has_vehicle = app.snap.telemetry.as_ref().and_then(vehicle_line).is_some();
    if has_vehicle {
        9
    } else {
        8
    }
}

/// A flight time left, as the panel writes it: minutes from two minutes up, else seconds.
pub(crate) fn time_left(s: f64) -> String {
    if s >= 120.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.0} s", s.max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::{time_left, vehicle_line};
    use crate::drone::{GeoFix, GpsFix, ModeName, Telemetry, VehicleReport};

    #[test]
    fn the_vehicle_line_gives_its_mode_fix_satellites_and_position() {
        let mut t = Telemetry {
            gps: Some(GeoFix {
                lat_deg: 47.397742,
                lon_deg: -8.545594,
                alt_m: 488.0,
            }),
            vehicle: Some(VehicleReport {
                mode: Some(ModeName::new("OFFBOARD")),
                fix: Some(GpsFix::Fix3d),
                satellites: Some(14),
                ..Default::default()
            }),
            t: 3.0,
            state: crate::drone::FlightState::Flying,
            altitude: 1.5,
            roll_deg: 0.0,
            pitch_deg: 0.0,
            yaw_deg: 10.0,
            velocity: [0.0; 3],
            battery: 90.0,
            position: None,
            health: Default::default(),
        };
        assert_eq!(
            vehicle_line(&t).as_deref(),
            Some("OFFBOARD · 3D fix, 14 sats · 47.39774N 8.54559W")
        );
        let report = t.vehicle.as_mut().unwrap();
        report.gimbal = Some(crate::drone::GimbalReport {
            pitch_deg: Some(-30.4),
            yaw_deg: Some(0.0),
            pitch_min_deg: -90.0,
            pitch_max_deg: 30.0,
            ours: false,
            controlled: true,
            attitude_age_s: Some(0.1),
        });
        report.camera = Some(100);
        assert_eq!(
            vehicle_line(&t).as_deref(),
            Some("OFFBOARD · 3D fix, 14 sats · 47.39774N 8.54559W · gimbal -30° of -90..+30° held by another station · camera")
        );
        t.vehicle = None;
        assert_eq!(
            vehicle_line(&t),
            None,
            "a Tello or the simulator says nothing"
        );
    }

    #[test]
    fn time_left_is_in_minutes_from_two_minutes_up() {
        assert_eq!(time_left(610.0), "10 min");
        assert_eq!(time_left(119.4), "119 s");
        assert_eq!(time_left(-3.0), "0 s");
    }
}
