//! The composition score E of one frame (Liu et al. 2010 as adapted by Xiong et al. 2017).
//!
//! Pure arithmetic on pixel geometry: no OpenCV, no IO, no clocks. Everything that flies
//! or draws reads its numbers from here. The contract is `../shared/spec/composition.md`;
//! `docs/scoring.md` explains it in our own words.
//!
//! Imports: none.

mod geometry;
mod layout;
mod report;
mod score;
mod style;
mod terms;

pub use geometry::{Point, Rect, Segment};
pub use layout::{Layout, LayoutError, Subject};
pub use report::{ScoreReport, SubjectReport};
pub use score::{score, Score};
pub use style::{
    RtWeights, Style, StyleWeights, Target, PAPER_SIZE_PEAKS, POWER_POINTS, SIZE_PEAKS,
};
