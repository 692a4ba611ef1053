//! Where subjects come from: one trait, whichever detector the operator chose. The pixel
//! pipeline (`Pipeline`, with the Haar cascade or the learned YuNet detector finding its
//! faces) and the simulator's truth (`sim::truth::TruthSource`, handed over when a
//! simulated flight is set up) implement it; the vision worker holds one.

use super::VisionError;
use crate::compose::Layout;
use crate::drone::Frame;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The detector a source is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    /// The learned face detector: YuNet on OpenCV DNN.
    Yunet,
    /// OpenCV's Haar cascade (the paper's detector).
    Haar,
    /// The simulator's geometry (simulator only): separates detector from search errors.
    Truth,
}

impl Detector {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Detector::Yunet => "yunet",
            Detector::Haar => "haar",
            Detector::Truth => "truth",
        }
    }
}

/// Turns frames into what they show: subjects and lines.
pub trait SubjectSource: Send {
    /// Which detector this is.
    fn detector(&self) -> Detector;
    /// What `frame` shows (the next frame of a stream: a source may follow subjects
    /// from frame to frame).
    fn look(&mut self, frame: &Frame) -> Result<Layout, VisionError>;
    /// Looks for the concentric-circle target (the validation style) or stops.
    fn set_circles(&mut self, on: bool);
    /// Forgets what it follows: the next frame does not follow the last.
    fn reset(&mut self);
}

/// Makes a fresh source (the vision worker makes one on its thread, and another when it
/// is restarted).
pub type MakeSource = Arc<dyn Fn() -> Result<Box<dyn SubjectSource>, VisionError> + Send + Sync>;
