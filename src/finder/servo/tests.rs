//! Tests of `servo`.

use super::*;
use crate::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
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

/// The view at tick `tick` (30 a second) of a drone holding still at `pose`, seeing
/// `layout` scored in `style`, with the test camera and no gimbal.
fn view_of<'a>(tick: usize, layout: &'a Layout, style: &'a Style, pose: Pose) -> View<'a> {
    View {
        t: tick as f64 / 30.0,
        ..crate::finder::test_view(Some(layout), score(layout, style), style, pose)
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
        let pose = Pose {
            yaw_deg: yaw,
            ..Pose::default()
        };
        let view = view_of(tick, &layout, &style, pose);
        let d = servo.step(&view);
        if d.converged {
            return (headings, view.score.e);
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

/// A subject seen by a camera on a pitch gimbal at `pitch` degrees (positive up), from
/// a drone at height `z`: its face sinks down the frame as the camera or the drone rises.
fn gimballed_layout(cam: &CameraModel, pitch: f64, z: f64) -> Layout {
    // The face 3 m ahead, 1 m above the camera at z = 0.
    let (d, up) = (3.0, 1.0 - z);
    let angle = (up / d).atan() - pitch.to_radians();
    let v = H / 2.0 - cam.focal * angle.tan();
    let face = cam.focal * 0.2 / d;
    let u = W * 2.0 / 3.0;
    let face_box = Rect::new(u - face / 2.0, v - face / 2.0, face, face);
    Layout {
        width: W,
        height: H,
        subjects: vec![crate::vision::body::person_from_face(face_box, W, H).unwrap()],
        lines: vec![],
    }
}

/// Flies the servo on a gimballed camera (when `gimbal`) that turns at 60 degrees a
/// second; the height and pitch it ends at, and the throttle it used.
fn fly_gimballed(gimbal: bool) -> (f64, f64, f64, bool) {
    let style = Style::builtin("single-thirds").unwrap();
    let cam = CameraModel::new(W, H, 80.0);
    let mut servo = Servo::new(SearchParams::default());
    let (mut z, mut pitch, mut target) = (0.0, 0.0, None::<f64>);
    let mut throttle = 0.0;
    for tick in 0..30 * 20 {
        let layout = gimballed_layout(&cam, pitch, z);
        let pose = Pose {
            z: 1.5 + z,
            ..Pose::default()
        };
        let view = View {
            gimbal: gimbal.then_some(crate::finder::GimbalView {
                pitch_deg: pitch,
                range_deg: (-90.0, 30.0),
                commanded_deg: target,
            }),
            ..view_of(tick, &layout, &style, pose)
        };
        let d = servo.step(&view);
        if !gimbal {
            assert_eq!(d.gimbal_pitch_deg, None, "no gimbal: never pointed");
        }
        if d.converged {
            return (z, pitch, throttle, true);
        }
        if let Some(p) = d.gimbal_pitch_deg {
            assert!((-90.0..=30.0).contains(&p), "clamped: {p}");
            target = Some(p);
        }
        if let Some(t) = target {
            pitch += (t - pitch).clamp(-2.0, 2.0);
        }
        z += d.stick.throttle * 0.7 / 30.0;
        throttle += d.stick.throttle.abs() / 30.0;
    }
    (z, pitch, throttle, false)
}

#[test]
fn with_a_gimbal_the_servo_places_the_subject_by_tilt_not_throttle() {
    let (z, pitch, throttle, done) = fly_gimballed(false);
    assert!(done, "throttle alone converges");
    assert!(z > 0.3 && pitch == 0.0, "it climbed {z} m");
    assert!(throttle > 0.3, "{throttle}");
    let (zt, pitch_t, throttle_t, done_t) = fly_gimballed(true);
    assert!(done_t, "with the gimbal it converges");
    assert!(pitch_t > 4.0, "it tilted up: {pitch_t}");
    assert!(zt.abs() < 0.05, "it held its height: {zt}");
    assert!(
        throttle_t < 0.2 * throttle,
        "throttle {throttle_t} against {throttle}"
    );
}

#[test]
fn a_move_about_the_dead_band_is_flown_on_until_it_is_well_inside() {
    use super::stages::axes_flown;
    // 0.08 m forward, inside the pitch axis's 0.10 m dead band: not started.
    assert_eq!(axes_flown([0.0, 0.0, 0.0, 0.08], [false; 4]), [false; 4]);
    // Beyond it: started; 0.08 m then keeps it going, so the drone is not braked and
    // started again as the plan's noise takes the move across the band.
    let flying = axes_flown([0.0, 0.0, 0.0, 0.3], [false; 4]);
    assert_eq!(flying, [false, false, false, true]);
    assert_eq!(axes_flown([0.0, 0.0, 0.0, -0.08], flying), flying);
    // Well inside the band, 0.05 m: stopped.
    assert_eq!(axes_flown([0.0, 0.0, 0.0, 0.05], flying), [false; 4]);
    // Each axis has its own band: a 1.0 degree turn is inside the yaw's.
    assert_eq!(axes_flown([0.0, 0.0, 1.0, 0.0], [false; 4]), [false; 4]);
}

/// A frame with one subject, its body a region-size peak and its face on the upper
/// third row at `x` px.
fn one_subject_at(x: f64) -> Layout {
    let mut subject = Subject::boxed(Rect::new(x - 128.0, 210.0, 256.0, 360.0));
    subject.anchor = Some(Point::new(x, H / 3.0));
    Layout {
        width: W,
        height: H,
        subjects: vec![subject],
        lines: vec![],
    }
}

/// A servo flown back to its best view (E 0.99, at the pose it is now at), where the
/// subject now stands at `subject_x`: whether it takes the photo, and the E there.
fn arrives_back_and_captures(subject_x: f64) -> (bool, f64) {
    let style = Style::builtin("single-thirds").unwrap();
    let layout = one_subject_at(subject_x);
    let e = score(&layout, &style).e;
    let pose = Pose {
        z: 1.5,
        ..Pose::default()
    };
    let mut servo = Servo::new(SearchParams::default());
    servo.best = Some((0.99, pose));
    servo.stage = Stage::Returning(FlyTo::new(pose, false), 0.0, None);
    for tick in 0..30 * 3 {
        let d = servo.step(&view_of(tick, &layout, &style, pose));
        if d.converged {
            return (true, e);
        }
        if matches!(servo.stage, Stage::Servoing) {
            assert!(servo.returned, "it does not fly back there again");
            return (false, e);
        }
    }
    panic!("neither captured nor servoing on after 3 s back at the view");
}

#[test]
fn back_at_a_view_the_subject_has_walked_out_of_it_servos_on_instead_of_capturing() {
    // The subject still on the right third: the view is there, take it.
    let (taken, e) = arrives_back_and_captures(W * 2.0 / 3.0);
    assert!(e >= SearchParams::default().tau, "E {e}");
    assert!(taken, "the view is still there (E {e}): captured");
    // The subject walked on to the frame's edge: no photo of that.
    let (taken, e) = arrives_back_and_captures(W - 150.0);
    assert!(e < SearchParams::default().tau, "E {e}");
    assert!(!taken, "the view is gone (E {e}): servo on from here");
}

/// A servo flying back to its best view seen, at a pose 0.4 m ahead and scoring
/// `best_over_here` more than the view it sees now, held where it is by a drone that
/// does not get there (a gust, a noisy position), having seen `usual` subjects where it
/// now sees one: the seconds until it captures, or None if it gave the return up.
fn returning_short_of_the_pose(best_over_here: f64, usual: usize) -> Option<f64> {
    let style = Style::builtin("single-thirds").unwrap();
    let layout = one_subject_at(W * 2.0 / 3.0);
    let e = score(&layout, &style).e;
    assert!(e >= SearchParams::default().tau, "E {e}");
    let here = Pose {
        z: 1.5,
        ..Pose::default()
    };
    let there = Pose { y: 0.4, ..here };
    let mut servo = Servo::new(SearchParams::default());
    servo.best = Some((e + best_over_here, there));
    servo.counts = vec![usual];
    servo.stage = Stage::Returning(FlyTo::new(there, false), 0.0, None);
    for tick in 0..30 * 6 {
        let d = servo.step(&view_of(tick, &layout, &style, here));
        if d.converged {
            return Some(tick as f64 / 30.0);
        }
        if matches!(servo.stage, Stage::Servoing) {
            return None;
        }
    }
    panic!("neither captured nor servoing on after 6 s");
}

#[test]
fn flying_back_to_the_best_view_it_is_back_once_the_view_is_even_short_of_the_pose() {
    // The frames score as the best view did: it is back, whatever the pose says.
    let t = returning_short_of_the_pose(0.0, 1).expect("captured");
    assert!(t < 0.5, "captured after {t:.2} s");
    // Within the margin: back as well.
    assert!(returning_short_of_the_pose(BACK_MARGIN * 0.5, 1).is_some());
    // The best view scored 0.02 more: not back; once the return's time is up it servos
    // on from here.
    assert_eq!(returning_short_of_the_pose(0.02, 1), None);
    // A subject of two missed (a detector's flicker): the E of the one left is not the
    // view's, however high.
    assert_eq!(returning_short_of_the_pose(0.0, 2), None);
}
