//! Vision: OpenCV turns a camera frame into an `Observation` the scorer can read.
//!
//! Where subjects come from is one trait (`source.rs`): the pixel pipeline, with its
//! faces from the Haar cascades (`haar.rs`, the paper's detector: `faces.rs`, `far.rs`,
//! tracks in `tracker.rs`) or from the learned YuNet detector on OpenCV DNN (`yunet/`),
//! or the simulator's truth, which the simulator hands over at set-up. Each face becomes
//! a subject whose box is the body estimated from the face (`body.rs`); prominent lines
//! come from Canny and probabilistic Hough, merged (`lines.rs`); the paper's concentric
//! circle target from HoughCircles (`circles.rs`). `pipeline.rs` runs a frame through
//! them, and the vision worker (`worker.rs`) runs a source on its own thread.
//!
//! Imports: drone, compose.

pub mod annotate;
pub mod body;
pub mod cascade;
pub mod circles;
mod error;
pub mod face;
pub mod faces;
pub mod far;
pub mod haar;
pub mod image_file;
pub mod lines;
pub mod mat;
pub mod observation;
pub mod pipeline;
pub mod side_looks;
pub mod source;
pub mod tracker;
pub mod verify;
pub mod video_file;
pub mod worker;
pub mod yunet;

pub use error::VisionError;
pub use observation::{Observation, StageTimings};
pub use pipeline::{FaceDetectorKind, Pipeline, PipelineConfig};
pub use source::{Detector, MakeSource, SubjectSource};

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
