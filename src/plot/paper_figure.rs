//! `bench paper --plots`: one flight in the paper's layout, against the strategy's step
//! (its iteration: a frame for Algorithm 1 and paper-tuned, a flown and measured step for
//! `paper`, a plan for the servo): E as in Fig. 6(d), with tau and the photos marked, and
//! the yaw stick x_y as in Fig. 5.

use super::canvas::Figure;
use super::series::{self, failed, text};
use crate::flight::trace::Trace;
use crate::flight::EventKind;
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
    /// iteration count changes. A trace without steps (written before they were
    /// recorded) or without auto view finding is refused.
    pub fn of(trace: &Trace, title: impl Into<String>) -> Result<PaperFigure, String> {
        let tau = trace
            .tau()
            .ok_or("the trace has no steps: it was written by an older skyframe")?;
        let mut steps: Vec<Step> = vec![];
        let mut photos = vec![];
        let mut last: Option<u32> = None;
        for l in trace.auto() {
            if l.step != last || steps.is_empty() {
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
            return Err("the trace has no auto view finding".into());
        }
        Ok(PaperFigure {
            steps,
            photos,
            tau,
            title: title.into(),
        })
    }
}

impl Figure for PaperFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 460)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let titled = root
            .titled(&self.title, text(20))
            .map_err(failed)?;
        let (left, right) = titled.split_horizontally(600);
        let n = self.steps.len() as f64;
        let x = (0.0, n.max(2.0) + 0.5);
        let photos: Vec<f64> = self.photos.iter().map(|&p| p as f64).collect();

        let mut e = ChartBuilder::on(&left)
            .caption("E against the step (Fig. 6(d))", text(16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(x.0..x.1, 0.0..1.05)
            .map_err(failed)?;
        e.configure_mesh()
            .x_desc("step")
            .y_desc("E")
            .label_style(text(13))
            .axis_desc_style(text(15))
            .light_line_style(WHITE)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(failed)?;
        let points = self
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| ((i + 1) as f64, Some(s.e)));
        series::line(&mut e, series::runs(points), series::E, 2, "E")?;
        series::tau_line(&mut e, self.tau, x)?;
        series::marks(&mut e, &photos, (0.0, 1.05), series::CAPTURED, "photo")?;
        series::legend(&mut e, SeriesLabelPosition::LowerRight)?;

        let biggest = self.steps.iter().fold(0.0f64, |m, s| m.max(s.x_y.abs()));
        let top = (biggest * 1.15).clamp(0.01, 1.05);
        let mut y = ChartBuilder::on(&right)
            .caption("x_y (yaw stick) against the step (Fig. 5)", text(16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(60)
            .build_cartesian_2d(x.0..x.1, -top..top)
            .map_err(failed)?;
        y.configure_mesh()
            .x_desc("step")
            .y_desc("x_y")
            .label_style(text(13))
            .axis_desc_style(text(15))
            .light_line_style(WHITE)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(failed)?;
        let points = self
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| ((i + 1) as f64, Some(s.x_y)));
        series::line(&mut y, series::runs(points), series::THIRD, 2, "x_y")?;
        series::marks(&mut y, &photos, (-top, top), series::CAPTURED, "photo")?;
        series::legend(&mut y, SeriesLabelPosition::UpperRight)
    }
}
