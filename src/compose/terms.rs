//! The individual terms of the score, each on normalised coordinates.

use super::geometry::{Point, Rect, Segment};
use super::style::{Style, POWER_POINTS};

/// The Gaussian falloff g(d, s) = exp(-d^2 / (2 s^2)).
pub(crate) fn gauss(d: f64, s: f64) -> f64 {
    (-(d * d) / (2.0 * s * s)).exp()
}

/// A subject reduced to what the terms need, in normalised coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mass {
    /// Clipped box area as a fraction of the image.
    pub area: f64,
    /// area x weight.
    pub mass: f64,
    /// Centre of the clipped box.
    pub center: (f64, f64),
    /// The anchor (or the centre).
    pub anchor: (f64, f64),
}

impl Mass {
    /// Normalises one clipped box and its anchor against the image size.
    pub fn new(clipped: Rect, anchor: Point, weight: f64, width: f64, height: f64) -> Self {
        let area = clipped.area() / (width * height);
        let c = clipped.center();
        Mass {
            area,
            mass: area * weight,
            center: (c.x / width, c.y / height),
            anchor: (anchor.x / width, anchor.y / height),
        }
    }
}

fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// E_point: how close the mass-weighted anchors sit to their nearest power points.
pub fn e_point(masses: &[Mass], style: &Style) -> f64 {
    let total: f64 = masses.iter().map(|m| m.mass).sum();
    let sum: f64 = masses
        .iter()
        .map(|m| {
            let d = POWER_POINTS
                .iter()
                .map(|&g| distance(m.anchor, g))
                .fold(f64::INFINITY, f64::min);
            m.mass * gauss(d, style.sigma_point)
        })
        .sum();
    sum / total
}

/// E_line: how close the horizontal and vertical lines lie to the third lines, weighted
/// by length; `None` when no line qualifies.
pub fn e_line(lines: &[Segment], width: f64, height: f64, style: &Style) -> Option<f64> {
    let mut weighted = 0.0;
    let mut total = 0.0;
    for seg in lines {
        let (u1, v1) = (seg.x1 / width, seg.y1 / height);
        let (u2, v2) = (seg.x2 / width, seg.y2 / height);
        let len = (u2 - u1).hypot(v2 - v1);
        if len <= 0.0 || seg.length() <= 0.0 {
            continue;
        }
        let theta = seg.angle_deg();
        let (a, b) = if theta <= style.horizontal_max_deg {
            (v1, v2)
        } else if theta >= style.vertical_min_deg {
            (u1, u2)
        } else {
            continue;
        };
        let d = [1.0 / 3.0, 2.0 / 3.0]
            .iter()
            .map(|t| ((a - t).abs() + (b - t).abs()) / 2.0)
            .fold(f64::INFINITY, f64::min);
        weighted += len * gauss(d, style.sigma_line);
        total += len;
    }
    (total > 0.0).then(|| weighted / total)
}

/// E_VB: how close the mass centroid of the box centres is to the image centre.
pub fn e_vb(masses: &[Mass], style: &Style) -> f64 {
    let total: f64 = masses.iter().map(|m| m.mass).sum();
    let cx = masses.iter().map(|m| m.mass * m.center.0).sum::<f64>() / total;
    let cy = masses.iter().map(|m| m.mass * m.center.1).sum::<f64>() / total;
    gauss(distance((cx, cy), (0.5, 0.5)), style.sigma_balance)
}

/// E_RS: how close the subjects' total area fraction is to the nearest ideal size.
pub fn e_rs(masses: &[Mass], style: &Style) -> f64 {
    let r = masses.iter().map(|m| m.area).sum::<f64>().min(1.0);
    style
        .size_peaks
        .iter()
        .map(|&p| gauss(r - p, style.sigma_size))
        .fold(0.0, f64::max)
}

/// The weighted mean of the terms that are defined and have weight > 0.
pub(crate) fn weighted_mean(terms: &[(f64, Option<f64>)]) -> Option<f64> {
    let (num, den) = terms
        .iter()
        .filter(|(w, _)| *w > 0.0)
        .filter_map(|(w, v)| v.map(|v| (w * v, *w)))
        .fold((0.0, 0.0), |(n, d), (wv, w)| (n + wv, d + w));
    (den > 0.0).then(|| num / den)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_peaks_at_zero() {
        assert_eq!(gauss(0.0, 0.17), 1.0);
        assert!((gauss(0.17, 0.17) - (-0.5f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn weighted_mean_skips_null_and_zero_weight_terms() {
        assert_eq!(weighted_mean(&[(1.0, None), (0.0, Some(0.3))]), None);
        assert_eq!(
            weighted_mean(&[(1.0, Some(0.5)), (0.0, Some(0.1))]),
            Some(0.5)
        );
        let m = weighted_mean(&[(1.0, Some(1.0)), (3.0, Some(0.0)), (2.0, None)]).unwrap();
        assert!((m - 0.25).abs() < 1e-15);
    }

    #[test]
    fn diagonal_and_empty_lines_are_left_out() {
        let s = Style::default();
        assert_eq!(
            e_line(&[Segment::new(0.0, 0.0, 100.0, 100.0)], 100.0, 100.0, &s),
            None
        );
        assert_eq!(
            e_line(&[Segment::new(5.0, 5.0, 5.0, 5.0)], 100.0, 100.0, &s),
            None
        );
        let v = e_line(
            &[Segment::new(100.0 / 3.0, 0.0, 100.0 / 3.0, 100.0)],
            100.0,
            100.0,
            &s,
        );
        assert!((v.unwrap() - 1.0).abs() < 1e-12);
    }
}
