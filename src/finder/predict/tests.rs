//! Tests of `predict`.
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

/// One person, the face 50 px wide centred at (`u`, `v`), and no lines.
fn one_person_at(u: f64, v: f64) -> Layout {
    Layout {
        width: 1280.0,
        height: 720.0,
        subjects: vec![person_at(u, v, 50.0)],
        lines: vec![],
    }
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
    let l = one_person_at(640.0, 300.0);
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
    let want = c.focal * (((was.y - 360.0) / c.focal).atan() + 10f64.to_radians()).tan() + 360.0;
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

/// A gimbal at the scene cameras' -8 degrees, turning between `range_deg`.
fn gimbal_at_minus_8(range_deg: (f64, f64)) -> TiltRange {
    TiltRange {
        at_deg: -8.0,
        range_deg,
    }
}

/// A turn by `by_deg` from -8 degrees.
fn from_minus_8(by_deg: f64) -> Option<Tilt> {
    Some(Tilt {
        from_deg: -8.0,
        by_deg,
    })
}

#[test]
fn with_a_gimbal_the_plan_places_the_subject_by_tilt_and_climbs_only_past_its_range() {
    // A face low in the frame: single-thirds wants it on the upper third.
    let l = one_person_at(853.0, 480.0);
    let style = Style::builtin("single-thirds").unwrap();
    let c = cam();
    let (fixed, _) = plan(&l, &style, &c, limits(), None, true);
    assert!(fixed[0] < -0.2, "without a gimbal it descends: {fixed:?}");
    let free = gimbal_at_minus_8((-90.0, 30.0));
    let (mv, by, e) = plan_tilted(&l, &style, &c, limits(), None, true, Some(free));
    assert!(
        mv[0].abs() < fixed[0].abs() / 2.0,
        "the tilt does most of it: {mv:?} against {fixed:?}"
    );
    assert!(by < -3.0, "it tilts down: {by}");
    assert!(e > 0.95, "{e}");
    let after = predict_tilted(&l, &c, mv, from_minus_8(by)).unwrap();
    let (y, was) = (
        after.subjects[0].face.unwrap().y,
        l.subjects[0].face.unwrap().y,
    );
    assert!(
        y < was - 10.0,
        "the face is raised up the frame: {was} -> {y}"
    );
    // At the lower end of its range already: the tilt cannot reach, so it descends.
    let stuck = gimbal_at_minus_8((-8.0, 30.0));
    let (mv, by, _) = plan_tilted(&l, &style, &c, limits(), None, true, Some(stuck));
    assert!(by.abs() < 1.0, "no more than a nudge of the tilt: {by}");
    assert!(mv[0] < -0.2, "throttle where the tilt cannot reach: {mv:?}");
}

#[test]
fn the_turn_from_here_is_the_best_turn_without_a_move_and_keeps_the_subject_in_frame() {
    // A face high in the frame (seen from under the best view): the best turn from here
    // raises the camera, and no turn in the range places it better without a move.
    let l = one_person_at(853.0, 60.0);
    let style = Style::builtin("single-thirds").unwrap();
    let c = cam();
    let by = tilt_from_here(&l, &style, &c, gimbal_at_minus_8((-90.0, 30.0)));
    let value = |by_deg: f64| value_tilted(&l, &style, &c, [0.0; 4], from_minus_8(by_deg));
    assert!(by > 3.0, "it turns up: {by}");
    for other in (-30..=30).map(|d| d as f64) {
        assert!(value(by) >= value(other) - 1e-9, "{by} against {other}");
    }
    let after = predict_tilted(&l, &c, [0.0; 4], from_minus_8(by));
    let face = after.expect("in frame").subjects[0].face.unwrap();
    assert!(face.y > 60.0, "lowered into the frame: {face:?}");
    // Against the end of its range it turns no further than the range.
    let top = gimbal_at_minus_8((-90.0, -6.0));
    assert!(tilt_from_here(&l, &style, &c, top) <= 2.0 + 1e-9);
}

/// Three faces 37 px tall seen from 0.6 m under a group's best view, high in the frame,
/// and the horizon across the frame on the upper third, behind the middle body.
fn group_from_below() -> Layout {
    Layout {
        width: 1280.0,
        height: 720.0,
        subjects: vec![
            person_at(482.0, 122.0, 37.0),
            person_at(634.0, 134.0, 37.0),
            person_at(786.0, 136.0, 40.0),
        ],
        lines: vec![Segment::new(0.0, 253.0, 1280.0, 253.0)],
    }
}

#[test]
fn a_horizon_behind_a_body_stays_put_on_a_climb_and_a_line_on_the_body_moves_with_it() {
    let mut l = group_from_below();
    let middle = l.subjects[1].bbox;
    assert!(
        middle.y < 253.0 && middle.y + middle.h > 253.0,
        "the horizon's middle lies on the body's box: {middle:?}"
    );
    // An edge of the body: both ends on its box.
    let (x, y0) = (middle.x + 5.0, middle.y + 40.0);
    l.lines.push(Segment::new(x, y0, x, y0 + 100.0));
    let up = predict(&l, &cam(), [0.4, 0.0, 0.0, 0.0]).unwrap();
    let horizon = up.lines[0];
    assert!(
        (horizon.y1 - 253.0).abs() < 0.5 && (horizon.y2 - 253.0).abs() < 0.5,
        "the horizon is far: a climb leaves it where it was: {horizon:?}"
    );
    let edge = up.lines[1];
    let face_down = up.subjects[1].anchor.unwrap().y - l.subjects[1].anchor_or_center().y;
    assert!(face_down > 20.0, "a climb lowers the face: {face_down}");
    assert!(
        (edge.y1 - y0 - face_down).abs() < 2.0,
        "the body's edge moves with the body: {edge:?}, the face by {face_down}"
    );
}

#[test]
fn from_under_a_group_with_the_horizon_on_its_third_the_plan_climbs_rather_than_tilts() {
    // A tilt up would lower the faces onto their third and take the horizon off its
    // own; only a climb lowers the faces alone.
    let l = group_from_below();
    let style = Style::builtin("group").unwrap();
    let c = cam();
    let (mv, by, e) = plan_tilted(
        &l,
        &style,
        &c,
        limits(),
        None,
        true,
        Some(gimbal_at_minus_8((-90.0, 30.0))),
    );
    assert!(mv[0] > 0.4, "it climbs: {mv:?}, tilt {by}");
    assert!(by < 4.0, "no tilt up to do the climb's work: {by}");
    let here = value_tilted(&l, &style, &c, [0.0; 4], from_minus_8(0.0));
    assert!(e > 0.98 && e > here + 0.08, "E {e} against {here} here");
}
