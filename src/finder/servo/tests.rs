//! Tests of `servo`.

use super::*;
use crate::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
use crate::drone::Fence;
use crate::finder::CameraModel;

const W: f64 = 1280.0;
const H: f64 = 720.0;

/// A world seen from a fixed point: a subject at bearing `SUBJECT_DEG`, and far
/// horizontal edges, each over a span of bearings at one image row. Only turning
/// changes the view, which is all a look at the mirrored view does.
struct World {
    edges: Vec<(f64, f64, f64)>,
}

const SUBJECT_DEG: f64 = 15.0;

impl World {
    fn layout(&self, cam: &CameraModel, yaw: f64) -> Layout {
        let x = |bearing: f64| W / 2.0 + cam.focal * (bearing - yaw).to_radians().tan();
        let half = (W / 2.0 / cam.focal).atan().to_degrees();
        // A body box with 0.10 of the frame (a region-size peak) and its face on the
        // upper third row.
        let ax = x(SUBJECT_DEG);
        let mut subject = Subject::boxed(Rect::new(ax - 128.0, 210.0, 256.0, 360.0));
        subject.anchor = Some(Point::new(ax, H / 3.0));
        let lines = self
            .edges
            .iter()
            .filter_map(|&(from, to, v)| {
                let (a, b) = (from.max(yaw - half + 0.5), to.min(yaw + half - 0.5));
                (b - a > 2.0).then(|| Segment::new(x(a), v * H, x(b), v * H))
            })
            .collect();
        Layout {
            width: W,
            height: H,
            subjects: vec![subject],
            lines,
        }
    }
}

/// Flies the servo in `world` from heading 0 until it converges: the headings flown
/// and the E at the end.
fn fly(world: &World) -> (Vec<f64>, f64) {
    let style = Style::builtin("single-thirds").unwrap();
    let cam = CameraModel::new(W, H, 80.0);
    let mut servo = Servo::new(SearchParams::default());
    let mut yaw = 0.0;
    let mut headings = Vec::new();
    for tick in 0..30 * 40 {
        let layout = world.layout(&cam, yaw);
        let sc = score(&layout, &style);
        let view = View {
            t: tick as f64 / 30.0,
            dt: 1.0 / 30.0,
            layout: Some(&layout),
            score: sc,
            style: &style,
            pose: Pose {
                yaw_deg: yaw,
                ..Pose::default()
            },
            velocity: [0.0; 3],
            camera: cam,
            top_speed: 2.0,
            max_climb: 0.7,
            max_yaw_rate: 90.0,
            fence: Fence::new(None, 10.0, 30.0),
            gimbal: None,
        };
        let d = servo.step(&view);
        if d.converged {
            return (headings, sc.e);
        }
        yaw += d.stick.yaw * 90.0 / 30.0;
        headings.push(yaw);
    }
    panic!("no convergence in 40 s; headings {headings:?}");
}

/// E at heading 0.
fn first_view(world: &World) -> f64 {
    let style = Style::builtin("single-thirds").unwrap();
    score(&world.layout(&CameraModel::new(W, H, 80.0), 0.0), &style).e
}

/// An edge off the third row where the drone first looks, so that the view there is
/// good (E above tau) but not excellent.
const HERE: (f64, f64, f64) = (-45.0, 5.0, 0.42);

#[test]
fn a_good_view_is_compared_with_its_mirror_and_the_better_side_is_taken() {
    // Beyond the right edge of the first view, an edge on the third row: the
    // mirrored view (the subject on the left third) sees it and is better.
    let better = World {
        edges: vec![HERE, (45.0, 90.0, 1.0 / 3.0)],
    };
    let (headings, e) = fly(&better);
    let turn = 2.0 * SUBJECT_DEG;
    let last = *headings.last().unwrap();
    assert!((last - turn).abs() < 3.0, "ended at {last}, not the mirror");
    let here = first_view(&better);
    assert!((0.95..PROBE_BELOW).contains(&here), "E here {here}");
    assert!(e > here + RETURN_MARGIN, "E {e} against {here} here");
    // Beyond the edge, an edge across the middle: the mirrored view is worse, and the
    // servo goes back to take the first one.
    let worse = World {
        edges: vec![HERE, (45.0, 90.0, 0.5)],
    };
    let (headings, e) = fly(&worse);
    let furthest = headings.iter().copied().fold(f64::MIN, f64::max);
    let last = *headings.last().unwrap();
    assert!(furthest > turn - 3.0, "it did not look: at most {furthest}");
    assert!(last.abs() < 3.0, "it did not come back: at {last}");
    assert!((e - first_view(&worse)).abs() < 0.005, "E {e}");
}

#[test]
fn an_excellent_view_is_captured_without_a_look() {
    let world = World {
        edges: vec![(-45.0, 90.0, 1.0 / 3.0)],
    };
    let (headings, e) = fly(&world);
    let furthest = headings.iter().map(|h| h.abs()).fold(0.0, f64::max);
    assert!(furthest < 3.0, "turned {furthest} degrees");
    assert!(e >= PROBE_BELOW, "E {e}");
}
