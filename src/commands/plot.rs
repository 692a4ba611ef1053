//! `skyframe plot TRACE.jsonl --out FILE.png|FILE.svg`: a `fly --trace` file drawn.

use super::{Failure, FailureKind};
use crate::cli::PlotArgs;
use crate::flight::trace::{Trace, TraceError};
use crate::plot::{self, FlightFigure, Format, PlotError};

/// Draws the trace and says where the figure went.
pub fn run(args: &PlotArgs) -> Result<String, Failure> {
    if Format::of(&args.out).is_none() {
        return Err(Failure::input(format!(
            "--out {}: name the figure FILE.png or FILE.svg",
            args.out.display()
        )));
    }
    let trace = Trace::read(&args.trace).map_err(|e| match e {
        TraceError::Io { .. } | TraceError::Line { .. } | TraceError::Empty { .. } => {
            Failure::of(FailureKind::Input, e)
        }
    })?;
    let name = args.trace.file_name().map_or_else(
        || args.trace.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let title = if trace.has_terms() {
        name
    } else {
        format!("{name} (an older trace: no terms, tau or events)")
    };
    plot::render(&FlightFigure::new(&trace, title), &args.out).map_err(|e| match e {
        PlotError::Format(_) => Failure::of(FailureKind::Input, e),
        PlotError::Font(_)
        | PlotError::Draw { .. }
        | PlotError::Write { .. }
        | PlotError::NoSteps
        | PlotError::NoSearch => Failure::of(FailureKind::Runtime, e),
    })?;
    let ticks = trace.lines.len();
    let note = if trace.has_terms() {
        ""
    } else {
        "; the trace is from an older skyframe, so E and the sticks alone are drawn"
    };
    Ok(format!(
        "{}: {ticks} ticks drawn from {}{note}",
        args.out.display(),
        args.trace.display()
    ))
}
