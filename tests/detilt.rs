//! The de-tilt of a body-mounted camera's observation, against the simulator's own
//! camera: what a tilted camera sees, mapped back, is what the level camera sees.

use skyframe::compose::{Layout, Point, Rect, Segment, Subject};
use skyframe::drone::{CameraSpec, Mount, Pose};
use skyframe::finder::CameraModel;
use skyframe::flight::detilt::Detilt;
use skyframe::sim::camera::{Camera, V3};

fn spec(mount: Mount) -> CameraSpec {
    CameraSpec {
        mount,
        ..CameraSpec::default()
    }
}

fn model(s: &CameraSpec) -> CameraModel {
    CameraModel::new(s.width as f64, s.height as f64, s.hfov_deg)
}

fn pixel(c: &Camera, p: V3) -> Point {
    let (x, y, _) = c.project(p).expect("in front");
    Point { x, y }
}

#[test]
fn a_tilted_frames_points_land_where_the_level_camera_sees_them() {
    let body = spec(Mount::Body);
    let pose = Pose {
        x: 0.0,
        y: 0.0,
        z: 1.6,
        yaw_deg: 20.0,
    };
    let level = Camera::mounted(&body, pose, 0.0, 0.0);
    let points = [
        V3::new(0.3, 4.0, 1.7),
        V3::new(-1.5, 5.0, 0.2),
        V3::new(2.0, 6.0, 2.5),
        V3::new(1.9, 3.5, 1.0),
    ];
    for (pitch, roll) in [(12.0, 0.0), (-9.0, 0.0), (0.0, 10.0), (8.0, -11.0)] {
        let tilted = Camera::mounted(&body, pose, pitch, roll);
        let d = Detilt::new(&model(&body), pitch, roll);
        for p in points {
            let seen = pixel(&tilted, p);
            let want = pixel(&level, p);
            let got = d.point(seen);
            let off = (got.x - want.x).hypot(got.y - want.y);
            assert!(off < 0.01, "pitch {pitch} roll {roll}: {got:?} vs {want:?}");
            // And the tilt did move it: the map is not the identity.
            assert!((seen.x - want.x).hypot(seen.y - want.y) > 5.0);
        }
    }
}

#[test]
fn a_level_body_changes_nothing_and_a_tilted_horizon_comes_back_level() {
    let body = spec(Mount::Body);
    let m = model(&body);
    let layout = Layout {
        width: 1280.0,
        height: 720.0,
        subjects: vec![Subject::boxed(Rect::new(400.0, 200.0, 100.0, 300.0))],
        lines: vec![Segment::new(0.0, 300.0, 1280.0, 300.0)],
    };
    assert_eq!(Detilt::new(&m, 0.0, 0.0).layout(&layout), layout);
    // The horizon of a body rolled 10 degrees, seen by the tilted camera.
    let pose = Pose {
        z: 1.5,
        ..Pose::default()
    };
    let tilted = Camera::mounted(&body, pose, 6.0, 10.0);
    let a = pixel(&tilted, V3::new(-1e5, 1e6, 1.5));
    let b = pixel(&tilted, V3::new(1e5, 1e6, 1.5));
    let seen = Layout {
        lines: vec![Segment::new(a.x, a.y, b.x, b.y)],
        ..layout
    };
    assert!(seen.lines[0].angle_deg() > 9.0);
    let back = Detilt::new(&m, 6.0, 10.0).layout(&seen);
    assert!(back.lines[0].angle_deg() < 0.01, "{:?}", back.lines[0]);
}
