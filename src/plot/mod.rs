//! Figures from flight traces: `skyframe plot` draws one trace (E and its terms, the
//! sticks, against time), `bench paper --plots` the paper's Fig. 5 and Fig. 6(d) (E and
//! x_y against the strategy's step). PNG or SVG, drawn with plotters; the text is set in
//! DejaVu Sans, read from Debian's fonts-dejavu-core (scripts/setup installs it).
//!
//! Imports: flight.
//! Never anything that flies: a figure is drawn from a finished trace.

pub mod canvas;
pub mod flight_figure;
pub mod paper_figure;
pub mod series;

pub use canvas::{render, DrawError, Figure, FontError, Format, PlotError};
pub use flight_figure::FlightFigure;
pub use paper_figure::PaperFigure;
