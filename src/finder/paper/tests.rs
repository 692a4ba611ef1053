//! Tests of `paper`.

use super::*;
use crate::compose::{score, Layout};
use crate::finder::paper_alg1::tests::one;

const W: f64 = 1280.0;
const H: f64 = 720.0;

/// Where the tests hover: 1.5 m up, inside the fence.
fn home() -> Pose {
    Pose {
        z: 1.5,
        ..Pose::default()
    }
}

fn style(name: &str) -> Style {
    Style::builtin(name).unwrap()
}

/// A view of `layout` scoring `e` at `pose`, at rest.
fn view<'a>(layout: &'a Layout, e: f64, style: &'a Style, pose: Pose) -> View<'a> {
    let mut sc = score(layout, style);
    sc.e = e;
    crate::finder::test_view(Some(layout), sc, style, pose)
}

/// Ticks at `e` until a step's stick comes (or `limit` ticks pass): that stick.
fn until_step(p: &mut Paper, v: &View, limit: usize) -> Option<Stick> {
    (0..limit).find_map(|_| {
        let d = p.step(v);
        (!d.stick.is_hover() && matches!(p.stage, Stage::Moving { .. })).then_some(d.stick)
    })
}

/// Flies out the step in progress (at rest, E unchanged), every stick on one axis.
fn finish_step(p: &mut Paper, v: &View) {
    while matches!(p.stage, Stage::Moving { .. }) {
        let s = p.step(v).stick;
        let moving = [s.throttle, s.roll, s.yaw, s.pitch]
            .iter()
            .filter(|x| x.abs() > 0.0)
            .count();
        assert!(moving <= 1, "one dimension at a time: {s:?}");
    }
}

/// A subject right of and above its third point (426.7, 480), too small: E 0.6.
fn off_third() -> Layout {
    one(600.0, 400.0, 200.0)
}

#[test]
fn the_first_step_is_line_7s_constant_on_one_axis_toward_the_third_point() {
    let st = style("single-thirds");
    let layout = off_third();
    let mut p = Paper::new(SearchParams::default());
    let s = until_step(&mut p, &view(&layout, 0.6, &st, home()), 30).unwrap();
    // Yaw first: the subject is right of its third point, so the drone turns right.
    assert_eq!(s, Stick::HOVER.with(Axis::Yaw, START), "{s:?}");
    assert_eq!(p.display().iteration, 1);
    assert!(p.display().operation.starts_with("step 1: x_y +0.250"));
}

#[test]
fn while_e_rises_the_move_goes_on_and_its_step_shrinks() {
    let st = style("single-thirds");
    let layout = off_third();
    let mut p = Paper::new(SearchParams::default());
    let mut e = 0.6;
    let first = until_step(&mut p, &view(&layout, e, &st, home()), 30).unwrap();
    let mut steps = vec![first.yaw];
    for _ in 0..3 {
        finish_step(&mut p, &view(&layout, e, &st, home()));
        e += 0.05;
        let next = until_step(&mut p, &view(&layout, e, &st, home()), 30).unwrap();
        steps.push(next.yaw);
    }
    for w in steps.windows(2) {
        assert!(w[1] > 0.0, "the same way: {steps:?}");
        assert!(
            (w[1] - w[0] * SHRINK_ON_RISE).abs() < 1e-12,
            "shrinking: {steps:?}"
        );
    }
    assert!((p.best.unwrap().0 - 0.75).abs() < 1e-12);
}

#[test]
fn when_e_falls_it_flies_back_to_the_better_view_then_the_other_way_with_a_smaller_step() {
    let st = style("single-thirds");
    let layout = off_third();
    let mut p = Paper::new(SearchParams::default());
    until_step(&mut p, &view(&layout, 0.6, &st, home()), 30).unwrap();
    finish_step(&mut p, &view(&layout, 0.6, &st, home()));
    // The step turned the drone 10 degrees, and E fell there.
    let there = Pose {
        yaw_deg: 10.0,
        ..home()
    };
    let mut d = Decision::HOVER;
    for _ in 0..30 {
        d = p.step(&view(&layout, 0.5, &st, there));
        if matches!(p.stage, Stage::Returning(_)) {
            break;
        }
    }
    assert!(matches!(p.stage, Stage::Returning(_)), "going back");
    assert!(d.stick.yaw < 0.0, "back toward the better view: {d:?}");
    assert!(p
        .display()
        .operation
        .starts_with("back to the better view (E 0.600)"));
    // Back at the better view: the next step goes the other way, half as long.
    let s = until_step(&mut p, &view(&layout, 0.6, &st, home()), 60).unwrap();
    assert_eq!(s, Stick::HOVER.with(Axis::Yaw, -START * SHRINK_ON_FALL));
    assert_eq!(p.best.unwrap(), (0.6, home()), "the better view is kept");
}

#[test]
fn an_axis_whose_step_has_shrunk_away_hands_over_to_the_next() {
    let st = style("single-thirds");
    let layout = off_third();
    let mut p = Paper::new(SearchParams::default());
    let mut axes = vec![];
    // E never rises: every step turns round at half the length until it is under
    // the smallest, then the next axis begins.
    for _ in 0..40 {
        let Some(s) = until_step(&mut p, &view(&layout, 0.6, &st, home()), 200) else {
            break;
        };
        let axis = ORDER[p.axis];
        assert_eq!(s, Stick::HOVER.with(axis, p.step.unwrap()));
        axes.push(axis);
        finish_step(&mut p, &view(&layout, 0.6, &st, home()));
        if axes.len() >= 16 {
            break;
        }
    }
    let order = axes;
    // 0.25, 0.125, 0.0625, 0.03125 on each axis, then the next: yaw, throttle, pitch.
    assert_eq!(&order[..4], &[Axis::Yaw; 4]);
    assert_eq!(&order[4..8], &[Axis::Throttle; 4]);
    assert_eq!(&order[8..12], &[Axis::Pitch; 4]);
    // Single-thirds does not score the balance, but the thirds ask for roll too.
    assert_eq!(&order[12..16], &[Axis::Roll; 4]);
}

#[test]
fn validation_searches_the_axes_the_balance_asks_for_and_skips_the_distance() {
    // Validation scores E_VB alone: no region-size term asks for pitch.
    let st = style("validation");
    let layout = one(500.0, 300.0, 150.0);
    let mut p = Paper::new(SearchParams::default());
    let mut seen = vec![];
    for _ in 0..13 {
        let s = until_step(&mut p, &view(&layout, 0.4, &st, home()), 200).unwrap();
        seen.push(s);
        finish_step(&mut p, &view(&layout, 0.4, &st, home()));
    }
    assert!(seen.iter().all(|s| s.pitch == 0.0), "{seen:?}");
    // Left of and above the centre: turn left, climb, move left.
    assert!(seen[0].yaw < 0.0 && seen[4].throttle > 0.0 && seen[8].roll < 0.0);
    assert!(seen[12].yaw < 0.0, "a new round begins with yaw");
}

#[test]
fn it_converges_when_the_loop_test_passes_at_a_better_view() {
    let st = style("single-thirds");
    // Centred on the third point (853.3, 480) with an area ratio near 0.10.
    let side = (0.1 * W * H).sqrt();
    let at_third = one(W * 2.0 / 3.0, H * 2.0 / 3.0, side);
    let e = score(&at_third, &st).e;
    assert!(e > 0.95);
    let mut p = Paper::new(SearchParams::default());
    let v = view(&at_third, e, &st, home());
    let done = (0..30).map(|_| p.step(&v)).find(|d| d.converged);
    assert_eq!(done, Some(Decision::DONE));
    assert_eq!(p.display().operation, "converged");
    // Below tau it searches on.
    let mut p = Paper::new(SearchParams::default());
    assert!(until_step(&mut p, &view(&at_third, 0.94, &st, home()), 30).is_some());
}

#[test]
fn a_round_of_every_axis_with_no_rise_ends_the_search_above_tau_and_not_below() {
    let st = style("single-thirds");
    // 0.11 W off the third point: lambda_2 > delta, so the loop test never passes.
    let side = (0.1 * W * H).sqrt();
    let off = one(W * 2.0 / 3.0 + 0.11 * W, H * 2.0 / 3.0, side);
    for (e, ends) in [(0.955, true), (0.94, false)] {
        let mut p = Paper::new(SearchParams::default());
        let v = view(&off, e, &st, home());
        let mut converged = false;
        for _ in 0..3000 {
            if p.step(&v).converged {
                converged = true;
                break;
            }
        }
        assert_eq!(converged, ends, "E {e}: {}", p.display().operation);
        assert!(p.display().iteration >= 16, "every axis was tried");
    }
}

#[test]
fn a_subject_lost_mid_step_stops_the_move() {
    let st = style("single-thirds");
    let layout = off_third();
    let mut p = Paper::new(SearchParams::default());
    until_step(&mut p, &view(&layout, 0.6, &st, home()), 30).unwrap();
    let empty = Layout {
        subjects: vec![],
        ..layout.clone()
    };
    let d = p.step(&view(&empty, 0.0, &st, home()));
    assert!(d.stick.is_hover(), "{d:?}");
    assert!(matches!(p.stage, Stage::Stopping { .. }));
}
