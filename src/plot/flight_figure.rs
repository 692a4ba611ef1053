//! `skyframe plot`: one trace as two panels against flight time: E and its three terms
//! with the tau line, then the four sticks (and the tilt, where there is one); both
//! marked where the search converged and where each photo was taken.

use super::canvas::{DrawError, Figure};
use super::series::{self, Chart, Panel};
use crate::flight::trace::{Trace, TraceLine};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The figure of one trace.
pub struct FlightFigure<'a> {
    trace: &'a Trace,
    title: String,
}

impl<'a> FlightFigure<'a> {
    /// The figure of `trace`, titled `title`.
    pub fn new(trace: &'a Trace, title: impl Into<String>) -> FlightFigure<'a> {
        FlightFigure {
            trace,
            title: title.into(),
        }
    }

    /// The lines drawn: those of auto view finding, or every line when there are none.
    fn shown(&self) -> Vec<&'a TraceLine> {
        let auto: Vec<&TraceLine> = self.trace.auto().collect();
        if auto.is_empty() {
            self.trace.lines.iter().collect()
        } else {
            auto
        }
    }

    /// The time axis: the shown lines' span (at least a second).
    fn span(lines: &[&TraceLine]) -> (f64, f64) {
        let t0 = lines.first().map_or(0.0, |l| l.t);
        let t1 = lines.last().map_or(1.0, |l| l.t).max(t0 + 1.0);
        (t0, t1)
    }

    fn marks<'c, DB: DrawingBackend + 'c>(
        &self,
        chart: &mut Chart<'c, DB>,
        span: (f64, f64),
        y: (f64, f64),
    ) -> Result<(), DrawError> {
        let inside = |ts: Vec<f64>| -> Vec<f64> {
            ts.into_iter()
                .filter(|t| (span.0..=span.1).contains(t))
                .collect()
        };
        let conv = inside(self.trace.convergences());
        series::marks(chart, &conv, y, series::CONVERGED, "converged")?;
        let caps = inside(self.trace.captures());
        series::marks(chart, &caps, y, series::CAPTURED, "photo")
    }

    fn score_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        lines: &[&TraceLine],
    ) -> Result<(), DrawError> {
        let span = Self::span(lines);
        let mut chart = series::panel(
            area,
            &Panel {
                caption: Some((&self.title, 20)),
                x: ("flight time, s", span),
                y: ("score", (0.0, 1.05)),
                whole_x: false,
            },
        )?;
        type Term = fn(&TraceLine) -> Option<f64>;
        let terms: [(&str, Term, RGBColor); 3] = [
            ("E_RT", |l| l.e_rt, series::FIRST),
            ("E_VB", |l| l.e_vb, series::SECOND),
            ("E_RS", |l| l.e_rs, series::THIRD),
        ];
        for (name, get, colour) in terms {
            let runs = series::runs(lines.iter().map(|l| (l.t, get(l))));
            if !runs.is_empty() {
                series::line(&mut chart, runs, colour, 1, name)?;
            }
        }
        let e = series::runs(lines.iter().map(|l| (l.t, Some(l.e))));
        series::line(&mut chart, e, series::E, 2, "E")?;
        if let Some(tau) = self.trace.tau() {
            series::tau_line(&mut chart, tau, span)?;
        }
        self.marks(&mut chart, span, (0.0, 1.05))?;
        series::legend(&mut chart, SeriesLabelPosition::LowerRight)
    }

    fn stick_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        lines: &[&TraceLine],
    ) -> Result<(), DrawError> {
        let span = Self::span(lines);
        let biggest = lines
            .iter()
            .flat_map(|l| {
                let s = l.stick;
                [
                    s.throttle,
                    s.roll,
                    s.yaw,
                    s.pitch,
                    tilt_share(l).unwrap_or(0.0),
                ]
            })
            .fold(0.0f64, |m, v| m.max(v.abs()));
        // The sticks' own scale, so that a search's small commands are seen.
        let top = (biggest * 1.15).clamp(0.02, 1.05);
        let mut chart = series::panel(
            area,
            &Panel {
                caption: None,
                x: ("flight time, s", span),
                y: ("stick (fraction of full)", (-top, top)),
                whole_x: false,
            },
        )?;
        type Axis = fn(&TraceLine) -> Option<f64>;
        let axes: [(&str, Axis, RGBColor); 5] = [
            ("throttle x_t", |l| Some(l.stick.throttle), series::FIRST),
            ("roll x_r", |l| Some(l.stick.roll), series::SECOND),
            ("yaw x_y", |l| Some(l.stick.yaw), series::THIRD),
            ("pitch x_p", |l| Some(l.stick.pitch), series::FOURTH),
            ("tilt (deg / 90)", tilt_share, series::FIFTH),
        ];
        for (name, get, colour) in axes {
            let runs = series::runs(lines.iter().map(|l| (l.t, get(l))));
            if !runs.is_empty() {
                series::line(&mut chart, runs, colour, 1, name)?;
            }
        }
        self.marks(&mut chart, span, (-top, top))?;
        series::legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

impl Figure for FlightFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1200, 860)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let lines = self.shown();
        let (top, bottom) = root.split_vertically(470);
        self.score_panel(&top, &lines)?;
        self.stick_panel(&bottom, &lines)
    }
}

/// The gimbal's pitch on the sticks' scale: degrees over 90 (straight down is -1).
fn tilt_share(l: &TraceLine) -> Option<f64> {
    l.tilt.map(|deg| deg / 90.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::render;
    use std::path::Path;

    fn trace(tilt: Option<f64>) -> Trace {
        let mut lines = vec![];
        for i in 0..30 {
            let t = i as f64 / 30.0;
            let text = format!(
                r#"{{"t":{t},"mode":"auto","phase":"searching","pose":[0,0,1.5,0],"stick":{{"throttle":0,"roll":0,"yaw":0.2,"pitch":0}},"E":0.5,"E_RT":0.4,"E_VB":null,"E_RS":0.6,"subjects":1,"tau":0.95,"step":{i}}}"#
            );
            let mut line: TraceLine = serde_json::from_str(&text).unwrap();
            line.tilt = tilt;
            lines.push(line);
        }
        Trace { lines }
    }

    #[test]
    fn the_tilt_is_drawn_where_the_trace_has_one_and_an_unscored_term_is_not() {
        let dir = tempfile::tempdir().unwrap();
        for (tilt, shown) in [(Some(-27.0), true), (None, false)] {
            let out = dir.path().join("f.svg");
            render(&FlightFigure::new(&trace(tilt), "t"), &out).unwrap();
            // The labels, with the white space plotters puts around them taken out.
            let svg: String = std::fs::read_to_string(Path::new(&out))
                .unwrap()
                .split_whitespace()
                .collect();
            assert_eq!(svg.contains(">tilt(deg/90)<"), shown, "tilt {tilt:?}");
            assert!(svg.contains(">E_RT<") && !svg.contains(">E_VB<"));
        }
    }
}
