//! Ground truth from the scene's geometry: where each subject's face and body land in
//! the image, and the prominent lines (the horizon, the upright edges of structures).
//! Used by `--detector truth`, the oracle and the tests.

use super::camera::{lift, Camera, V2, V3};
use super::world::{
    faces_within, profile_box, PersonPose, Quad, World, FACE_BOX, MAX_FACE_ANGLE_DEG,
    PERSON_HALF_DEPTH, PERSON_HALF_WIDTH,
};
use crate::compose::{Layout, Point, Rect, Segment, Subject};
use crate::drone::Frame;
use crate::vision::{Detector, SubjectSource, VisionError};

/// Beyond `MAX_FACE_ANGLE_DEG` and up to this angle the face is seen side-on, degrees;
/// beyond it only the back of the head shows.
pub(crate) const MAX_PROFILE_ANGLE_DEG: f64 = 120.0;

fn bbox(points: &[(f64, f64)]) -> Rect {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}

fn project_all(cam: &Camera, pts: &[V3]) -> Option<Vec<(f64, f64)>> {
    pts.iter()
        .map(|p| cam.project(*p).map(|(u, v, _)| (u, v)))
        .collect()
}

fn facing_camera(cam: &Camera, at: V2, facing: V2, max_deg: f64) -> bool {
    faces_within(cam.pos.xy(), at, facing, max_deg)
}

/// The face quad the camera sees of a person, with its face box: the front when they
/// face within `MAX_FACE_ANGLE_DEG` of it, the side toward it up to
/// `MAX_PROFILE_ANGLE_DEG`, none from behind.
fn seen_face(cam: &Camera, p: &PersonPose) -> Option<(Quad, (f64, f64, f64, f64))> {
    if facing_camera(cam, p.at, p.facing, MAX_FACE_ANGLE_DEG) {
        return Some((p.face_quad, FACE_BOX));
    }
    if !facing_camera(cam, p.at, p.facing, MAX_PROFILE_ANGLE_DEG) {
        return None;
    }
    let right = V2::new(p.facing.y, -p.facing.x);
    let to = cam.pos.xy() - p.at;
    Some(if right.dot(&to) >= 0.0 {
        (p.side_quads[0], profile_box(false))
    } else {
        (p.side_quads[1], profile_box(true))
    })
}

/// The subjects a perfect detector would report: people whose face, frontal or side-on,
/// is turned toward the camera and lies in the frame, and circle boards in view.
pub fn subjects(cam: &Camera, world: &World) -> Vec<Subject> {
    let (w, h) = (cam.width as f64, cam.height as f64);
    let mut out = Vec::new();
    for p in &world.people {
        let Some((q, (s0, t0, s1, t1))) = seen_face(cam, p) else {
            continue;
        };
        let at = |s: f64, t: f64| q.origin + q.edge_u * s + q.edge_v * t;
        let Some(face_px) = project_all(cam, &[at(s0, t0), at(s1, t0), at(s1, t1), at(s0, t1)])
        else {
            continue;
        };
        let face = bbox(&face_px);
        let c = face.center();
        if c.x < 0.0 || c.y < 0.0 || c.x >= w || c.y >= h {
            continue;
        }
        let right = V2::new(p.facing.y, -p.facing.x);
        let mut corners = Vec::with_capacity(8);
        for (sr, sf) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            for z in [0.0, p.height] {
                let foot =
                    p.at + right * (sr * PERSON_HALF_WIDTH) + p.facing * (sf * PERSON_HALF_DEPTH);
                corners.push(lift(foot, z));
            }
        }
        let Some(body_px) = project_all(cam, &corners) else {
            continue;
        };
        let Some(body) = bbox(&body_px).clip(w, h) else {
            continue;
        };
        out.push(Subject {
            bbox: body,
            face: Some(face),
            anchor: Some(Point::new(c.x, c.y)),
            weight: 1.0,
        });
    }
    for b in &world.boards {
        if !facing_camera(cam, b.center.xy(), b.facing, 80.0)
            && !facing_camera(cam, b.center.xy(), -b.facing, 80.0)
        {
            continue;
        }
        let right = V3::new(b.facing.y, -b.facing.x, 0.0) * b.radius;
        let up = V3::new(0.0, 0.0, b.radius);
        let pts = [
            b.center - right,
            b.center + right,
            b.center + up,
            b.center - up,
        ];
        let (Some(px), Some(c)) = (project_all(cam, &pts), cam.project(b.center)) else {
            continue;
        };
        if c.0 < 0.0 || c.1 < 0.0 || c.0 >= w || c.1 >= h {
            continue;
        }
        let Some(bbox) = bbox(&px).clip(w, h) else {
            continue;
        };
        out.push(Subject {
            bbox,
            face: None,
            anchor: Some(Point::new(c.0, c.1)),
            weight: 1.0,
        });
    }
    out
}

/// Clips a segment to the image (Liang-Barsky); `None` if nothing is inside.
pub(crate) fn clip_segment(a: (f64, f64), b: (f64, f64), w: f64, h: f64) -> Option<Segment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0), (dx, w - a.0), (-dy, a.1), (dy, h - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 < t1).then(|| Segment::new(a.0 + t0 * dx, a.1 + t0 * dy, a.0 + t1 * dx, a.1 + t1 * dy))
}

/// The prominent lines as geometry places them: the horizon (where the ground meets the
/// sky, far away) and the outermost upright edges of each structure.
pub fn lines(cam: &Camera, world: &World) -> Vec<Segment> {
    let (w, h) = (cam.width as f64, cam.height as f64);
    let mut out = Vec::new();
    // The horizon through two far points 45 degrees either side of the view: level for
    // a level camera, sloped for a body-mounted one rolled with the airframe.
    if cam.forward.xy().norm() > 1e-9 {
        let fwd = cam.forward.xy().normalize();
        let side = V2::new(fwd.y, -fwd.x);
        let far = |s: f64| lift(cam.pos.xy() + (fwd + side * s) * 1e5, 0.0);
        if let (Some(a), Some(b)) = (cam.project(far(-1.0)), cam.project(far(1.0))) {
            if let Some(seg) = clip_segment((a.0, a.1), (b.0, b.1), w, h) {
                out.push(seg);
            }
        }
    }
    for edges in world.vertical_edges.chunks(4) {
        let mut seen: Vec<Segment> = edges
            .iter()
            .filter_map(|(lo, hi)| {
                let (a, b) = (cam.to_camera(*lo), cam.to_camera(*hi));
                (a[2] > 0.1 && b[2] > 0.1).then(|| (cam.pixel(a), cam.pixel(b)))
            })
            .filter_map(|(a, b)| clip_segment(a, b, w, h))
            .collect();
        seen.sort_by(|a, b| (a.x1 + a.x2).total_cmp(&(b.x1 + b.x2)));
        match seen.as_slice() {
            [] => {}
            [one] => out.push(*one),
            [first, .., last] => {
                if ((last.x1 + last.x2) - (first.x1 + first.x2)).abs() / 2.0 < 12.0 {
                    out.push(*first);
                } else {
                    out.push(*first);
                    out.push(*last);
                }
            }
        }
    }
    let diag = w.hypot(h);
    out.retain(|s| s.length() >= 0.08 * diag);
    out
}

/// Frames whose truth is kept for the truth detector (the vision worker looks at the
/// newest frame the core took, so a few suffice).
const TRUTH_KEPT: usize = 16;

/// What the simulator's newest frames really show, by frame number: written by the
/// simulator as it hands a frame out, read by the truth detector on the vision worker.
#[derive(Debug, Clone, Default)]
pub struct TruthFeed(std::sync::Arc<parking_lot::Mutex<std::collections::VecDeque<(u64, Layout)>>>);

impl TruthFeed {
    /// Keeps the truth of frame `index`.
    pub fn put(&self, index: u64, truth: Layout) {
        let mut kept = self.0.lock();
        if kept.len() == TRUTH_KEPT {
            kept.pop_front();
        }
        kept.push_back((index, truth));
    }

    /// The truth of frame `index`, while it is kept.
    pub fn of(&self, index: u64) -> Option<Layout> {
        let kept = self.0.lock();
        kept.iter()
            .find(|(i, _)| *i == index)
            .map(|(_, t)| t.clone())
    }
}

/// The truth detector: subjects and lines from the scene's geometry, no pixel read.
pub struct TruthSource {
    feed: TruthFeed,
}

impl TruthSource {
    /// A truth detector reading `feed`.
    pub fn new(feed: TruthFeed) -> TruthSource {
        TruthSource { feed }
    }
}

impl SubjectSource for TruthSource {
    fn detector(&self) -> Detector {
        Detector::Truth
    }

    fn look(&mut self, frame: &Frame) -> Result<Layout, VisionError> {
        self.feed.of(frame.index).ok_or_else(|| {
            VisionError::Worker(format!(
                "the simulator kept no truth for frame {} (only its newest {TRUTH_KEPT})",
                frame.index
            ))
        })
    }

    /// The truth holds the circle target whenever the scene has one: nothing to switch.
    fn set_circles(&mut self, _on: bool) {}

    fn reset(&mut self) {}
}
