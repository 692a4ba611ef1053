//! What both figures share: the colours, lines with gaps where a value is missing, the
//! tau line and the marks for convergence and capture.

use super::canvas::{DrawError, FAMILY};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// E.
pub const E: RGBColor = RGBColor(20, 20, 20);
/// E_RT and the throttle.
pub(crate) const FIRST: RGBColor = RGBColor(31, 119, 180);
/// E_VB and the roll.
pub(crate) const SECOND: RGBColor = RGBColor(44, 160, 44);
/// E_RS and the yaw (x_y).
pub(crate) const THIRD: RGBColor = RGBColor(255, 127, 14);
/// The pitch.
pub(crate) const FOURTH: RGBColor = RGBColor(148, 103, 189);
/// The tilt.
pub(crate) const FIFTH: RGBColor = RGBColor(140, 86, 75);
/// tau.
pub const TAU: RGBColor = RGBColor(214, 39, 40);
/// Convergence marks.
pub(crate) const CONVERGED: RGBColor = RGBColor(23, 190, 207);
/// Capture marks.
pub(crate) const CAPTURED: RGBColor = RGBColor(214, 39, 40);

/// A chart of f64 against f64.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Text of `size` px in the figures' font.
pub fn text(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().into()
}

/// What a panel shows: its caption, its axes' names and ranges.
pub struct Panel<'t> {
    /// The caption above it, with its size in px.
    pub caption: Option<(&'t str, u32)>,
    /// The x axis: name and range.
    pub x: (&'t str, (f64, f64)),
    /// The y axis: name and range.
    pub y: (&'t str, (f64, f64)),
    /// Whether x counts whole things (steps): labels only at whole numbers.
    pub whole_x: bool,
}

/// A panel's chart on `area`, its axes drawn.
pub fn panel<'a, DB: DrawingBackend + 'a>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
) -> Result<Chart<'a, DB>, DrawError> {
    let mut builder = ChartBuilder::on(area);
    if let Some((caption, size)) = p.caption {
        builder.caption(caption, text(size));
    }
    let (x, y) = (p.x.1, p.y.1);
    let mut chart = builder
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(failed)?;
    let whole = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 {
            format!("{v:.0}")
        } else {
            String::new()
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x.0)
        .y_desc(p.y.0)
        .label_style(text(13))
        .axis_desc_style(text(15))
        .light_line_style(WHITE);
    if p.whole_x {
        mesh.x_label_formatter(&whole);
    }
    mesh.draw().map_err(failed)?;
    Ok(chart)
}

/// Any error as the text a figure reports.
pub fn failed(e: impl std::fmt::Display) -> DrawError {
    DrawError(e.to_string())
}

/// The runs of consecutive points that have a value: a line is drawn through each run
/// and broken where the value is missing.
pub fn runs(points: impl IntoIterator<Item = (f64, Option<f64>)>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut open = false;
    for (x, y) in points {
        match y {
            Some(y) => {
                if !open {
                    out.push(vec![]);
                    open = true;
                }
                out.last_mut().expect("a run is open").push((x, y));
            }
            None => open = false,
        }
    }
    out
}

/// Draws `runs` as one labelled series (the legend names it once).
pub fn line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    runs: Vec<Vec<(f64, f64)>>,
    colour: RGBColor,
    width: u32,
    label: &str,
) -> Result<(), DrawError> {
    let style = colour.stroke_width(width);
    for (i, run) in runs.into_iter().enumerate() {
        let drawn = chart
            .draw_series(LineSeries::new(run, style))
            .map_err(failed)?;
        if i == 0 {
            drawn
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        }
    }
    Ok(())
}

/// The tau line across the chart, dashed.
pub(crate) fn tau_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    tau: f64,
    x: (f64, f64),
) -> Result<(), DrawError> {
    let style = TAU.stroke_width(1);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(x.0, tau), (x.1, tau)],
            6,
            4,
            style,
        ))
        .map_err(failed)?
        .label(format!("tau = {tau:.2}"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    Ok(())
}

/// Vertical marks at `xs` spanning `y`, labelled once.
pub fn marks<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    xs: &[f64],
    y: (f64, f64),
    colour: RGBColor,
    label: &str,
) -> Result<(), DrawError> {
    if xs.is_empty() {
        return Ok(());
    }
    let style = colour.stroke_width(2);
    chart
        .draw_series(
            xs.iter()
                .map(|&x| PathElement::new(vec![(x, y.0), (x, y.1)], style)),
        )
        .map_err(failed)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x + 9, y - 6), (x + 9, y + 6)], style));
    Ok(())
}

/// The legend, in the corner where it hides least.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    at: SeriesLabelPosition,
) -> Result<(), DrawError> {
    chart
        .configure_series_labels()
        .position(at)
        .label_font(text(13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(failed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_value_breaks_the_line() {
        let r = runs([
            (0.0, Some(1.0)),
            (1.0, None),
            (2.0, Some(2.0)),
            (3.0, Some(3.0)),
        ]);
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
        assert!(runs([(0.0, None)]).is_empty());
    }
}
