//! The score object of `cli.md`: the breakdown plus the geometry it was computed on.

use super::layout::Layout;
use super::score::Score;
use serde::Serialize;

/// One subject as reported: its box, its face (if any) and the anchor the score used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubjectReport {
    /// `[x, y, w, h]` in pixels.
    #[serde(rename = "box")]
    pub bbox: [f64; 4],
    /// The face box, for a detected person.
    pub face: Option<[f64; 4]>,
    /// `[x, y]`: the anchor, or the centre of the clipped box when none was given.
    pub anchor: [f64; 2],
}

/// The JSON object `score` prints, and that `fly` reports as `final` and `best`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScoreReport {
    /// The image scored, when there was one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The style's name.
    pub style: String,
    /// The breakdown (flattened: `E`, `E_RT`, ...).
    #[serde(flatten)]
    pub score: Score,
    /// The subjects, as scored.
    pub subjects: Vec<SubjectReport>,
    /// The lines, `[x1, y1, x2, y2]`.
    pub lines: Vec<[f64; 4]>,
}

impl ScoreReport {
    /// Builds the report of `score` computed on `layout` under the style `style`.
    pub fn new(layout: &Layout, style: &str, score: Score) -> Self {
        let subjects = layout
            .subjects
            .iter()
            .map(|s| {
                let used = s.anchor.unwrap_or_else(|| {
                    s.bbox
                        .clip(layout.width, layout.height)
                        .unwrap_or(s.bbox)
                        .center()
                });
                SubjectReport {
                    bbox: s.bbox.to_array(),
                    face: s.face.map(|f| f.to_array()),
                    anchor: [used.x, used.y],
                }
            })
            .collect();
        ScoreReport {
            image: None,
            width: layout.width as u32,
            height: layout.height as u32,
            style: style.to_string(),
            score,
            subjects,
            lines: layout.lines.iter().map(|l| l.to_array()).collect(),
        }
    }
}
