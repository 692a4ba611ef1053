//! Properties of the composition score that must hold for any layout.

use proptest::prelude::*;
use skyframe::compose::{score, Layout, Point, Rect, Score, Segment, Style, Subject, POWER_POINTS};

const W: f64 = 1280.0;
const H: f64 = 720.0;

fn subject() -> impl Strategy<Value = Subject> {
    (
        -200.0..1400.0f64,
        -200.0..900.0f64,
        1.0..900.0f64,
        1.0..700.0f64,
        prop::option::of((0.0..W, 0.0..H)),
        0.0..3.0f64,
    )
        .prop_map(|(x, y, w, h, anchor, weight)| Subject {
            bbox: Rect::new(x, y, w, h),
            face: None,
            anchor: anchor.map(|(ax, ay)| Point::new(ax, ay)),
            weight,
        })
}

fn segment() -> impl Strategy<Value = Segment> {
    (0.0..W, 0.0..H, 0.0..W, 0.0..H).prop_map(|(a, b, c, d)| Segment::new(a, b, c, d))
}

fn layout() -> impl Strategy<Value = Layout> {
    (
        prop::collection::vec(subject(), 0..6),
        prop::collection::vec(segment(), 0..6),
    )
        .prop_map(|(subjects, lines)| Layout {
            width: W,
            height: H,
            subjects,
            lines,
        })
}

fn style() -> impl Strategy<Value = Style> {
    prop::sample::select(Style::BUILTIN.to_vec()).prop_map(|n| Style::builtin(n).unwrap())
}

fn terms(s: &Score) -> [Option<f64>; 6] {
    [Some(s.e), s.e_rt, s.e_point, s.e_line, s.e_vb, s.e_rs]
}

fn scaled(l: &Layout, k: f64) -> Layout {
    Layout {
        width: l.width * k,
        height: l.height * k,
        subjects: l
            .subjects
            .iter()
            .map(|s| Subject {
                bbox: Rect::new(s.bbox.x * k, s.bbox.y * k, s.bbox.w * k, s.bbox.h * k),
                face: None,
                anchor: s.anchor.map(|a| Point::new(a.x * k, a.y * k)),
                weight: s.weight,
            })
            .collect(),
        lines: l
            .lines
            .iter()
            .map(|g| Segment::new(g.x1 * k, g.y1 * k, g.x2 * k, g.y2 * k))
            .collect(),
    }
}

proptest! {
    #[test]
    fn every_term_is_in_the_unit_interval(l in layout(), st in style()) {
        for t in terms(&score(&l, &st)).into_iter().flatten() {
            prop_assert!((0.0..=1.0).contains(&t), "term {t} out of [0, 1]");
        }
    }

    #[test]
    fn scaling_everything_changes_nothing(l in layout(), st in style(), k in 0.1..8.0f64) {
        let a = terms(&score(&l, &st));
        let b = terms(&score(&scaled(&l, k), &st));
        for (x, y) in a.iter().zip(b.iter()) {
            match (x, y) {
                (Some(x), Some(y)) => prop_assert!((x - y).abs() < 1e-9, "{x} vs {y}"),
                (None, None) => {}
                _ => prop_assert!(false, "a term changed definedness: {a:?} vs {b:?}"),
            }
        }
    }

    #[test]
    fn moving_an_anchor_toward_its_power_point_never_lowers_e_point(
        ax in 0.0..W, ay in 0.0..H, t1 in 0.0..1.0f64, t2 in 0.0..1.0f64,
    ) {
        let (t1, t2) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
        let (u, v) = (ax / W, ay / H);
        let g = POWER_POINTS
            .iter()
            .min_by(|a, b| {
                let da = (a.0 - u).hypot(a.1 - v);
                let db = (b.0 - u).hypot(b.1 - v);
                da.total_cmp(&db)
            })
            .copied()
            .unwrap();
        let at = |t: f64| {
            let p = Point::new((u + t * (g.0 - u)) * W, (v + t * (g.1 - v)) * H);
            let l = Layout {
                width: W,
                height: H,
                subjects: vec![Subject { anchor: Some(p), ..Subject::boxed(Rect::new(500.0, 200.0, 100.0, 200.0)) }],
                lines: vec![],
            };
            score(&l, &Style::default()).e_point.unwrap()
        };
        prop_assert!(at(t2) >= at(t1) - 1e-12);
    }

    #[test]
    fn a_box_wholly_outside_is_dropped(l in layout(), st in style(), x in 1281.0..5000.0f64) {
        let mut with = l.clone();
        with.subjects.push(Subject::boxed(Rect::new(x, 10.0, 50.0, 50.0)));
        with.subjects.push(Subject::boxed(Rect::new(10.0, -300.0, 50.0, 300.0)));
        prop_assert_eq!(score(&with, &st), score(&l, &st));
    }
}

#[test]
fn an_empty_layout_scores_zero_with_every_term_null() {
    for name in Style::BUILTIN {
        let l = Layout {
            width: W,
            height: H,
            subjects: vec![],
            lines: vec![Segment::new(0.0, 240.0, 1280.0, 240.0)],
        };
        let s = score(&l, &Style::builtin(name).unwrap());
        assert_eq!(s.e, 0.0);
        assert_eq!(terms(&s)[1..], [None; 5]);
    }
}
