//! Tests of the view finder.

use super::*;
use crate::compose::{score, Rect, Style, Subject};
use crate::drone::{Fence, Image};
use crate::finder::CameraModel;

fn frame(index: u64) -> Frame {
    Frame {
        index,
        t: index as f64 / 30.0,
        image: Image::new(64, 36).into(),
    }
}

/// One subject, about the left third.
fn one_subject() -> Layout {
    Layout {
        width: 1280.0,
        height: 720.0,
        subjects: vec![Subject::boxed(Rect::new(380.0, 180.0, 100.0, 300.0))],
        lines: vec![],
    }
}

#[test]
fn the_burst_keeps_only_level_frames_however_well_a_tilted_one_scores() {
    let style = Style::builtin("single-thirds").unwrap();
    let layout = one_subject();
    let good = score(&layout, &style);
    let view = |score: Score| view_of(&layout, &style, score, 0.0, None);
    let mut vf = ViewFinder::new(StrategyKind::Servo, SearchParams::default());
    vf.phase = Phase::Converged;
    let tilted_frame = frame(1);
    let level_frame = frame(2);
    // A tilted frame that scores better than anything after it, then level ones.
    let mut better = good;
    better.e = (good.e + 0.01).min(1.0);
    let seen = |f, level, score| Seen {
        subjects: 1,
        changed: false,
        no_subject_for: 0.0,
        frame: Some(f),
        shown: Some((&layout, score)),
        level,
    };
    assert!(vf
        .step(&view(better), seen(&tilted_frame, false, better))
        .shot
        .is_none());
    // The view the search scores (de-tilted) is better still, but the photo records
    // the frame as it shows.
    let mut shown = good;
    shown.e -= 0.02;
    let mut shot = None;
    for _ in 0..30 {
        let step = vf.step(&view(good), seen(&level_frame, true, shown));
        if step.shot.is_some() {
            shot = step.shot;
            break;
        }
    }
    match shot {
        Some(Shot::Best(s, _, f)) => {
            assert_eq!(f.index, 2, "the level frame is the photo");
            assert_eq!(s.e, shown.e, "with the score its own pixels give");
        }
        other => panic!("no level photo: {other:?}"),
    }
    assert_eq!(vf.phase(), Phase::Holding);
}

/// A view of `layout` scored `score`, the drone `x` m east, through `gimbal`.
fn view_of<'a>(
    layout: &'a Layout,
    style: &'a Style,
    score: Score,
    x: f64,
    gimbal: Option<crate::finder::GimbalView>,
) -> View<'a> {
    View {
        t: 0.0,
        dt: 1.0 / 30.0,
        layout: Some(layout),
        score,
        style,
        pose: Pose {
            x,
            ..Pose::default()
        },
        velocity: [0.0; 3],
        camera: CameraModel::new(1280.0, 720.0, 80.0),
        top_speed: 2.0,
        max_climb: 0.7,
        max_yaw_rate: 90.0,
        fence: Fence::new(None, 10.0, 30.0),
        gimbal,
    }
}

/// A view with the gimbal at `pitch_deg`, the drone `x` m east.
fn gimbal_view<'a>(layout: &'a Layout, style: &'a Style, pitch_deg: f64, x: f64) -> View<'a> {
    let gimbal = crate::finder::GimbalView {
        pitch_deg,
        range_deg: (-90.0, 30.0),
        commanded_deg: None,
    };
    view_of(layout, style, score(layout, style), x, Some(gimbal))
}

#[test]
fn a_lost_subject_is_looked_for_with_the_gimbal_where_it_was_seen() {
    let style = Style::builtin("single-thirds").unwrap();
    let layout = one_subject();
    let empty = Layout {
        subjects: vec![],
        ..layout.clone()
    };
    let seen = |subjects, no_subject_for| Seen {
        subjects,
        changed: false,
        no_subject_for,
        frame: None,
        shown: None,
        level: true,
    };
    let mut vf = ViewFinder::new(StrategyKind::Servo, SearchParams::default());
    vf.start(1);
    // Seen with the camera 8 degrees down; then the search turns it to +27 and the
    // subject leaves the frame.
    vf.step(&gimbal_view(&layout, &style, -8.0, 0.0), seen(1, 0.0));
    let lost = vf.step(
        &gimbal_view(&empty, &style, 27.0, 1.0),
        seen(0, LOST_AFTER_S + 0.1),
    );
    assert_eq!(vf.phase(), Phase::Lost);
    assert!(lost
        .events
        .iter()
        .any(|(k, _)| *k == EventKind::SubjectLost));
    assert_eq!(lost.gimbal_pitch_deg, Some(-8.0), "pointed back when lost");
    // On the way back to where the subject was, it stays pointed there.
    let back = vf.step(
        &gimbal_view(&empty, &style, 20.0, 0.8),
        seen(0, LOST_AFTER_S + 0.2),
    );
    assert_eq!(vf.phase(), Phase::Lost);
    assert_eq!(back.gimbal_pitch_deg, Some(-8.0));
}
