//! Prominent lines: Canny edges, probabilistic Hough, then merging.
//!
//! Hough returns many short pieces for one real line: both edges of a thick line, a
//! horizon broken by a tree. Pieces are merged when they lie on approximately the same
//! line, by these tolerances (at full resolution):
//! - directions within `angle_tol_deg` (3 degrees);
//! - each end of one within `offset_tol_px` (8 px) of the other's line;
//! - along the line, overlapping or apart by at most `gap_frac` (10 %) of the image
//!   diagonal.
//!
//! Merging repeats until nothing more joins, so a chain of pieces becomes one segment
//! spanning them all. Segments shorter than `min_len_frac` (8 %) of the diagonal are
//! then dropped, and at most `max_lines` (12) of the longest are kept. Lines whose
//! midpoint lies inside a subject's box are that subject's outline and are dropped by
//! the pipeline (`outside_subjects`).

use super::VisionError;
use crate::compose::Segment;
use opencv::core::{Mat, Size, Vec4i, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// How lines are found and merged.
#[derive(Debug, Clone, PartialEq)]
pub struct LineParams {
    /// Edges and Hough run on the frame scaled by this factor.
    pub scale: f64,
    /// Canny's low and high thresholds.
    pub canny: (f64, f64),
    /// Hough votes needed for a segment.
    pub votes: i32,
    /// Merge: largest angle between two pieces of one line, degrees.
    pub angle_tol_deg: f64,
    /// Merge: largest distance of an end from the other piece's line, pixels.
    pub offset_tol_px: f64,
    /// Merge: largest gap along the line, as a fraction of the image diagonal.
    pub gap_frac: f64,
    /// Shortest merged segment kept, as a fraction of the image diagonal.
    pub min_len_frac: f64,
    /// Most segments kept (the longest).
    pub max_lines: usize,
}

impl Default for LineParams {
    fn default() -> Self {
        LineParams {
            scale: 0.5,
            canny: (60.0, 160.0),
            votes: 50,
            angle_tol_deg: 3.0,
            offset_tol_px: 8.0,
            gap_frac: 0.10,
            min_len_frac: 0.08,
            max_lines: 12,
        }
    }
}

/// Finds and merges the prominent lines of a full-resolution grey frame.
pub fn detect(gray: &Mat, p: &LineParams) -> Result<Vec<Segment>, VisionError> {
    let s = p.scale.clamp(0.1, 1.0);
    let mut small = Mat::default();
    imgproc::resize(gray, &mut small, Size::default(), s, s, imgproc::INTER_AREA)?;
    let mut blurred = Mat::default();
    imgproc::gaussian_blur_def(&small, &mut blurred, Size::new(5, 5), 0.0)?;
    let mut edges = Mat::default();
    imgproc::canny_def(&blurred, &mut edges, p.canny.0, p.canny.1)?;
    let diag_small = (small.cols() as f64).hypot(small.rows() as f64);
    let mut found = Vector::<Vec4i>::new();
    imgproc::hough_lines_p(
        &edges,
        &mut found,
        1.0,
        std::f64::consts::PI / 180.0,
        p.votes,
        diag_small * p.min_len_frac / 2.0,
        10.0,
    )?;
    let pieces: Vec<Segment> = found
        .iter()
        .map(|l| {
            Segment::new(
                l[0] as f64 / s,
                l[1] as f64 / s,
                l[2] as f64 / s,
                l[3] as f64 / s,
            )
        })
        .collect();
    let diag = (gray.cols() as f64).hypot(gray.rows() as f64);
    Ok(merge(pieces, diag, p))
}

/// A line being grown from pieces: direction, normal offset and extent along it.
#[derive(Debug, Clone)]
struct Cluster {
    /// Unit direction, with angle in [0, 180) degrees.
    dir: (f64, f64),
    /// Offset of the line along its normal (-dir.1, dir.0).
    offset: f64,
    /// Extent along `dir`.
    t0: f64,
    t1: f64,
    /// Total length merged in (the weight of its direction).
    weight: f64,
}

fn direction(s: &Segment) -> (f64, f64) {
    let (dx, dy) = (s.x2 - s.x1, s.y2 - s.y1);
    let len = dx.hypot(dy);
    let (mut ux, mut uy) = (dx / len, dy / len);
    // Fold into a half-turn so that both orientations of a segment agree.
    if uy < 0.0 || (uy == 0.0 && ux < 0.0) {
        ux = -ux;
        uy = -uy;
    }
    (ux, uy)
}

impl Cluster {
    fn of(s: &Segment) -> Cluster {
        let dir = direction(s);
        let n = (-dir.1, dir.0);
        let ta = s.x1 * dir.0 + s.y1 * dir.1;
        let tb = s.x2 * dir.0 + s.y2 * dir.1;
        Cluster {
            dir,
            offset: s.x1 * n.0 + s.y1 * n.1,
            t0: ta.min(tb),
            t1: ta.max(tb),
            weight: s.length(),
        }
    }

    fn normal(&self) -> (f64, f64) {
        (-self.dir.1, self.dir.0)
    }

    fn endpoints(&self) -> [(f64, f64); 2] {
        let n = self.normal();
        let at = |t: f64| {
            (
                self.dir.0 * t + n.0 * self.offset,
                self.dir.1 * t + n.1 * self.offset,
            )
        };
        [at(self.t0), at(self.t1)]
    }

    fn segment(&self) -> Segment {
        let [a, b] = self.endpoints();
        Segment::new(a.0, a.1, b.0, b.1)
    }

    fn joins(&self, other: &Cluster, angle_tol: f64, offset_tol: f64, gap: f64) -> bool {
        let cos = (self.dir.0 * other.dir.0 + self.dir.1 * other.dir.1).abs();
        if cos < angle_tol.to_radians().cos() {
            return false;
        }
        let n = self.normal();
        let near = other
            .endpoints()
            .iter()
            .all(|p| (p.0 * n.0 + p.1 * n.1 - self.offset).abs() <= offset_tol);
        let on = other
            .endpoints()
            .map(|p| p.0 * self.dir.0 + p.1 * self.dir.1);
        let (o0, o1) = (on[0].min(on[1]), on[0].max(on[1]));
        near && o0 <= self.t1 + gap && o1 >= self.t0 - gap
    }

    /// Absorbs `other`: length-weighted direction and offset, the union of extents.
    fn absorb(&mut self, other: &Cluster) {
        let mut od = other.dir;
        if self.dir.0 * od.0 + self.dir.1 * od.1 < 0.0 {
            od = (-od.0, -od.1);
        }
        let w = self.weight + other.weight;
        let dx = (self.dir.0 * self.weight + od.0 * other.weight) / w;
        let dy = (self.dir.1 * self.weight + od.1 * other.weight) / w;
        let len = dx.hypot(dy);
        let ends: Vec<(f64, f64)> = self
            .endpoints()
            .into_iter()
            .chain(other.endpoints())
            .collect();
        let mid = ends.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let mid = (mid.0 / 4.0, mid.1 / 4.0);
        let mut merged = Cluster::of(&Segment::new(
            mid.0,
            mid.1,
            mid.0 + dx / len,
            mid.1 + dy / len,
        ));
        let ts: Vec<f64> = ends
            .iter()
            .map(|p| p.0 * merged.dir.0 + p.1 * merged.dir.1)
            .collect();
        merged.t0 = ts.iter().cloned().fold(f64::INFINITY, f64::min);
        merged.t1 = ts.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        merged.weight = w;
        *self = merged;
    }
}

/// Merges pieces that lie on the same line (see the module's tolerances), drops short
/// ones and keeps the longest `max_lines`. `diag` is the image diagonal in pixels.
pub fn merge(pieces: Vec<Segment>, diag: f64, p: &LineParams) -> Vec<Segment> {
    let mut clusters: Vec<Cluster> = pieces
        .iter()
        .filter(|s| s.length() > 0.0)
        .map(Cluster::of)
        .collect();
    clusters.sort_by(|a, b| b.weight.total_cmp(&a.weight));
    let gap = p.gap_frac * diag;
    loop {
        let mut out: Vec<Cluster> = Vec::with_capacity(clusters.len());
        let mut changed = false;
        for c in clusters {
            match out
                .iter_mut()
                .find(|o| o.joins(&c, p.angle_tol_deg, p.offset_tol_px, gap))
            {
                Some(o) => {
                    o.absorb(&c);
                    changed = true;
                }
                None => out.push(c),
            }
        }
        clusters = out;
        if !changed {
            break;
        }
    }
    let mut lines: Vec<Segment> = clusters
        .iter()
        .map(Cluster::segment)
        .filter(|s| s.length() >= p.min_len_frac * diag)
        .collect();
    lines.sort_by(|a, b| b.length().total_cmp(&a.length()));
    lines.truncate(p.max_lines);
    lines
}

/// Drops the lines that lie wholly inside a subject's box (both ends, with 5 % of slack):
/// those are the subject's own outline (a body's edges), not prominent lines of the
/// scene. A horizon passing behind a person reaches out of the box and stays.
pub(crate) fn outside_subjects(
    lines: Vec<Segment>,
    subjects: &[crate::compose::Subject],
) -> Vec<Segment> {
    let inside = |b: &crate::compose::Rect, x: f64, y: f64| {
        let (gx, gy) = (0.05 * b.w, 0.05 * b.h);
        x >= b.x - gx && x <= b.x + b.w + gx && y >= b.y - gy && y <= b.y + b.h + gy
    };
    lines
        .into_iter()
        .filter(|l| {
            !subjects
                .iter()
                .any(|s| inside(&s.bbox, l.x1, l.y1) && inside(&s.bbox, l.x2, l.y2))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIAG: f64 = 1468.6;

    #[test]
    fn collinear_pieces_become_one_segment() {
        let pieces = vec![
            Segment::new(0.0, 240.0, 300.0, 241.0),
            Segment::new(340.0, 241.5, 700.0, 242.0),
            Segment::new(760.0, 243.0, 1280.0, 244.0),
        ];
        let lines = merge(pieces, DIAG, &LineParams::default());
        assert_eq!(lines.len(), 1, "{lines:?}");
        let l = lines[0];
        assert!(l.x1.min(l.x2) < 1.0 && l.x1.max(l.x2) > 1279.0, "{l:?}");
        assert!(l.angle_deg() < 1.0);
    }

    #[test]
    fn a_subjects_own_edges_are_not_scene_lines() {
        let body =
            crate::compose::Subject::boxed(crate::compose::Rect::new(500.0, 200.0, 200.0, 500.0));
        let lines = vec![
            Segment::new(505.0, 220.0, 505.0, 680.0),
            Segment::new(0.0, 250.0, 1280.0, 252.0),
        ];
        let kept = outside_subjects(lines, &[body]);
        assert_eq!(kept, vec![Segment::new(0.0, 250.0, 1280.0, 252.0)]);
    }

    #[test]
    fn parallel_lines_far_apart_stay_apart() {
        let pieces = vec![
            Segment::new(0.0, 240.0, 1280.0, 240.0),
            Segment::new(0.0, 480.0, 1280.0, 480.0),
            Segment::new(640.0, 0.0, 640.0, 720.0),
        ];
        assert_eq!(merge(pieces, DIAG, &LineParams::default()).len(), 3);
    }

    #[test]
    fn both_edges_of_a_thick_line_merge_and_short_bits_drop() {
        let pieces = vec![
            Segment::new(400.0, 0.0, 400.0, 720.0),
            Segment::new(406.0, 720.0, 406.0, 0.0),
            Segment::new(900.0, 100.0, 920.0, 100.0),
        ];
        let lines = merge(pieces, DIAG, &LineParams::default());
        assert_eq!(lines.len(), 1);
        assert!((lines[0].x1 - 403.0).abs() < 1.0, "{lines:?}");
    }
}
