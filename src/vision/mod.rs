//! Vision: OpenCV turns a camera frame into an `Observation` the scorer can read.
//!
//! Faces come from the Haar frontal-face cascade on a down-scaled copy, each becomes a
//! subject whose box is the body estimated from the face (`body.rs`); prominent lines
//! come from Canny and probabilistic Hough, merged (`lines.rs`); the paper's concentric
//! circle target from HoughCircles (`circles.rs`). Between detections subjects are
//! followed with CamShift (`tracker.rs`), and `pipeline.rs` decides per frame what to
//! detect and what to track. This room may use `compose` and `config`, never `flight`.

pub mod annotate;
pub mod body;
pub mod cascade;
pub mod circles;
mod error;
pub mod faces;
pub mod image_file;
pub mod lines;
pub mod observation;
pub mod pipeline;
pub mod tracker;

pub use error::VisionError;
pub use observation::{Observation, StageTimings};
pub use pipeline::{Pipeline, PipelineConfig};
