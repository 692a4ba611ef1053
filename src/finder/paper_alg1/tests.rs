//! Tests of `paper_alg1`.

use super::*;
use crate::compose::{score, Rect, Subject};
use crate::drone::Pose;

const W: f64 = 1280.0;
const H: f64 = 720.0;

/// One subject whose box is centred at (cx, cy), `side` px square.
pub(in crate::finder) fn one(cx: f64, cy: f64, side: f64) -> Layout {
    Layout {
        width: W,
        height: H,
        subjects: vec![Subject::boxed(Rect::new(
            cx - side / 2.0,
            cy - side / 2.0,
            side,
            side,
        ))],
        lines: vec![],
    }
}

fn style(name: &str) -> Style {
    Style::builtin(name).unwrap()
}

/// A view of `layout` (`None`: no new frame this tick) scoring `sc`.
fn view<'a>(layout: Option<&'a Layout>, sc: Score, style: &'a Style) -> View<'a> {
    crate::finder::test_view(layout, sc, style, Pose::default())
}

fn step(p: &mut PaperAlg1, layout: &Layout, sc: Score, style: &Style) -> Decision {
    p.step(&view(Some(layout), sc, style))
}

fn near(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn lines_9_to_11_and_19_scale_the_constants_by_the_lambdas() {
    // Single-thirds scores E_RT and E_RS, not E_VB.
    let st = style("single-thirds");
    let layout = one(600.0, 400.0, 200.0);
    let m = Measure::of(&layout, &st).unwrap();
    let mut p = PaperAlg1::new(SearchParams::default());
    let d = step(&mut p, &layout, score(&layout, &st), &st);
    let l = m.lambdas;
    assert!(near(d.stick.throttle, -START * l[0]), "{d:?}");
    assert!(near(d.stick.roll, START * l[1]));
    assert!(near(d.stick.yaw, START * l[2] * m.u.signum()));
    assert!(
        near(d.stick.pitch, START * m.d / m.r),
        "line 19: 0.25 d / r"
    );
    // The nearest third point is (426.7, 480): the subject is right of it, and above
    // it, so the drone moves right, turns right and climbs.
    assert!(d.stick.roll > 0.0 && d.stick.yaw > 0.0 && d.stick.throttle > 0.0);
}

#[test]
fn line_7_starts_every_frame_from_the_constants_so_nothing_compounds() {
    let st = style("single-thirds");
    let layout = one(600.0, 400.0, 200.0);
    let mut p = PaperAlg1::new(SearchParams::default());
    let mut sc = score(&layout, &st);
    let first = step(&mut p, &layout, sc, &st).stick;
    for i in 1..40 {
        // Every term moves a little, as it does in flight; the geometry stays.
        sc.e_rt = sc.e_rt.map(|e| e + 1e-3 * (i % 2) as f64 - 5e-4);
        sc.e_rs = sc.e_rs.map(|e| e + 1e-3 * (i % 2) as f64 - 5e-4);
        let again = step(&mut p, &layout, sc, &st).stick;
        assert_eq!(
            again, first,
            "frame {i}: the same view gives the same command"
        );
    }
}

#[test]
fn lines_15_and_16_add_the_balance_to_what_the_thirds_set() {
    // Group scores E_VB; with a line in view it scores E_RT too.
    let st = style("group");
    let mut layout = one(500.0, 300.0, 150.0);
    layout
        .lines
        .push(crate::compose::Segment::new(0.0, 480.0, W, 480.0));
    let sc = score(&layout, &st);
    assert!(sc.e_rt.is_some() && sc.e_vb.is_some());
    let m = Measure::of(&layout, &st).unwrap();
    let l = m.lambdas;
    let d = step(
        &mut PaperAlg1::new(SearchParams::default()),
        &layout,
        sc,
        &st,
    );
    let x_r = START * l[1];
    let x_y = START * l[2] * m.u.signum();
    assert!(
        near(d.stick.roll, x_r + l[3] * x_r),
        "x_r = x_r + lambda_4 x_r"
    );
    assert!(near(d.stick.yaw, x_y + l[4] * m.s.signum() * x_y));
}

#[test]
fn an_unchanged_term_leaves_its_axes_at_line_7s_constant() {
    let st = style("single-thirds");
    let layout = one(600.0, 400.0, 200.0);
    let sc = score(&layout, &st);
    let mut p = PaperAlg1::new(SearchParams::default());
    step(&mut p, &layout, sc, &st);
    // The very same score again: no term changed.
    let d = step(&mut p, &layout, sc, &st);
    assert_eq!(
        d.stick,
        Stick {
            throttle: START,
            roll: START,
            yaw: START,
            pitch: START
        }
    );
}

#[test]
fn a_term_the_style_does_not_score_asks_for_no_move() {
    // Validation scores E_VB alone: nothing sets roll or yaw for the balance to
    // scale, so the printed algorithm cannot move the circles at all.
    let st = style("validation");
    let layout = one(500.0, 300.0, 150.0);
    let sc = score(&layout, &st);
    assert!(sc.e_rt.is_none() && sc.e_vb.is_some());
    let d = step(
        &mut PaperAlg1::new(SearchParams::default()),
        &layout,
        sc,
        &st,
    );
    assert!(d.stick.is_hover(), "{d:?}");
    assert!(!d.converged, "E_VB is not yet above tau");
}

#[test]
fn it_converges_only_above_tau_with_every_lambda_under_delta() {
    let st = style("single-thirds");
    // Centred on the third point (853.3, 480) with an area ratio near 0.10.
    let side = (0.1 * W * H).sqrt();
    let at_third = one(W * 2.0 / 3.0, H * 2.0 / 3.0, side);
    let sc = score(&at_third, &st);
    assert!(sc.e > 0.95, "{sc:?}");
    let mut p = PaperAlg1::new(SearchParams::default());
    assert_eq!(step(&mut p, &at_third, sc, &st), Decision::DONE);
    // The same E with the subject 0.11 W off its third point: lambda_2 > delta.
    let off = one(W * 2.0 / 3.0 + 0.11 * W, H * 2.0 / 3.0, side);
    let mut p = PaperAlg1::new(SearchParams::default());
    assert!(!step(&mut p, &off, sc, &st).converged);
    // And below tau, however small the lambdas.
    let mut low = sc;
    low.e = 0.94;
    let mut p = PaperAlg1::new(SearchParams::default());
    assert!(!step(&mut p, &at_third, low, &st).converged);
}

#[test]
fn when_the_score_drops_to_0_it_goes_back_the_way_it_came_then_stops() {
    let st = style("single-thirds");
    let layout = one(600.0, 400.0, 200.0);
    let mut p = PaperAlg1::new(SearchParams::default());
    let went = step(&mut p, &layout, score(&layout, &st), &st).stick;
    // Two ticks with no new frame: the command stands, and has flown three ticks.
    let between = view(None, Score::default(), &st);
    for _ in 0..2 {
        assert_eq!(p.step(&between).stick, went);
    }
    let empty = Layout {
        subjects: vec![],
        ..layout.clone()
    };
    let back = Stick {
        throttle: -went.throttle,
        roll: -went.roll,
        yaw: -went.yaw,
        pitch: -went.pitch,
    };
    for tick in 0..3 {
        let d = step(&mut p, &empty, Score::default(), &st);
        assert_eq!(d.stick, back, "tick {tick} back");
        assert!(!d.converged);
    }
    assert!(p.display().operation.starts_with("going back"));
    assert!(step(&mut p, &empty, Score::default(), &st).stick.is_hover());
}
