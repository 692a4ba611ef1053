//! Coaching for an operator who flies by hand: the servo's plan from the newest frame,
//! as advice. It never flies: the flight core publishes the advice, the screen draws it,
//! and the sticks stay the operator's.
//!
//! The plan is the servo's own (`predict::plan` within the servo's limits and the
//! geofence); a plan that gains less than the servo's `MIN_GAIN` over staying is "hold
//! here", as the servo would not fly it either.

use super::predict::{self, Move};
use super::servo::{plan_limits, DEADBAND, MIN_GAIN};
use super::View;
use crate::compose::Layout;
use crate::drone::Pose;

/// A full grid plan every this many frames; a pattern search from the last plan between.
const COARSE_EVERY: u32 = 8;

/// What the view finder would do from here.
#[derive(Debug, Clone, PartialEq)]
pub enum Advice {
    /// No subject in view: nothing to frame.
    NoSubject,
    /// The move that would improve the view.
    Move {
        /// dz (m, up), dlateral (m, right), dyaw (degrees, clockwise), dforward (m); an
        /// axis within the servo's dead band is 0.
        mv: [f64; 4],
        /// E of the view now.
        now: f64,
        /// E the plan predicts after the move.
        predicted: f64,
        /// Where the subjects would sit after the move, in this frame's pixels.
        layout: Layout,
        /// Where the drone would be.
        target: Pose,
    },
    /// The view is as good as the plan can make it.
    Hold {
        /// E of the view now.
        now: f64,
    },
}

/// The planner behind the advice, warm-started from its last plan.
#[derive(Debug, Default)]
pub struct Coach {
    warm: Option<Move>,
    plans: u32,
}

impl Coach {
    /// A coach with no plan yet.
    pub fn new() -> Coach {
        Coach::default()
    }

    /// The advice for `view`'s newest layout (`NoSubject` when it has none).
    pub fn advise(&mut self, view: &View) -> Advice {
        let Some(layout) = view.layout.filter(|l| !l.subjects.is_empty()) else {
            self.warm = None;
            return Advice::NoSubject;
        };
        let coarse = self.plans.is_multiple_of(COARSE_EVERY);
        self.plans += 1;
        let (mv, value) = predict::plan(
            layout,
            view.style,
            &view.camera,
            plan_limits(view),
            self.warm,
            coarse,
        );
        self.warm = Some(mv);
        let stay = predict::value(layout, view.style, &view.camera, [0.0; 4]);
        let mv = view.move_inside(mv);
        let mv: Move = std::array::from_fn(|i| {
            if mv[i].abs() > DEADBAND[i] {
                mv[i]
            } else {
                0.0
            }
        });
        // The move as it would be flown (dead band and fence): advised only while it
        // still predicts a better view than staying.
        let after = predict::predict(layout, &view.camera, mv)
            .map(|l| (crate::compose::score(&l, view.style).e, l));
        match after {
            Some((e, after)) if value - stay >= MIN_GAIN && e > stay && mv != [0.0; 4] => {
                Advice::Move {
                    mv,
                    now: view.score.e,
                    predicted: e,
                    layout: after,
                    target: view.pose.moved(mv[0], mv[1], mv[2], mv[3]),
                }
            }
            _ => Advice::Hold { now: view.score.e },
        }
    }
}

/// Where a subject stands on the ground, (east, north) m: along its bearing in the
/// frame, at the distance its size gives, from the drone at `pose`.
pub fn place(s: &crate::compose::Subject, cam: &super::CameraModel, pose: Pose) -> [f64; 2] {
    let d = predict::distance(s, cam);
    let a = s.anchor_or_center();
    let right = (a.x - cam.width / 2.0) * d / cam.focal;
    let at = pose.moved(0.0, right, 0.0, d);
    [at.x, at.y]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::{score, Rect, Style, Subject};
    use crate::drone::Fence;
    use crate::finder::CameraModel;

    fn cam() -> CameraModel {
        CameraModel::new(640.0, 360.0, 70.0)
    }

    fn person_at(u: f64, v: f64, face_px: f64) -> Subject {
        let face = Rect::new(u - face_px / 2.0, v - face_px / 2.0, face_px, face_px);
        Subject {
            bbox: Rect::new(u - face_px, v - face_px / 2.0, 2.0 * face_px, 5.0 * face_px),
            face: Some(face),
            anchor: None,
            weight: 1.0,
        }
    }

    fn advise(layout: &Layout, style: &Style) -> Advice {
        let fence = Fence::new(Some(([-20.0, -20.0, 0.0], [20.0, 20.0, 6.0])), 6.0, 30.0);
        let view = View {
            t: 0.0,
            dt: 0.05,
            layout: Some(layout),
            score: score(layout, style),
            style,
            pose: Pose::new(0.0, 0.0, 1.7, 0.0),
            velocity: [0.0; 3],
            camera: cam(),
            top_speed: 2.0,
            max_climb: 1.0,
            max_yaw_rate: 90.0,
            fence,
            gimbal: None,
        };
        Coach::new().advise(&view)
    }

    fn one(s: Subject) -> Layout {
        Layout {
            width: 640.0,
            height: 360.0,
            subjects: vec![s],
            lines: vec![],
        }
    }

    #[test]
    fn a_centred_face_is_advised_a_turn_that_puts_it_on_a_third_with_a_higher_e() {
        let style = Style::builtin("single-thirds").unwrap();
        let layout = one(person_at(320.0, 150.0, 30.0));
        let Advice::Move {
            mv,
            now,
            predicted,
            layout: after,
            target,
        } = advise(&layout, &style)
        else {
            panic!("a centred face is worth a move");
        };
        assert!(mv[2].abs() > 3.0, "a turn: {mv:?}");
        assert!(predicted > now + MIN_GAIN, "{now} -> {predicted}");
        let u = after.subjects[0].anchor_or_center().x;
        assert!(
            (u - 640.0 / 3.0).abs() < 40.0 || (u - 1280.0 / 3.0).abs() < 40.0,
            "{u}"
        );
        assert!((target.yaw_deg - mv[2]).abs() < 1e-9);
    }

    #[test]
    fn a_face_already_on_its_third_is_held() {
        let style = Style::builtin("single-thirds").unwrap();
        let layout = one(person_at(640.0 / 3.0, 120.0, 30.0));
        let first = advise(&layout, &style);
        // Whatever the first plan, flying it and asking again comes to "hold".
        let held = match first {
            Advice::Hold { .. } => first,
            Advice::Move { layout: after, .. } => advise(&after, &style),
            Advice::NoSubject => panic!("a subject is in view"),
        };
        assert!(
            matches!(held, Advice::Hold { now } if now > 0.9),
            "{held:?}"
        );
    }

    #[test]
    fn no_subject_no_advice() {
        let style = Style::builtin("single-thirds").unwrap();
        let empty = Layout {
            width: 640.0,
            height: 360.0,
            subjects: vec![],
            lines: vec![],
        };
        assert_eq!(advise(&empty, &style), Advice::NoSubject);
    }

    #[test]
    fn a_subject_is_placed_along_its_bearing_at_its_distance() {
        let c = cam();
        let s = person_at(320.0, 180.0, 30.0);
        let d = predict::distance(&s, &c);
        // Facing east, a centred subject stands due east.
        let [x, y] = place(&s, &c, Pose::new(1.0, 2.0, 1.7, 90.0));
        assert!(
            (x - (1.0 + d)).abs() < 1e-9 && (y - 2.0).abs() < 1e-9,
            "{x} {y}"
        );
        // Facing north, a subject right of centre stands north-east.
        let [x, y] = place(
            &person_at(480.0, 180.0, 30.0),
            &c,
            Pose::new(0.0, 0.0, 1.7, 0.0),
        );
        assert!(x > 0.5 && (y - d).abs() < 1e-9, "{x} {y}");
    }
}
