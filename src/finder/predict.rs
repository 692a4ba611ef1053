//! Predicting the frame after a move, and planning the move with the best predicted E.
//!
//! Each subject is put back into the camera's space at a distance estimated from its
//! size (a face box is taken as 0.20 m tall; a subject without a face as 0.9 m), the
//! move is applied (translate in the body frame, then turn), and the subject projected
//! again. A line on a subject moves with it; other lines are taken as far away, so only
//! turning moves them. The plan is the move
//! (dz, dlateral, dyaw, dforward) with the highest predicted E, less a small cost per
//! metre and degree so that of equal views the nearest wins.

mod plan;

pub use plan::{plan, plan_tilted, tilt_from_here, TiltRange};

use super::{CameraModel, View};
use crate::compose::{score, Layout, Point, Rect, Segment, Subject};

/// Assumed height of the face box the cascade finds, m.
pub const FACE_BOX_M: f64 = 0.20;
/// Assumed height of a subject with no face, m.
pub(crate) const OBJECT_M: f64 = 0.9;
/// Closest the plan may bring the drone to a subject, m.
pub(crate) const MIN_DISTANCE_M: f64 = 1.2;
/// Cost per unit of move: dz m, dlateral m, dyaw deg, dforward m.
pub(crate) const MOVE_COST: [f64; 4] = [0.004, 0.03, 0.0004, 0.006];
/// Cost per degree of gimbal turn: a tenth of a metre of climb moves a subject 3 m away
/// by about 1.9 degrees and costs 0.0004; the same by tilt costs half that, so of two
/// equal views the plan takes the tilt (it is quicker and moves nothing).
pub(crate) const TILT_COST: f64 = 0.0001;

/// How much longer than a subject's box (in width and in height) a line on it may be.
const LINE_ON_SUBJECT: f64 = 1.5;

/// A move in the body frame: dz (m, up), dlateral (m, right), dyaw (deg, clockwise),
/// dforward (m).
pub(crate) type Move = [f64; 4];

/// The distance of a subject, m, from its size in the image.
pub fn distance(s: &Subject, cam: &CameraModel) -> f64 {
    match s.face {
        Some(f) if f.h > 0.0 => cam.focal * FACE_BOX_M / f.h,
        _ => cam.focal * OBJECT_M / s.bbox.h.max(1.0),
    }
}

struct Projector {
    cam: CameraModel,
    mv: Move,
    cos: f64,
    sin: f64,
    /// With a gimbal: the cosine and sine of the camera's pitch before and after.
    pitch: Option<[(f64, f64); 2]>,
}

impl Projector {
    fn new(cam: CameraModel, mv: Move, tilt: Option<Tilt>) -> Projector {
        let a = mv[2].to_radians();
        let cos_sin = |deg: f64| {
            let r = deg.to_radians();
            (r.cos(), r.sin())
        };
        Projector {
            cam,
            mv,
            cos: a.cos(),
            sin: a.sin(),
            pitch: tilt.map(|t| [cos_sin(t.from_deg), cos_sin(t.from_deg + t.by_deg)]),
        }
    }

    /// Moves an image point at depth `d`; `None` if it would end up behind the camera.
    /// With a gimbal the point is first turned level (the camera's pitch before), moved,
    /// and turned into the camera's pitch after: a pitch up by `a` moves a subject near
    /// the centre down the frame by about `focal * tan(a)`.
    fn point(&self, u: f64, v: f64, d: f64) -> Option<(f64, f64)> {
        let (cx, cy, f) = (self.cam.width / 2.0, self.cam.height / 2.0, self.cam.focal);
        let (x, y, z) = match self.pitch {
            None => (
                (u - cx) * d / f - self.mv[1],
                -(v - cy) * d / f - self.mv[0],
                d - self.mv[3],
            ),
            Some([(c0, s0), _]) => {
                let (yc, zc) = (-(v - cy) * d / f, d);
                (
                    (u - cx) * d / f - self.mv[1],
                    yc * c0 + zc * s0 - self.mv[0],
                    -yc * s0 + zc * c0 - self.mv[3],
                )
            }
        };
        let (x, z) = (x * self.cos - z * self.sin, x * self.sin + z * self.cos);
        let (y, z) = match self.pitch {
            None => (y, z),
            Some([_, (c1, s1)]) => (y * c1 - z * s1, y * s1 + z * c1),
        };
        (z > 0.3).then(|| (cx + f * x / z, cy - f * y / z))
    }

    fn rect(&self, r: Rect, d: f64) -> Option<Rect> {
        let a = self.point(r.x, r.y, d)?;
        let b = self.point(r.x + r.w, r.y + r.h, d)?;
        Some(Rect::new(
            a.0.min(b.0),
            a.1.min(b.1),
            (b.0 - a.0).abs(),
            (b.1 - a.1).abs(),
        ))
    }
}

/// A turn of the camera's gimbal with a move: where it points before, and by how much it
/// turns, degrees (positive up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tilt {
    /// The camera's pitch before the move, degrees, positive up.
    pub from_deg: f64,
    /// The turn, degrees, positive up.
    pub by_deg: f64,
}

/// The layout predicted after `mv`; `None` if a subject would come too close or leave
/// the frame.
pub(crate) fn predict(layout: &Layout, cam: &CameraModel, mv: Move) -> Option<Layout> {
    predict_tilted(layout, cam, mv, None)
}

/// The layout predicted after `mv` with the gimbal turned by `tilt` (`None`: a camera
/// without a gimbal, taken as level).
pub(crate) fn predict_tilted(
    layout: &Layout,
    cam: &CameraModel,
    mv: Move,
    tilt: Option<Tilt>,
) -> Option<Layout> {
    let p = Projector::new(*cam, mv, tilt);
    let mut subjects = Vec::with_capacity(layout.subjects.len());
    for s in &layout.subjects {
        let d = distance(s, cam);
        if d - mv[3] < MIN_DISTANCE_M {
            return None;
        }
        let a = s.anchor_or_center();
        let (ax, ay) = p.point(a.x, a.y, d)?;
        let inside = |x: f64, y: f64| {
            (0.0..=layout.width).contains(&x) && (0.0..=layout.height).contains(&y)
        };
        if inside(a.x, a.y) && !inside(ax, ay) {
            // The subject would leave the frame: the scorer would drop them, and a plan
            // that gains by losing someone in view is no plan.
            return None;
        }
        subjects.push(Subject {
            bbox: p.rect(s.bbox, d)?,
            face: match s.face {
                Some(f) => Some(p.rect(f, d)?),
                None => None,
            },
            anchor: Some(Point::new(ax, ay)),
            weight: s.weight,
        });
    }
    // A line on a subject (an edge of a body) is as far as the subject; any other line
    // is taken as far away (the horizon, a distant building). A line is on a subject
    // when its middle is on the subject's box and it is no longer than the box is wide
    // and tall, with a margin (the edge found may run on a little past the box): the
    // horizon behind a group crosses a body's box too, and moving it with that body
    // would hide every climb that puts the faces and the horizon on their thirds
    // together.
    let depth_of = |l: &Segment| {
        let (mx, my) = ((l.x1 + l.x2) / 2.0, (l.y1 + l.y2) / 2.0);
        let (span_x, span_y) = ((l.x2 - l.x1).abs(), (l.y2 - l.y1).abs());
        layout
            .subjects
            .iter()
            .find(|s| {
                let b = s.bbox;
                let (gx, gy) = (0.1 * b.w, 0.1 * b.h);
                let middle_on = mx >= b.x - gx
                    && mx <= b.x + b.w + gx
                    && my >= b.y - gy
                    && my <= b.y + b.h + gy;
                middle_on && span_x <= LINE_ON_SUBJECT * b.w && span_y <= LINE_ON_SUBJECT * b.h
            })
            .map_or(1000.0, |s| distance(s, cam))
    };
    let lines = layout
        .lines
        .iter()
        .filter_map(|l| {
            let d = depth_of(l);
            let a = p.point(l.x1, l.y1, d)?;
            let b = p.point(l.x2, l.y2, d)?;
            Some(Segment::new(a.0, a.1, b.0, b.1))
        })
        .collect();
    Some(Layout {
        width: layout.width,
        height: layout.height,
        subjects,
        lines,
    })
}

/// Smallest turn, degrees, worth a look at the mirrored view: a subject this close to
/// the centre is framed the same from either side.
pub(crate) const MIN_MIRROR_TURN_DEG: f64 = 8.0;

/// The turn, degrees clockwise, that puts a lone subject's anchor as far on the other
/// side of the frame's centre as it is now: the mirrored composition (a subject on the
/// left third instead of the right). `None` unless the style scores points against the
/// thirds and one subject is in view, or when the turn would be too small to matter.
///
/// The plan cannot score that view: what the turn brings into the frame (a building's
/// edge, say) is not in the layout, so only flying there and looking tells.
pub(crate) fn mirror_turn(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
) -> Option<f64> {
    if style.weights.rt <= 0.0 || style.thirds.point <= 0.0 {
        return None;
    }
    let [s] = layout.subjects.as_slice() else {
        return None;
    };
    let a = s.anchor_or_center();
    let angle = ((a.x - cam.width / 2.0) / cam.focal).atan().to_degrees();
    let turn = 2.0 * angle;
    (turn.abs() >= MIN_MIRROR_TURN_DEG).then_some(turn)
}

/// How far each axis may move in one plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveLimits {
    /// Lowest and highest dz, m.
    pub dz: (f64, f64),
    /// Largest |dlateral|, m.
    pub lateral: f64,
    /// Largest |dyaw|, degrees.
    pub yaw: f64,
    /// Largest |dforward|, m.
    pub forward: f64,
}

impl MoveLimits {
    /// Limits for the current pose: altitude kept within `z_range`.
    pub fn at(view: &View, z_range: (f64, f64)) -> MoveLimits {
        MoveLimits {
            dz: (z_range.0 - view.pose.z, z_range.1 - view.pose.z),
            lateral: 1.5,
            yaw: 35.0,
            forward: 2.0,
        }
    }

    fn clamp(&self, m: Move) -> Move {
        [
            m[0].clamp(self.dz.0.min(0.0), self.dz.1.max(0.0)),
            m[1].clamp(-self.lateral, self.lateral),
            m[2].clamp(-self.yaw, self.yaw),
            m[3].clamp(-self.forward, self.forward),
        ]
    }
}

/// Predicted E of a move, less its cost (`f64::NEG_INFINITY` if it cannot be flown).
pub fn value(layout: &Layout, style: &crate::compose::Style, cam: &CameraModel, mv: Move) -> f64 {
    value_tilted(layout, style, cam, mv, None)
}

/// Predicted E of a move with a turn of the gimbal, less the cost of both.
pub fn value_tilted(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    mv: Move,
    tilt: Option<Tilt>,
) -> f64 {
    match predict_tilted(layout, cam, mv, tilt) {
        Some(l) => {
            let cost: f64 = (0..4).map(|i| MOVE_COST[i] * mv[i].abs()).sum();
            let turn = tilt.map_or(0.0, |t| TILT_COST * t.by_deg.abs());
            score(&l, style).e - cost - turn
        }
        None => f64::NEG_INFINITY,
    }
}

#[cfg(test)]
mod tests;
