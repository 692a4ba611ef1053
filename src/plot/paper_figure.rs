//! `bench paper --plots`: one flight in the paper's layout, against the strategy's step
//! (its iteration: a frame for Algorithm 1 and paper-tuned, a flown and measured step for
//! `paper`, a plan for the servo): E as in Fig. 6(d), with tau and the photos marked, and
//! the yaw stick x_y as in Fig. 5.

use super::canvas::{DrawError, Figure, PlotError};
use super::series::{self, failed, text, Panel};
use crate::flight::trace::Trace;
use crate::flight::{EventKind, Phase};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One step of a search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// E at the step's end.
    pub e: f64,
    /// The yaw stick the step began with.
    pub x_y: f64,
}

/// The figure of one flight's steps.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperFigure {
    /// Every step of auto view finding, numbered from 1 in order (a search that starts
    /// again goes on counting).
    pub steps: Vec<Step>,
    /// The steps at which a photo was taken.
    pub photos: Vec<usize>,
    /// tau.
    pub tau: f64,
    title: String,
}

impl PaperFigure {
    /// The steps of `trace`'s auto view finding: a new step wherever the strategy's
    /// iteration count changes, and wherever a search (re)starts. A trace without steps
    /// (written before they were recorded) or without auto view finding is refused.
    pub fn of(trace: &Trace, title: impl Into<String>) -> Result<PaperFigure, PlotError> {
        let tau = trace.tau().ok_or(PlotError::NoSteps)?;
        let mut steps: Vec<Step> = vec![];
        let mut photos = vec![];
        let mut last: Option<u32> = None;
        let mut phase = Phase::Idle;
        for l in trace.auto() {
            let restarted = l.phase == Phase::Searching && phase != Phase::Searching;
            phase = l.phase;
            if l.step != last || restarted || steps.is_empty() {
                steps.push(Step {
                    e: l.e,
                    x_y: l.stick.yaw,
                });
                last = l.step;
            }
            let now = steps.last_mut().expect("a step is open");
            now.e = l.e;
            if l.events.contains(&EventKind::Captured) {
                photos.push(steps.len());
            }
        }
        if steps.is_empty() {
            return Err(PlotError::NoSearch);
        }
        Ok(PaperFigure {
            steps,
            photos,
            tau,
            title: title.into(),
        })
    }
}

/// Most steps that are drawn each with a dot (beyond it the line alone reads better).
const DOTS_UP_TO: usize = 80;

impl PaperFigure {
    /// A dot on every step, when there are few enough to tell apart.
    fn dots<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut series::Chart<'a, DB>,
        value: fn(&Step) -> f64,
        colour: RGBColor,
    ) -> Result<(), DrawError> {
        if self.steps.len() > DOTS_UP_TO {
            return Ok(());
        }
        let dots = self
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| Circle::new(((i + 1) as f64, value(s)), 3, colour.filled()));
        chart.draw_series(dots).map_err(failed)?;
        Ok(())
    }
}

impl Figure for PaperFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 460)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let titled = root.titled(&self.title, text(20)).map_err(failed)?;
        let (left, right) = titled.split_horizontally(600);
        let n = self.steps.len() as f64;
        let x = (0.0, n.max(2.0) + 0.5);
        let photos: Vec<f64> = self.photos.iter().map(|&p| p as f64).collect();

        let e = StepSeries {
            caption: "E against the step (Fig. 6(d))",
            name: "E",
            range: (0.0, 1.05),
            value: |s| s.e,
            colour: series::E,
            tau: true,
            legend: SeriesLabelPosition::LowerRight,
        };
        self.step_panel(&left, e, x, &photos)?;
        let biggest = self.steps.iter().fold(0.0f64, |m, s| m.max(s.x_y.abs()));
        let top = (biggest * 1.15).clamp(0.01, 1.05);
        let x_y = StepSeries {
            caption: "x_y (yaw stick) against the step (Fig. 5)",
            name: "x_y",
            range: (-top, top),
            value: |s| s.x_y,
            colour: series::THIRD,
            tau: false,
            legend: SeriesLabelPosition::UpperRight,
        };
        self.step_panel(&right, x_y, x, &photos)
    }
}

/// One panel of the figure: a value of each step against the step.
struct StepSeries {
    caption: &'static str,
    name: &'static str,
    range: (f64, f64),
    value: fn(&Step) -> f64,
    colour: RGBColor,
    /// Draw the tau line.
    tau: bool,
    legend: SeriesLabelPosition,
}

impl PaperFigure {
    /// Draws `what` on `area`: its line, a dot a step, the photos marked, and tau.
    fn step_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        what: StepSeries,
        x: (f64, f64),
        photos: &[f64],
    ) -> Result<(), DrawError> {
        let mut chart = series::panel(
            area,
            &Panel {
                caption: Some((what.caption, 16)),
                x: ("step", x),
                y: (what.name, what.range),
                whole_x: true,
            },
        )?;
        let points = self
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| ((i + 1) as f64, Some((what.value)(s))));
        series::line(&mut chart, series::runs(points), what.colour, 2, what.name)?;
        self.dots(&mut chart, what.value, what.colour)?;
        if what.tau {
            series::tau_line(&mut chart, self.tau, x)?;
        }
        series::marks(&mut chart, photos, what.range, series::CAPTURED, "photo")?;
        series::legend(&mut chart, what.legend)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::trace::TraceLine;
    use crate::flight::Mode;

    fn line(t: f64, phase: Phase, step: u32, e: f64, yaw: f64) -> TraceLine {
        let text = format!(
            r#"{{"t":{t},"mode":"auto","phase":"{}","pose":[0,0,1.5,0],"stick":{{"throttle":0,"roll":0,"yaw":{yaw},"pitch":0}},"E":{e},"E_RT":null,"E_VB":null,"E_RS":null,"subjects":1,"tau":0.95,"step":{step}}}"#,
            phase.name()
        );
        serde_json::from_str(&text).unwrap()
    }

    #[test]
    fn a_step_ends_where_the_iteration_changes_or_a_search_starts_again() {
        let mut lines = vec![
            line(0.0, Phase::Searching, 0, 0.5, 0.0),
            line(0.1, Phase::Searching, 1, 0.6, 0.25),
            line(0.2, Phase::Searching, 1, 0.7, 0.25),
            line(0.3, Phase::Converged, 1, 0.96, 0.0),
            line(0.4, Phase::Holding, 1, 0.96, 0.0),
            // The view changed: a new search, whose counter starts again at 1.
            line(0.5, Phase::Searching, 1, 0.8, -0.1),
            line(0.6, Phase::Searching, 2, 0.9, 0.05),
        ];
        lines[4].events = vec![EventKind::Captured];
        let mut manual = line(0.7, Phase::Manual, 2, 0.9, 0.0);
        manual.mode = Mode::Landing;
        lines.push(manual);
        let f = PaperFigure::of(&Trace { lines }, "t").unwrap();
        let got: Vec<(f64, f64)> = f.steps.iter().map(|s| (s.e, s.x_y)).collect();
        assert_eq!(
            got,
            vec![(0.5, 0.0), (0.96, 0.25), (0.8, -0.1), (0.9, 0.05)]
        );
        assert_eq!(f.photos, vec![2]);
        assert_eq!(f.tau, 0.95);
    }

    #[test]
    fn a_trace_without_steps_is_refused() {
        let mut old = line(0.0, Phase::Searching, 0, 0.5, 0.0);
        old.tau = None;
        old.step = None;
        let e = PaperFigure::of(&Trace { lines: vec![old] }, "t").unwrap_err();
        assert!(e.to_string().contains("older skyframe"), "{e}");
    }
}
