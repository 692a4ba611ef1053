//! What the score looks at: the image size, the subjects and the prominent lines.
//!
//! `Layout::from_json` reads the `score --layout` input of `cli.md` and checks every
//! number, so that the scorer itself never sees a NaN, an infinity or a negative size.

use super::geometry::{Point, Rect, Segment};
use serde::{Deserialize, Serialize};

/// One subject: a box, where its eye-catching point is, and how much it counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Subject {
    /// The subject's box (for a person, the estimated body).
    pub bbox: Rect,
    /// The detected face, for a person.
    pub face: Option<Rect>,
    /// The point the rule of thirds places (a face centre); the box centre when `None`.
    pub anchor: Option<Point>,
    /// Relative importance (default 1).
    pub weight: f64,
}

impl Subject {
    /// A subject of weight 1 with no face and no anchor.
    pub fn boxed(bbox: Rect) -> Self {
        Self {
            bbox,
            face: None,
            anchor: None,
            weight: 1.0,
        }
    }

    /// The anchor, or the centre of the box when there is none.
    pub fn anchor_or_center(&self) -> Point {
        self.anchor.unwrap_or_else(|| self.bbox.center())
    }
}

/// A frame's geometry as the scorer sees it (serialized as recordings keep it; user
/// files go through `from_json`, which checks every number).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Layout {
    /// Image width in pixels.
    pub width: f64,
    /// Image height in pixels.
    pub height: f64,
    /// The subjects.
    pub subjects: Vec<Subject>,
    /// The prominent lines, after merging.
    pub lines: Vec<Segment>,
}

/// Why a layout document was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LayoutError {
    /// Not JSON, or not of the layout's shape.
    #[error("{0}")]
    Syntax(String),
    /// A field is out of range.
    #[error("field `{field}` is {value}: {fix}")]
    Value {
        /// Where, as a JSON path such as `subjects[0].w`.
        field: String,
        /// The value found, as text.
        value: String,
        /// What is allowed.
        fix: &'static str,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LayoutDoc {
    width: f64,
    height: f64,
    #[serde(default)]
    subjects: Vec<SubjectDoc>,
    #[serde(default)]
    lines: Vec<SegmentDoc>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SubjectDoc {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    anchor: Option<[f64; 2]>,
    weight: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentDoc {
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
}

fn finite(field: impl Into<String>, v: f64) -> Result<f64, LayoutError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(LayoutError::Value {
            field: field.into(),
            value: v.to_string(),
            fix: "use a finite number",
        })
    }
}

fn positive(field: impl Into<String>, v: f64) -> Result<f64, LayoutError> {
    let field = field.into();
    let v = finite(field.clone(), v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(LayoutError::Value {
            field,
            value: v.to_string(),
            fix: "sizes must be greater than 0",
        })
    }
}

/// An image dimension: a whole number of pixels from 1 to 65535.
fn pixels(field: &str, v: f64) -> Result<f64, LayoutError> {
    let v = positive(field, v)?;
    if v.fract() == 0.0 && v <= 65535.0 {
        Ok(v)
    } else {
        Err(LayoutError::Value {
            field: field.to_string(),
            value: v.to_string(),
            fix: "image sizes are whole numbers of pixels from 1 to 65535",
        })
    }
}

impl Layout {
    /// Parses and checks a layout document (the `score --layout` input).
    pub fn from_json(text: &str) -> Result<Layout, LayoutError> {
        let doc: LayoutDoc =
            serde_json::from_str(text).map_err(|e| LayoutError::Syntax(e.to_string()))?;
        let width = pixels("width", doc.width)?;
        let height = pixels("height", doc.height)?;
        let mut subjects = Vec::with_capacity(doc.subjects.len());
        for (i, s) in doc.subjects.into_iter().enumerate() {
            let at = |f: &str| format!("subjects[{i}].{f}");
            let bbox = Rect::new(
                finite(at("x"), s.x)?,
                finite(at("y"), s.y)?,
                positive(at("w"), s.w)?,
                positive(at("h"), s.h)?,
            );
            let anchor = match s.anchor {
                Some([ax, ay]) => Some(Point::new(
                    finite(at("anchor[0]"), ax)?,
                    finite(at("anchor[1]"), ay)?,
                )),
                None => None,
            };
            let weight = finite(at("weight"), s.weight.unwrap_or(1.0))?;
            if weight < 0.0 {
                return Err(LayoutError::Value {
                    field: at("weight"),
                    value: weight.to_string(),
                    fix: "weights must be 0 or more",
                });
            }
            subjects.push(Subject {
                bbox,
                face: None,
                anchor,
                weight,
            });
        }
        let mut lines = Vec::with_capacity(doc.lines.len());
        for (i, l) in doc.lines.into_iter().enumerate() {
            let at = |f: &str| format!("lines[{i}].{f}");
            lines.push(Segment::new(
                finite(at("x1"), l.x1)?,
                finite(at("y1"), l.y1)?,
                finite(at("x2"), l.x2)?,
                finite(at("y2"), l.y2)?,
            ));
        }
        Ok(Layout {
            width,
            height,
            subjects,
            lines,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_full_document() {
        let l = Layout::from_json(
            r#"{"width": 1280, "height": 720,
                "subjects": [{"x": 1, "y": 2, "w": 3, "h": 4, "anchor": [5, 6], "weight": 2}],
                "lines": [{"x1": 0, "y1": 1, "x2": 2, "y2": 3}]}"#,
        )
        .unwrap();
        assert_eq!(l.subjects[0].bbox, Rect::new(1.0, 2.0, 3.0, 4.0));
        assert_eq!(l.subjects[0].anchor, Some(Point::new(5.0, 6.0)));
        assert_eq!(l.subjects[0].weight, 2.0);
        assert_eq!(l.lines[0], Segment::new(0.0, 1.0, 2.0, 3.0));
    }

    #[test]
    fn names_the_bad_field() {
        let e = Layout::from_json(
            r#"{"width": 10, "height": 10, "subjects": [{"x": 0, "y": 0, "w": -1, "h": 1}]}"#,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "field `subjects[0].w` is -1: sizes must be greater than 0"
        );
        let e = Layout::from_json(r#"{"width": 0, "height": 10}"#).unwrap_err();
        assert!(e.to_string().contains("`width`"), "{e}");
        let e = Layout::from_json(r#"{"width": 1e999, "height": 10}"#).unwrap_err();
        assert!(
            e.to_string().contains("width") || e.to_string().contains("number"),
            "{e}"
        );
        let e = Layout::from_json(r#"{"height": 10}"#).unwrap_err();
        assert!(e.to_string().contains("missing field `width`"), "{e}");
    }
}
