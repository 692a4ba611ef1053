//! Predicting the frame after a move, and planning the move with the best predicted E.
//!
//! Each subject is put back into the camera's space at a distance estimated from its
//! size (a face box is taken as 0.20 m tall; a subject without a face as 0.9 m), the
//! move is applied (translate in the body frame, then turn), and the subject projected
//! again. A line on a subject moves with it; other lines are taken as far away, so only
//! turning moves them. The plan is the move
//! (dz, dlateral, dyaw, dforward) with the highest predicted E, less a small cost per
//! metre and degree so that of equal views the nearest wins.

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
    // is taken as far away (the horizon, a distant building).
    let depth_of = |l: &Segment| {
        let (mx, my) = ((l.x1 + l.x2) / 2.0, (l.y1 + l.y2) / 2.0);
        layout
            .subjects
            .iter()
            .find(|s| {
                let b = s.bbox;
                let (gx, gy) = (0.1 * b.w, 0.1 * b.h);
                mx >= b.x - gx && mx <= b.x + b.w + gx && my >= b.y - gy && my <= b.y + b.h + gy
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

/// The best move: a coarse grid over height, heading and distance (when `coarse`), the
/// `warm` start, then a pattern search on all four axes with halving steps.
pub fn plan(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    limits: MoveLimits,
    warm: Option<Move>,
    coarse: bool,
) -> (Move, f64) {
    let (mv, _, e) = plan_tilted(
        layout,
        style,
        cam,
        limits,
        warm.map(|w| (w, 0.0)),
        coarse,
        None,
    );
    (mv, e)
}

/// A gimbal as the plan may turn it: its pitch now and its range, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltRange {
    /// Pitch now, degrees, positive up.
    pub at_deg: f64,
    /// Lowest and highest pitch, degrees.
    pub range_deg: (f64, f64),
}

impl TiltRange {
    fn clamp(&self, by: f64) -> f64 {
        by.clamp(
            (self.range_deg.0 - self.at_deg).min(0.0),
            (self.range_deg.1 - self.at_deg).max(0.0),
        )
    }
}

/// The best move with the gimbal's turn (degrees, 0 without a gimbal), and its value.
/// With a gimbal the coarse grid places the subjects vertically by tilt, at the height
/// the drone holds (climbing only where the tilt cannot reach), and the pattern search
/// tries the tilt before the climb, which costs more: the height changes only where the
/// tilt cannot reach, or where the view from another height is better (a group's faces
/// line up from their own height, which no tilt gives).
/// Without one it is the four-axis plan exactly.
pub fn plan_tilted(
    layout: &Layout,
    style: &crate::compose::Style,
    cam: &CameraModel,
    limits: MoveLimits,
    warm: Option<(Move, f64)>,
    coarse: bool,
    gimbal: Option<TiltRange>,
) -> (Move, f64, f64) {
    let clamp = |m: Move, by: f64| (limits.clamp(m), gimbal.map_or(0.0, |g| g.clamp(by)));
    let eval = |m: Move, by: f64| {
        let (m, by) = clamp(m, by);
        let tilt = gimbal.map(|g| Tilt {
            from_deg: g.at_deg,
            by_deg: by,
        });
        value_tilted(layout, style, cam, m, tilt)
    };
    let mut best = ([0.0; 4], 0.0, eval([0.0; 4], 0.0));
    if let Some((w, by)) = warm {
        let (w, by) = clamp(w, by);
        let e = eval(w, by);
        if e > best.2 {
            best = (w, by, e);
        }
    }
    if coarse {
        for iz in -5..=5 {
            for iy in -7..=7 {
                for ifw in -4..=4 {
                    // With a gimbal the grid's vertical axis is the tilt, 3 degrees a
                    // step, at the height the drone holds; the height where the tilt
                    // cannot reach that far.
                    let (dz, by) = match gimbal {
                        None => (0.2 * iz as f64, 0.0),
                        Some(g) => {
                            let by = 3.0 * iz as f64;
                            let reached = (g.clamp(by) - by).abs() < 1e-9;
                            (if reached { 0.0 } else { 0.2 * iz as f64 }, by)
                        }
                    };
                    let (m, by) = clamp([dz, 0.0, 5.0 * iy as f64, 0.5 * ifw as f64], by);
                    let e = eval(m, by);
                    if e > best.2 {
                        best = (m, by, e);
                    }
                }
            }
        }
    }
    let mut step = [0.1, 0.25, 2.5, 0.25];
    let mut tilt_step = 1.5;
    for _ in 0..5 {
        loop {
            let mut improved = false;
            if gimbal.is_some() {
                for sign in [-1.0, 1.0] {
                    let (m, by) = clamp(best.0, best.1 + sign * tilt_step);
                    let e = eval(m, by);
                    if e > best.2 + 1e-9 {
                        best = (m, by, e);
                        improved = true;
                    }
                }
            }
            for axis in 0..4 {
                for sign in [-1.0, 1.0] {
                    let mut m = best.0;
                    m[axis] += sign * step[axis];
                    let (m, by) = clamp(m, best.1);
                    let e = eval(m, by);
                    if e > best.2 + 1e-9 {
                        best = (m, by, e);
                        improved = true;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        step = step.map(|s| s / 2.0);
        tilt_step /= 2.0;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::Style;

    fn cam() -> CameraModel {
        CameraModel::new(1280.0, 720.0, 80.0)
    }

    /// A plan's limits well inside a flight volume.
    fn limits() -> MoveLimits {
        MoveLimits {
            dz: (-1.0, 1.5),
            lateral: 1.5,
            yaw: 35.0,
            forward: 2.0,
        }
    }

    fn person_at(u: f64, v: f64, face_px: f64) -> Subject {
        let face = Rect::new(u - face_px / 2.0, v - face_px / 2.0, face_px, face_px);
        crate::vision::body::person_from_face(face, 1280.0, 720.0).unwrap()
    }

    #[test]
    fn turning_right_moves_subjects_left_and_closing_in_grows_them() {
        let l = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![person_at(640.0, 300.0, 60.0)],
            lines: vec![],
        };
        let turned = predict(&l, &cam(), [0.0, 0.0, 10.0, 0.0]).unwrap();
        let a = turned.subjects[0].anchor.unwrap();
        let want = 640.0 - cam().focal * 10f64.to_radians().tan();
        assert!((a.x - want).abs() < 1.0, "{} vs {want}", a.x);
        let d = distance(&l.subjects[0], &cam());
        let closer = predict(&l, &cam(), [0.0, 0.0, 0.0, d / 2.0]).unwrap();
        let f = closer.subjects[0].face.unwrap();
        assert!((f.h - 120.0).abs() < 0.5, "{f:?}");
        assert!(
            predict(&l, &cam(), [0.0, 0.0, 0.0, d]).is_none(),
            "too close"
        );
        let up = predict(&l, &cam(), [0.3, 0.0, 0.0, 0.0]).unwrap();
        assert!(
            up.subjects[0].anchor.unwrap().y > 300.0,
            "climbing lowers the subject in the frame"
        );
    }

    #[test]
    fn the_mirror_turn_puts_a_lone_subject_on_the_other_third() {
        let thirds = Style::builtin("single-thirds").unwrap();
        let on_right_third = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![person_at(1280.0 * 2.0 / 3.0, 240.0, 50.0)],
            lines: vec![],
        };
        let turn = mirror_turn(&on_right_third, &thirds, &cam()).unwrap();
        let want = 2.0 * (1280.0 / 6.0 / cam().focal).atan().to_degrees();
        assert!(
            (turn - want).abs() < 1e-9 && turn > 30.0,
            "{turn} vs {want}"
        );
        let after = predict(&on_right_third, &cam(), [0.0, 0.0, turn, 0.0]).unwrap();
        let x = after.subjects[0].anchor.unwrap().x;
        assert!((x - 1280.0 / 3.0).abs() < 1.0, "{x}");
        // Nothing to mirror: a centred subject, two subjects, or a style without points.
        let centred = Layout {
            subjects: vec![person_at(660.0, 240.0, 50.0)],
            ..on_right_third.clone()
        };
        assert_eq!(mirror_turn(&centred, &thirds, &cam()), None);
        let two = Layout {
            subjects: vec![person_at(853.0, 240.0, 50.0), person_at(400.0, 240.0, 50.0)],
            ..on_right_third.clone()
        };
        assert_eq!(mirror_turn(&two, &thirds, &cam()), None);
        let group = Style::builtin("group").unwrap();
        assert_eq!(mirror_turn(&on_right_third, &group, &cam()), None);
    }

    #[test]
    fn the_plan_puts_a_lone_face_on_a_power_point() {
        let l = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![person_at(640.0, 300.0, 50.0)],
            lines: vec![],
        };
        let style = Style::builtin("single-thirds").unwrap();
        let (mv, e) = plan(&l, &style, &cam(), limits(), None, true);
        let after = predict(&l, &cam(), mv).unwrap();
        let s = score(&after, &style);
        assert!(s.e > 0.97 && e > 0.96, "{s:?} after {mv:?}");
        assert!(s.e > score(&l, &style).e);
    }

    #[test]
    fn no_plan_takes_a_subject_out_of_the_frame() {
        // Two people framed and a third just found at the left edge.
        let l = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![
                person_at(20.0, 260.0, 50.0),
                person_at(560.0, 270.0, 45.0),
                person_at(740.0, 280.0, 42.0),
            ],
            lines: vec![],
        };
        // Turning right would push the third out (and the scorer would drop them).
        assert!(predict(&l, &cam(), [0.0, 0.0, 5.0, 0.0]).is_none());
        assert!(predict(&l, &cam(), [0.0, 0.0, -5.0, 0.0]).is_some());
        let style = Style::builtin("group").unwrap();
        let (mv, _) = plan(&l, &style, &cam(), limits(), None, true);
        let after = predict(&l, &cam(), mv).unwrap();
        assert_eq!(after.subjects.len(), 3);
        for s in &after.subjects {
            let a = s.anchor.unwrap();
            assert!((0.0..=1280.0).contains(&a.x), "{mv:?}: {a:?}");
        }
    }

    #[test]
    fn a_tilt_moves_subjects_vertically_by_focal_tan_and_is_undone_by_the_opposite_tilt() {
        let l = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![person_at(640.0, 360.0, 60.0)],
            lines: vec![Segment::new(100.0, 500.0, 1100.0, 500.0)],
        };
        let c = cam();
        let up = Tilt {
            from_deg: 0.0,
            by_deg: 10.0,
        };
        let after = predict_tilted(&l, &c, [0.0; 4], Some(up)).unwrap();
        let a = after.subjects[0].anchor.unwrap();
        let was = l.subjects[0].anchor_or_center();
        // A pitch up moves what is in view down the frame, by focal * tan near the centre
        // (and the same whatever its depth: a far line moves as much).
        let want =
            c.focal * (((was.y - 360.0) / c.focal).atan() + 10f64.to_radians()).tan() + 360.0;
        assert!((a.y - want).abs() < 0.5, "{} vs {want}", a.y);
        assert!((a.x - was.x).abs() < 1e-6, "a tilt is vertical only");
        assert!(
            after.lines[0].y1 > 500.0 + c.focal * 0.1,
            "{:?}",
            after.lines[0]
        );
        // From the tilted camera, tilting back restores the view.
        let back = Tilt {
            from_deg: 10.0,
            by_deg: -10.0,
        };
        let again = predict_tilted(&after, &c, [0.0; 4], Some(back)).unwrap();
        let b = again.subjects[0].anchor.unwrap();
        assert!(
            (b.y - was.y).abs() < 0.5 && (b.x - was.x).abs() < 0.5,
            "{b:?} vs {was:?}"
        );
        // No tilt: exactly the four-axis prediction.
        let level = Tilt {
            from_deg: 0.0,
            by_deg: 0.0,
        };
        let same = predict_tilted(&l, &c, [0.2, 0.1, 5.0, 0.3], Some(level)).unwrap();
        let plain = predict(&l, &c, [0.2, 0.1, 5.0, 0.3]).unwrap();
        let (p, q) = (
            same.subjects[0].anchor.unwrap(),
            plain.subjects[0].anchor.unwrap(),
        );
        assert!((p.x - q.x).abs() < 1e-9 && (p.y - q.y).abs() < 1e-9);
    }

    #[test]
    fn with_a_gimbal_the_plan_places_the_subject_by_tilt_and_climbs_only_past_its_range() {
        // A face low in the frame: single-thirds wants it on the upper third.
        let l = Layout {
            width: 1280.0,
            height: 720.0,
            subjects: vec![person_at(853.0, 480.0, 50.0)],
            lines: vec![],
        };
        let style = Style::builtin("single-thirds").unwrap();
        let c = cam();
        let (fixed, _) = plan(&l, &style, &c, limits(), None, true);
        assert!(fixed[0] < -0.2, "without a gimbal it descends: {fixed:?}");
        let free = TiltRange {
            at_deg: -8.0,
            range_deg: (-90.0, 30.0),
        };
        let (mv, by, e) = plan_tilted(&l, &style, &c, limits(), None, true, Some(free));
        assert!(
            mv[0].abs() < fixed[0].abs() / 2.0,
            "the tilt does most of it: {mv:?} against {fixed:?}"
        );
        assert!(by < -3.0, "it tilts down: {by}");
        assert!(e > 0.95, "{e}");
        let after = predict_tilted(
            &l,
            &c,
            mv,
            Some(Tilt {
                from_deg: -8.0,
                by_deg: by,
            }),
        )
        .unwrap();
        let (y, was) = (
            after.subjects[0].face.unwrap().y,
            l.subjects[0].face.unwrap().y,
        );
        assert!(
            y < was - 10.0,
            "the face is raised up the frame: {was} -> {y}"
        );
        // At the lower end of its range already: the tilt cannot reach, so it descends.
        let stuck = TiltRange {
            at_deg: -8.0,
            range_deg: (-8.0, 30.0),
        };
        let (mv, by, _) = plan_tilted(&l, &style, &c, limits(), None, true, Some(stuck));
        assert!(by.abs() < 1.0, "no more than a nudge of the tilt: {by}");
        assert!(mv[0] < -0.2, "throttle where the tilt cannot reach: {mv:?}");
    }
}
