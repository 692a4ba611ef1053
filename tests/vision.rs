//! The vision pipeline on real OpenCV with the real Haar cascade from `opencv-data`.

use opencv::core::{Mat, Point, Rect as CvRect, Scalar, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;
use skyframe::assets::PORTRAITS;
use skyframe::bench::sequence::{Footage, SEQUENCE_LEN};
use skyframe::compose::{Point as P, Rect};
use skyframe::vision::circles::{self, CircleParams};
use skyframe::vision::lines::{self, LineParams};
use skyframe::vision::pipeline::to_gray;
use skyframe::vision::{image_file, Pipeline, PipelineConfig, VisionError};
use std::path::Path;

fn canvas(v: f64) -> Mat {
    Mat::new_rows_cols_with_default(720, 1280, CV_8UC3, Scalar::all(v)).unwrap()
}

fn fill(m: &mut Mat, r: CvRect, v: f64) {
    imgproc::rectangle(m, r, Scalar::all(v), -1, imgproc::LINE_8, 0).unwrap();
}

fn still_pipeline() -> Pipeline {
    Pipeline::new(PipelineConfig {
        background: false,
        ..PipelineConfig::default()
    })
    .expect("the cascade from opencv-data loads")
}

#[test]
fn each_portrait_has_exactly_one_face_where_provenance_says() {
    let mut p = still_pipeline();
    for portrait in PORTRAITS {
        let img = image_file::decode(Path::new(portrait.name), portrait.bytes).unwrap();
        let seen = p.still(&img).unwrap();
        let faces: Vec<_> = seen.subjects.iter().filter_map(|s| s.face).collect();
        assert_eq!(faces.len(), 1, "{}: {faces:?}", portrait.name);
        let [x, y, w, h] = portrait.face;
        let iou = faces[0].iou(&Rect::new(x, y, w, h));
        assert!(iou >= 0.7, "{}: IoU {iou}", portrait.name);
        let s = &seen.subjects[0];
        assert_eq!(
            s.anchor,
            Some(faces[0].center()),
            "the anchor is the face centre"
        );
        let f = faces[0];
        assert!(
            s.bbox.y < f.y && s.bbox.y + s.bbox.h > f.y + f.h * 2.0,
            "the body hangs below the face"
        );
        assert!(
            s.bbox.x < f.x && s.bbox.x + s.bbox.w > f.x + f.w,
            "the body is wider than the face"
        );
    }
}

#[test]
fn a_horizontal_and_a_vertical_edge_come_back_as_lines() {
    let mut img = canvas(50.0);
    fill(&mut img, CvRect::new(0, 480, 1280, 240), 200.0);
    fill(&mut img, CvRect::new(800, 0, 480, 480), 120.0);
    let found = lines::detect(&to_gray(&img).unwrap(), &LineParams::default()).unwrap();
    let horizontal = found.iter().find(|l| {
        l.angle_deg() <= 2.0 && (l.y1 - 480.0).abs() <= 5.0 && (l.y2 - 480.0).abs() <= 5.0
    });
    let vertical = found.iter().find(|l| {
        l.angle_deg() >= 88.0 && (l.x1 - 800.0).abs() <= 5.0 && (l.x2 - 800.0).abs() <= 5.0
    });
    assert!(horizontal.is_some_and(|l| l.length() > 1000.0), "{found:?}");
    assert!(vertical.is_some_and(|l| l.length() > 400.0), "{found:?}");
}

#[test]
fn a_line_drawn_in_pieces_comes_back_as_one() {
    let mut img = canvas(40.0);
    for (x0, x1) in [(20, 300), (345, 700), (745, 1260)] {
        imgproc::line(
            &mut img,
            Point::new(x0, 240),
            Point::new(x1, 242),
            Scalar::all(230.0),
            3,
            imgproc::LINE_AA,
            0,
        )
        .unwrap();
    }
    let found = lines::detect(&to_gray(&img).unwrap(), &LineParams::default()).unwrap();
    let near: Vec<_> = found
        .iter()
        .filter(|l| (l.y1 - 241.0).abs() < 8.0 && l.angle_deg() < 2.0)
        .collect();
    assert_eq!(near.len(), 1, "{found:?}");
    assert!(near[0].length() > 1150.0, "{:?}", near[0]);
}

#[test]
fn concentric_circles_off_centre_are_found_within_3_px() {
    let mut img = canvas(200.0);
    let centre = Point::new(410, 290);
    for (r, v) in [(150, 20.0), (110, 220.0), (70, 20.0), (30, 220.0)] {
        imgproc::circle(&mut img, centre, r, Scalar::all(v), -1, imgproc::LINE_AA, 0).unwrap();
    }
    let target = circles::detect(&to_gray(&img).unwrap(), &CircleParams::default())
        .unwrap()
        .expect("the target is found");
    assert!(target.rings >= 2, "{target:?}");
    let d = target.center.distance(P::new(410.0, 290.0));
    assert!(d <= 3.0, "centre off by {d} px: {target:?}");
    let s = target.subject();
    assert!((s.bbox.center().x - 410.0).abs() <= 3.0 && (s.bbox.center().y - 290.0).abs() <= 3.0);

    let mut p = Pipeline::new(PipelineConfig {
        background: false,
        circles: Some(CircleParams::default()),
        ..PipelineConfig::default()
    })
    .unwrap();
    let seen = p.still(&img).unwrap();
    assert_eq!(
        seen.subjects.len(),
        1,
        "the circle set is one subject: {:?}",
        seen.subjects
    );
}

/// A real portrait on the left of a grey frame, concentric rings on the right.
fn face_beside_target() -> Mat {
    let mut img = canvas(200.0);
    let portrait = &PORTRAITS[0];
    let photo = image_file::decode(Path::new(portrait.name), portrait.bytes).unwrap();
    let k = 460.0 / photo.rows() as f64;
    let mut small = Mat::default();
    imgproc::resize(
        &photo,
        &mut small,
        opencv::core::Size::default(),
        k,
        k,
        imgproc::INTER_AREA,
    )
    .unwrap();
    let at = CvRect::new(40, 130, small.cols().min(560), small.rows());
    let src = Mat::roi(&small, CvRect::new(0, 0, at.width, at.height)).unwrap();
    let mut dst = Mat::roi_mut(&mut img, at).unwrap();
    src.copy_to(&mut dst).unwrap();
    for (r, v) in [(150, 20.0), (110, 220.0), (70, 20.0), (30, 220.0)] {
        let c = Point::new(1000, 360);
        imgproc::circle(&mut img, c, r, Scalar::all(v), -1, imgproc::LINE_AA, 0).unwrap();
    }
    img
}

#[test]
fn while_the_target_is_looked_for_it_is_the_only_subject_and_no_face_pass_runs() {
    let img = face_beside_target();
    // Without the target search the portrait's face is a subject of this very frame.
    let mut faces_on = still_pipeline();
    let seen = faces_on.process(&img).unwrap();
    assert!(
        seen.subjects.iter().any(|s| s.face.is_some()),
        "the pasted portrait is found as a face: {:?}",
        seen.subjects
    );

    let mut p = Pipeline::new(PipelineConfig {
        background: false,
        circles: Some(CircleParams::default()),
        ..PipelineConfig::default()
    })
    .unwrap();
    for _ in 0..5 {
        let seen = p.process(&img).unwrap();
        assert_eq!(seen.subjects.len(), 1, "{:?}", seen.subjects);
        let target = &seen.subjects[0];
        assert!(
            target.face.is_none(),
            "the subject is the target: {target:?}"
        );
        assert!((target.bbox.center().x - 1000.0).abs() <= 3.0, "{target:?}");
    }
    assert_eq!(
        p.detector_calls(),
        (0, 0),
        "no face pass while on the target"
    );
    let still = p.still(&img).unwrap();
    assert_eq!(still.subjects.len(), 1, "{:?}", still.subjects);

    // Back to a people style: faces are looked for again, from the next frame.
    p.set_circles(false);
    let seen = p.process(&img).unwrap();
    assert!(
        seen.subjects.iter().any(|s| s.face.is_some()),
        "{:?}",
        seen.subjects
    );
}

#[test]
fn with_nothing_tracked_a_full_pass_runs_every_third_frame_and_a_face_is_found_within_three() {
    let mut p = still_pipeline();
    let empty = canvas(120.0);
    for _ in 0..10 {
        assert!(p.process(&empty).unwrap().subjects.is_empty());
    }
    assert_eq!(p.detector_calls().0, 4, "passes on frames 1, 4, 7 and 10");
    // The face comes on frame 11; the next pass is due on frame 13.
    let img = face_beside_target();
    let found_on = (1..=3).find(|_| {
        let seen = p.process(&img).unwrap();
        seen.subjects.iter().any(|s| s.face.is_some())
    });
    assert_eq!(
        found_on,
        Some(3),
        "found on its third frame, when the pass is due"
    );
    assert_eq!(p.detector_calls().0, 5);
}

#[test]
fn a_moving_face_is_tracked_without_detecting_every_frame() {
    let mut footage = Footage::new(1).unwrap();
    let mut p = still_pipeline();
    let mut followed = 0;
    for _ in 0..SEQUENCE_LEN {
        let f = footage.next_frame().unwrap();
        let seen = p.process(&f.image).unwrap();
        let faces: Vec<_> = seen.subjects.iter().filter_map(|s| s.face).collect();
        if f.faces
            .iter()
            .all(|t| faces.iter().any(|s| s.iou(t) >= 0.5))
        {
            followed += 1;
        }
    }
    let (full, local) = p.detector_calls();
    assert!(
        followed >= 95,
        "followed on {followed} of {SEQUENCE_LEN} frames"
    );
    assert!(full <= 10, "{full} full passes in {SEQUENCE_LEN} frames");
    assert!(local <= SEQUENCE_LEN as u64 / 2, "{local} windowed passes");
}

#[test]
fn a_face_that_leaves_is_dropped_soon() {
    let mut footage = Footage::new(1).unwrap();
    let mut p = still_pipeline();
    for _ in 0..10 {
        let f = footage.next_frame().unwrap();
        p.process(&f.image).unwrap();
    }
    let empty = canvas(90.0);
    let mut gone_after = None;
    for i in 1..=30 {
        if p.process(&empty).unwrap().subjects.is_empty() {
            gone_after = Some(i);
            break;
        }
    }
    let n = gone_after.expect("the face is dropped within 30 frames");
    assert!(n <= 12, "dropped after {n} frames");
}

#[test]
fn a_missing_cascade_names_the_file_and_the_package() {
    let err = Pipeline::new(PipelineConfig {
        cascade: "/nowhere/haarcascade_frontalface_default.xml".into(),
        ..PipelineConfig::default()
    })
    .err()
    .expect("no cascade, no pipeline");
    let msg = err.to_string();
    assert!(matches!(err, VisionError::CascadeMissing { .. }));
    assert!(
        msg.contains("/nowhere/haarcascade_frontalface_default.xml"),
        "{msg}"
    );
    assert!(msg.contains("opencv-data"), "{msg}");
}

fn yunet_still() -> Pipeline {
    Pipeline::new(PipelineConfig {
        detector: skyframe::vision::FaceDetectorKind::Yunet,
        // Where scripts/setup installs the model.
        model: Some(skyframe::config::paths::installed_model()),
        background: false,
        ..PipelineConfig::default()
    })
    .expect("the YuNet model is installed (scripts/setup)")
}

fn photo(name: &str) -> Mat {
    let path = format!(
        "{}/tests/fixtures/photos/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    image_file::load(Path::new(&path)).unwrap()
}

#[test]
fn yunet_anchors_a_face_between_its_eyes_and_knows_a_head_turned_side_on() {
    let mut p = yunet_still();
    // Facing the camera: the anchor is between the eyes, in the upper half of the box.
    let seen = p.still(&photo("astronaut.png")).unwrap();
    assert_eq!(seen.faces.len(), 1, "{:?}", seen.faces);
    let face = seen.faces[0];
    let (turn, anchor) = (face.turn().expect("landmarks"), face.anchor());
    assert!(turn.abs() < 0.3 && !face.side_on(), "turn {turn}");
    let r = face.rect;
    assert!(
        anchor.y > r.y && anchor.y < r.y + r.h / 2.0,
        "{anchor:?} in {r:?}"
    );
    assert!(
        (anchor.x - r.center().x).abs() < 0.15 * r.w,
        "{anchor:?} in {r:?}"
    );
    assert_eq!(
        seen.subjects[0].anchor,
        Some(anchor),
        "the subject's anchor"
    );
    // The cameraman, side-on behind his tripod: the nose is out past the eyes.
    let seen = p.still(&photo("camera.png")).unwrap();
    assert_eq!(seen.faces.len(), 1, "{:?}", seen.faces);
    assert!(seen.faces[0].side_on(), "turn {:?}", seen.faces[0].turn());
}

/// Megamind.avi's first `n` frames through `cfg`'s pipeline, handed over at the clip's
/// 24 frames a second; the frames with a subject, and the side-on looks.
fn megamind(cfg: PipelineConfig, n: usize) -> (usize, (u64, u64)) {
    use skyframe::vision::video_file::VideoFile;
    use std::time::{Duration, Instant};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/video/Megamind.avi");
    let mut video = VideoFile::open(&path).unwrap();
    let mut p = Pipeline::new(cfg).unwrap();
    let start = Instant::now();
    let mut with = 0;
    for i in 0..n {
        let frame = video
            .next_frame()
            .unwrap()
            .expect("Megamind.avi has 270 frames");
        let due = start + Duration::from_secs_f64(i as f64 / 24.0);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        with += usize::from(!p.process(&frame).unwrap().subjects.is_empty());
    }
    (with, p.side_on_looks().unwrap())
}

#[test]
fn side_on_looks_around_real_close_faces_never_run_on_the_frames_thread() {
    // The profile cascade around one of these faces costs more than a frame's time
    // (35 to 55 ms on one core): with the background thread on, each look runs on its
    // own thread, and the faces are still followed.
    let (with, (in_line, threaded)) = megamind(PipelineConfig::default(), 120);
    assert_eq!(in_line, 0, "side-on looks on the frames' thread");
    assert!(threaded > 0, "no side-on look ran at all");
    // A subject on 105 of 120 frames alone, 75 to 94 at load 6: the looks wait for
    // their thread. Half the frames is the floor that says the faces are followed.
    assert!(with >= 60, "a subject on {with} of 120 frames");
    // Repeatable runs (background off) keep them in line, as before.
    let cfg = PipelineConfig {
        background: false,
        ..PipelineConfig::default()
    };
    let (with, (in_line, threaded)) = megamind(cfg, 60);
    assert!(
        in_line > 0 && threaded == 0,
        "{in_line} in line, {threaded} threaded"
    );
    assert!(with >= 40, "a subject on {with} of 60 frames");
}

#[test]
fn the_cascade_finds_the_two_portraits_of_a_panning_clip_and_keeps_them() {
    // The same clip `bench vision` times, run in line (background off) so that what is
    // found does not hang on the machine's load: every face pass is the clip's own.
    use skyframe::vision::video_file::VideoFile;
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/video/pan_two_portraits.avi");
    let mut video = VideoFile::open(&path).unwrap();
    let cfg = PipelineConfig {
        background: false,
        ..PipelineConfig::default()
    };
    let mut p = Pipeline::new(cfg).unwrap();
    let (mut with, mut most, mut first) = (0, 0, None);
    let mut i = 0;
    while let Some(frame) = video.next_frame().unwrap() {
        let n = p.process(&frame).unwrap().subjects.len();
        if n > 0 {
            with += 1;
            first.get_or_insert(i);
        }
        most = most.max(n);
        i += 1;
    }
    assert_eq!(i, 40);
    let first = first.expect("the portraits were never found");
    assert!(first <= 1, "first found on frame {first}");
    assert!(with >= 38, "a subject on {with} of 40 frames");
    assert!(most <= 2, "{most} subjects where there are two portraits");
}
