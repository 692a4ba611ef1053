//! What the vision pipeline saw in one frame.

use super::face::Face;
use crate::compose::{Layout, Segment, Subject};

/// How long each stage took on one frame, milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageTimings {
    /// Colour conversion and scaling.
    pub convert_ms: f64,
    /// Face detection (full-frame and windowed) on this frame.
    pub faces_ms: f64,
    /// Following the tracked faces (template, then CamShift).
    pub track_ms: f64,
    /// Edges, Hough and merging.
    pub lines_ms: f64,
    /// The circle target.
    pub circles_ms: f64,
    /// The whole frame.
    pub total_ms: f64,
}

/// Subjects and lines of one frame, with the stage timings.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The frame's number in its stream.
    pub frame: u64,
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// People (body box, face, face-centre anchor) and the circle target.
    pub subjects: Vec<Subject>,
    /// The faces the people were made from, with their landmarks where the detector
    /// gives them.
    pub faces: Vec<Face>,
    /// The merged prominent lines.
    pub lines: Vec<Segment>,
    /// Whether a full-frame face detection finished on this frame.
    pub full_detection: bool,
    /// Time per stage.
    pub timings: StageTimings,
}

impl Observation {
    /// The geometry the scorer reads.
    pub fn layout(&self) -> Layout {
        Layout {
            width: self.width as f64,
            height: self.height as f64,
            subjects: self.subjects.clone(),
            lines: self.lines.clone(),
        }
    }
}
