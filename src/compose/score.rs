//! E and its breakdown for one layout under one style.

use super::layout::Layout;
use super::style::Style;
use super::terms::{e_line, e_point, e_rs, e_vb, weighted_mean, Mass};
use serde::{Deserialize, Serialize};

/// Every term of the score; a term that is not defined is `None` (JSON `null`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Score {
    /// The total, in [0, 1]; 0 when there is nothing to score.
    #[serde(rename = "E")]
    pub e: f64,
    /// Rule of thirds, points and lines together.
    #[serde(rename = "E_RT")]
    pub e_rt: Option<f64>,
    /// Rule of thirds, subjects' anchors on the power points.
    #[serde(rename = "E_point")]
    pub e_point: Option<f64>,
    /// Rule of thirds, prominent lines on the third lines.
    #[serde(rename = "E_line")]
    pub e_line: Option<f64>,
    /// Visual balance.
    #[serde(rename = "E_VB")]
    pub e_vb: Option<f64>,
    /// Region size.
    #[serde(rename = "E_RS")]
    pub e_rs: Option<f64>,
}

/// Scores a layout under a style, exactly as `composition.md` specifies.
pub fn score(layout: &Layout, style: &Style) -> Score {
    let (w, h) = (layout.width, layout.height);
    let masses: Vec<Mass> = layout
        .subjects
        .iter()
        .filter_map(|s| {
            let clipped = s.bbox.clip(w, h)?;
            let anchor = s.anchor.unwrap_or_else(|| clipped.center());
            Some(Mass::new(clipped, anchor, s.weight, w, h))
        })
        .collect();
    let total_mass: f64 = masses.iter().map(|m| m.mass).sum();
    if masses.is_empty() || total_mass <= 0.0 {
        return Score::default();
    }
    let point = e_point(&masses, style);
    let line = e_line(&layout.lines, w, h, style);
    let rt = weighted_mean(&[(style.thirds.point, Some(point)), (style.thirds.line, line)]);
    let vb = e_vb(&masses, style);
    let rs = e_rs(&masses, style);
    let e = weighted_mean(&[
        (style.weights.rt, rt),
        (style.weights.vb, Some(vb)),
        (style.weights.rs, Some(rs)),
    ])
    .unwrap_or(0.0);
    Score {
        e,
        e_rt: rt,
        e_point: Some(point),
        e_line: line,
        e_vb: Some(vb),
        e_rs: Some(rs),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::{Point, Rect, Segment, Subject};

    fn example_subject() -> Subject {
        Subject {
            anchor: Some(Point::new(500.0, 240.0)),
            ..Subject::boxed(Rect::new(400.0, 200.0, 200.0, 300.0))
        }
    }

    fn close(a: Option<f64>, b: f64) {
        let a = a.expect("term should be defined");
        assert!((a - b).abs() < 1e-6, "{a} != {b}");
    }

    /// The exact formula values of worked example 1, computed by hand from the spec.
    fn g(d: f64, s: f64) -> f64 {
        (-(d * d) / (2.0 * s * s)).exp()
    }

    #[test]
    fn worked_example_1() {
        let layout = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![example_subject()],
            lines: vec![Segment::new(0.0, 480.0, 1280.0, 490.0)],
        };
        let s = score(&layout, &Style::builtin("single-thirds").unwrap());
        // Anchor (0.390625, 1/3): nearest power point (1/3, 1/3).
        let point = g(500.0 / 1280.0 - 1.0 / 3.0, 0.17);
        let line = g(
            ((480.0 / 720.0 - 2.0 / 3.0_f64).abs() + (490.0 / 720.0 - 2.0 / 3.0)) / 2.0,
            0.17,
        );
        let vb = g((500.0 / 1280.0 - 0.5_f64).hypot(350.0 / 720.0 - 0.5), 0.20);
        let rs = g(60000.0 / 921600.0 - 0.10, 0.10);
        close(s.e_point, point);
        close(s.e_line, line);
        close(s.e_rt, (0.7 * point + 0.3 * line) / 1.0);
        close(s.e_vb, vb);
        close(s.e_rs, rs);
        close(Some(s.e), ((0.7 * point + 0.3 * line) + 0.5 * rs) / 1.5);
        // The rounded figures printed in composition.md.
        close(s.e_point.map(|v| (v * 1e4).round() / 1e4), 0.9448);
        close(s.e_line.map(|v| (v * 1e4).round() / 1e4), 0.9992);
        close(s.e_rt.map(|v| (v * 1e4).round() / 1e4), 0.9611);
        close(s.e_vb.map(|v| (v * 1e4).round() / 1e4), 0.8590);
        close(s.e_rs.map(|v| (v * 1e4).round() / 1e4), 0.9409);
        close(Some((s.e * 1e4).round() / 1e4), 0.9544);
    }

    #[test]
    fn worked_example_2_without_lines() {
        let layout = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![example_subject()],
            lines: vec![],
        };
        let s = score(&layout, &Style::builtin("single-thirds").unwrap());
        assert_eq!(s.e_line, None);
        close(s.e_rt, s.e_point.unwrap());
        close(s.e_rt.map(|v| (v * 1e4).round() / 1e4), 0.9448);
        close(Some((s.e * 1e4).round() / 1e4), 0.9435);
    }

    #[test]
    fn worked_example_3_no_subject() {
        let layout = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![],
            lines: vec![Segment::new(0.0, 480.0, 1280.0, 490.0)],
        };
        assert_eq!(score(&layout, &Style::default()), Score::default());
    }

    #[test]
    fn zero_total_mass_scores_zero() {
        let mut s = example_subject();
        s.weight = 0.0;
        let layout = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![s],
            lines: vec![],
        };
        assert_eq!(score(&layout, &Style::default()), Score::default());
    }

    #[test]
    fn validation_style_has_no_rule_of_thirds_term() {
        let layout = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![Subject::boxed(Rect::new(540.0, 260.0, 200.0, 200.0))],
            lines: vec![],
        };
        let s = score(&layout, &Style::builtin("validation").unwrap());
        assert_eq!(s.e_rt, None);
        assert!(s.e_point.is_some());
        close(Some(s.e), 1.0);
    }
}
