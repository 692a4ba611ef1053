//! `skyframe plot`: one trace as two panels against flight time: E and its three terms
//! with the tau line, then the four sticks (and the tilt, where there is one); both
//! marked where the search converged and where each photo was taken.

use super::canvas::Figure;
use super::series::{self, failed, text, Chart};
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
    ) -> Result<(), String> {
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
    ) -> Result<(), String> {
        let span = Self::span(lines);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, text(20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(span.0..span.1, 0.0..1.05)
            .map_err(failed)?;
        chart
            .configure_mesh()
            .x_desc("flight time, s")
            .y_desc("score")
            .label_style(text(13))
            .axis_desc_style(text(15))
            .light_line_style(WHITE)
            .draw()
            .map_err(failed)?;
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
    ) -> Result<(), String> {
        let span = Self::span(lines);
        let biggest = lines
            .iter()
            .flat_map(|l| {
                let s = l.stick;
                [s.throttle, s.roll, s.yaw, s.pitch, l.tilt.unwrap_or(0.0)]
            })
            .fold(0.0f64, |m, v| m.max(v.abs()));
        // The sticks' own scale, so that a search's small commands are seen.
        let top = (biggest * 1.15).clamp(0.02, 1.05);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(span.0..span.1, -top..top)
            .map_err(failed)?;
        chart
            .configure_mesh()
            .x_desc("flight time, s")
            .y_desc("stick (fraction of full)")
            .label_style(text(13))
            .axis_desc_style(text(15))
            .light_line_style(WHITE)
            .draw()
            .map_err(failed)?;
        type Axis = fn(&TraceLine) -> Option<f64>;
        let axes: [(&str, Axis, RGBColor); 5] = [
            ("throttle x_t", |l| Some(l.stick.throttle), series::FIRST),
            ("roll x_r", |l| Some(l.stick.roll), series::SECOND),
            ("yaw x_y", |l| Some(l.stick.yaw), series::THIRD),
            ("pitch x_p", |l| Some(l.stick.pitch), series::FOURTH),
            ("tilt", |l| l.tilt, series::FIFTH),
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let lines = self.shown();
        let (top, bottom) = root.split_vertically(470);
        self.score_panel(&top, &lines)?;
        self.stick_panel(&bottom, &lines)
    }
}
