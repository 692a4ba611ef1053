//! Vision: OpenCV turns a camera frame into an `Observation` the scorer can read.
//!
//! Faces come from the Haar frontal-face cascade on a down-scaled copy, each becomes a
//! subject whose box is the body estimated from the face (`body.rs`); prominent lines
//! come from Canny and probabilistic Hough, merged (`lines.rs`); the paper's concentric
//! circle target from HoughCircles (`circles.rs`). Between detections subjects are
//! followed with CamShift (`tracker.rs`), and `pipeline.rs` decides per frame what to
//! detect and what to track.
//!
//! Imports: drone, compose.

pub mod annotate;
pub mod body;
pub mod cascade;
pub mod circles;
mod error;
pub mod faces;
pub mod far;
pub mod image_file;
pub mod lines;
pub mod mat;
pub mod observation;
pub mod pipeline;
pub mod tracker;
pub mod verify;
pub mod video_file;

pub use error::VisionError;
pub use observation::{Observation, StageTimings};
pub use pipeline::{Pipeline, PipelineConfig};

/// Turns off OpenCV's own thread pool for the rest of the process, so that the per-frame
/// work and the background face detector each keep one core instead of contending for
/// both (on the 2-core machines we measure on, this cuts the p99 frame latency). Call it
/// once, before any OpenCV work runs on another thread: changing the pool while a
/// parallel OpenCV call runs can crash.
pub fn use_single_threaded_opencv() -> Result<(), VisionError> {
    opencv::core::set_num_threads(1)?;
    Ok(())
}

/// OpenCV's current worker-thread count.
pub fn opencv_threads() -> i32 {
    opencv::core::get_num_threads().unwrap_or(1)
}
