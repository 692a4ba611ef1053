//! The simulator: camera, dynamics, determinism, the cascade on rendered people, scene
//! files and the oracle.

use skyframe::compose::Style;
use skyframe::config::settings::Airframe;
use skyframe::drone::{FlightState, Image, Pose, Stick};
use skyframe::link::Link;
use skyframe::sim::camera::Camera;
use skyframe::sim::dynamics::Dynamics;
use skyframe::sim::link::{SimLink, SimOptions};
use skyframe::sim::render::Renderer;
use skyframe::sim::scene::{Scene, Wind};
use skyframe::sim::world::World;
use skyframe::sim::{oracle, truth};
use skyframe::vision::{Pipeline, PipelineConfig};
use std::process::Command;

/// The Haar pipeline, its passes in line (a repeatable sequence of frames).
fn cascade() -> Pipeline {
    Pipeline::new(PipelineConfig {
        background: false,
        ..PipelineConfig::default()
    })
    .unwrap()
}

fn portrait() -> Scene {
    Scene::builtin("portrait").unwrap().unwrap()
}

fn flying(start: Pose) -> Dynamics {
    let mut d = Dynamics::new(start, Wind::default(), Airframe::default(), 3);
    d.takeoff();
    for _ in 0..2000 {
        d.step(0.005);
        if d.state.flight == FlightState::Flying {
            break;
        }
    }
    assert_eq!(d.state.flight, FlightState::Flying);
    d
}

#[test]
fn a_person_straight_ahead_is_centred() {
    let scene = portrait();
    let world = World::at(&scene, 0.0);
    let face_z = 1.70 - 0.09 - 0.10;
    let cam = Camera::new(
        &scene.camera,
        Pose {
            x: 0.0,
            y: -3.0,
            z: 1.5,
            yaw_deg: 0.0,
        },
    );
    let subjects = truth::subjects(&cam, &world);
    assert_eq!(subjects.len(), 1);
    let a = subjects[0].anchor.unwrap();
    assert!((a.x - 640.0).abs() <= 1.0, "{a:?}");
    let (_, v, _) = cam.project([0.0, -0.121 + 0.0, face_z].into()).unwrap();
    assert!((a.y - v).abs() <= 1.5, "{a:?} vs {v}");
}

#[test]
fn full_stick_never_exceeds_the_limits() {
    let a = Airframe::default();
    for stick in [
        Stick {
            throttle: 1.0,
            roll: 1.0,
            yaw: 1.0,
            pitch: 1.0,
        },
        Stick {
            throttle: -1.0,
            roll: -1.0,
            yaw: -1.0,
            pitch: 1.0,
        },
        Stick {
            throttle: 5.0,
            roll: -9.0,
            yaw: 3.0,
            pitch: -7.0,
        },
    ] {
        let mut d = flying(Pose {
            x: 0.0,
            y: 0.0,
            z: 2.0,
            yaw_deg: 30.0,
        });
        d.command(stick);
        for _ in 0..400 {
            d.step(0.005);
            let v = d.state.vel;
            assert!(v[0].hypot(v[1]) <= a.top_speed() * 1.001, "{v:?}");
            assert!(v[2].abs() <= a.max_climb * 1.001, "{v:?}");
            assert!(d.state.yaw_rate_deg.abs() <= a.max_yaw_rate_deg * 1.001);
            assert!(d.state.pitch_deg.abs() <= a.max_tilt_deg * 1.001);
        }
    }
}

#[test]
fn zero_stick_settles_to_hover_and_the_ground_holds() {
    let mut d = flying(Pose {
        x: 0.0,
        y: 0.0,
        z: 1.0,
        yaw_deg: 0.0,
    });
    d.command(Stick {
        throttle: 0.0,
        roll: 1.0,
        yaw: 1.0,
        pitch: 1.0,
    });
    for _ in 0..400 {
        d.step(0.005);
    }
    d.command(Stick::HOVER);
    for _ in 0..1200 {
        d.step(0.005);
    }
    let v = d.state.vel;
    assert!(v[0].hypot(v[1]) < 0.02 && v[2].abs() < 0.01, "{v:?}");
    assert!(d.state.yaw_rate_deg.abs() < 0.1);
    d.command(Stick {
        throttle: -1.0,
        ..Stick::HOVER
    });
    for _ in 0..2000 {
        d.step(0.005);
        assert!(d.state.pos[2] >= 0.0);
    }
    assert_eq!(
        d.state.flight,
        FlightState::Landed,
        "descending into the ground lands"
    );
}

fn fly_pattern(seed: u64) -> (Vec<String>, Vec<Vec<u8>>) {
    let mut scene = portrait();
    scene.wind = Wind {
        mean: [0.3, 0.0],
        gust: 0.5,
    };
    let mut link = SimLink::new(
        scene,
        SimOptions {
            seed,
            ..SimOptions::default()
        },
    )
    .unwrap();
    link.takeoff().unwrap();
    let mut telemetry = Vec::new();
    let mut frames = Vec::new();
    for i in 0..120 {
        let k = i as f64 / 20.0;
        link.send(Stick {
            throttle: 0.2 * k.sin(),
            roll: 0.3,
            yaw: -0.2,
            pitch: 0.4 * k.cos(),
        })
        .unwrap();
        link.advance(1.0 / 30.0).unwrap();
        telemetry.push(serde_json::to_string(&link.telemetry().unwrap()).unwrap());
        if let Some(f) = link.frame() {
            if i % 10 == 0 {
                frames.push(f.image.get().bgr.clone());
            }
        }
    }
    (telemetry, frames)
}

#[test]
fn same_seed_same_flight_to_the_bit() {
    let (t1, f1) = fly_pattern(11);
    let (t2, f2) = fly_pattern(11);
    assert_eq!(t1, t2);
    assert!(f1 == f2 && !f1.is_empty());
    let (t3, _) = fly_pattern(12);
    assert_ne!(t1, t3, "another seed gives other gusts and noise");
}

fn render(scene: &Scene, pose: Pose) -> (Image, Vec<skyframe::compose::Subject>) {
    let r = Renderer::new().unwrap();
    let cam = Camera::new(&scene.camera, pose);
    let world = World::at(scene, 0.0);
    let mut img = Image::new(cam.width, cam.height);
    r.render(&cam, &world, &mut img);
    (img, truth::subjects(&cam, &world))
}

/// The profile cascade's reach on the 1280x720 frame is about 2.5 m: beyond it the
/// side-on face is too few pixels for it.
#[test]
fn a_head_turned_side_on_shows_a_profile_the_profile_cascade_finds() {
    let mut pipeline = cascade();
    let mut scene = portrait();
    for facing in [90.0, 270.0] {
        scene.subjects[0].facing_deg = facing;
        for dist in [2.0, 2.5] {
            let pose = Pose {
                x: 0.0,
                y: -dist,
                z: 1.5,
                yaw_deg: 0.0,
            };
            let (img, truth) = render(&scene, pose);
            // Truth reports the side-on face, on the side of the head toward the drone.
            let t = truth[0].face.expect("a face side-on");
            let head_x = 640.0;
            if facing == 90.0 {
                assert!(t.center().x > head_x - 5.0, "{facing}: {t:?}");
            } else {
                assert!(t.center().x < head_x + 5.0, "{facing}: {t:?}");
            }
            let seen = pipeline
                .still(&skyframe::vision::mat::to_mat(&img).unwrap())
                .unwrap();
            let faces: Vec<_> = seen.subjects.iter().filter_map(|s| s.face).collect();
            assert_eq!(faces.len(), 1, "facing {facing} at {dist} m: {faces:?}");
            let c = faces[0].center();
            assert!(
                c.x > t.x - 0.5 * t.w && c.x < t.x + 1.5 * t.w && c.y > t.y && c.y < t.y + t.h,
                "facing {facing} at {dist} m: {:?} vs {t:?}",
                faces[0]
            );
        }
    }
}

/// The staged group's third person, at the left edge of the frame: how many faces each
/// detector finds left of the two others (x < 300 px), seen from `west` metres west of
/// the scene's start.
fn third_found(scene: &Scene, pipeline: &mut Pipeline, west: f64) -> (usize, usize) {
    let pose = Pose {
        x: scene.start.x - west,
        ..scene.start
    };
    let (img, truth) = render(scene, pose);
    let left = |f: &skyframe::compose::Rect| f.center().x < 300.0;
    let by_truth = truth.iter().filter_map(|s| s.face).filter(left).count();
    pipeline.reset();
    let seen = pipeline
        .still(&skyframe::vision::mat::to_mat(&img).unwrap())
        .unwrap();
    let by_cascade = seen
        .subjects
        .iter()
        .filter_map(|s| s.face)
        .filter(left)
        .count();
    (by_truth, by_cascade)
}

#[test]
fn the_staged_groups_third_person_is_found_once_the_drone_has_drifted_west() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/profiles/scenes/paper/fig6-group-staged.toml"
    );
    let scene = Scene::parse(path, &std::fs::read_to_string(path).unwrap()).unwrap();
    let mut pipeline = cascade();
    // From the start (and the drift of the take-off, some 0.1 m) the middle of the face
    // is beyond the frame's left edge: neither detector finds them.
    for west in [0.0, 0.1] {
        assert_eq!(
            third_found(&scene, &mut pipeline, west),
            (0, 0),
            "{west} m west"
        );
    }
    // Drifted further west the face comes in: its middle first (the geometry), then all
    // of it (the cascade).
    assert_eq!(third_found(&scene, &mut pipeline, 0.3).0, 1);
    for west in [0.4, 0.5] {
        assert_eq!(
            third_found(&scene, &mut pipeline, west),
            (1, 1),
            "{west} m west"
        );
    }
}

#[test]
fn a_subject_turns_the_short_way_at_90_degrees_a_second() {
    let mut s = portrait().subjects[0].clone();
    s.facing_deg = 180.0;
    s.turns = vec![[2.0, 90.0], [4.0, 0.0], [4.5, 180.0]];
    let at = |t: f64| s.facing_at(t);
    assert_eq!(at(1.0), 180.0);
    assert!((at(2.5) - 135.0).abs() < 1e-9);
    assert!((at(3.5) - 90.0).abs() < 1e-9);
    // At 4 s a turn to 0 begins (the short way, 90 degrees left); at 4.5 s it is
    // interrupted at 45 and turns back to 180, which takes 1.5 s.
    assert!((at(4.5) - 45.0).abs() < 1e-9);
    assert!((at(5.0) - 90.0).abs() < 1e-9);
    assert!((at(7.0) - 180.0).abs() < 1e-9);
    let world = World::at(&portrait(), 0.0);
    assert_eq!(world.people[0].side_quads.len(), 2);
}

#[test]
fn the_cascade_finds_the_rendered_face_at_2_3_and_4_m_and_not_from_behind() {
    let mut pipeline = cascade();
    let mut scene = portrait();
    for face in ["astronaut", "hopper"] {
        scene.subjects[0].face = Some(face.into());
        for dist in [2.0, 3.0, 4.0] {
            let (img, truth) = render(
                &scene,
                Pose {
                    x: 0.3,
                    y: -dist,
                    z: 1.5,
                    yaw_deg: 3.0,
                },
            );
            let seen = pipeline
                .still(&skyframe::vision::mat::to_mat(&img).unwrap())
                .unwrap();
            let faces: Vec<_> = seen.subjects.iter().filter_map(|s| s.face).collect();
            assert_eq!(faces.len(), 1, "{face} at {dist} m: {faces:?}");
            let t = truth[0].face.unwrap();
            let c = faces[0].center();
            assert!(
                c.x > t.x && c.x < t.x + t.w && c.y > t.y && c.y < t.y + t.h,
                "{face} at {dist} m: {:?} vs {t:?}",
                faces[0]
            );
            // The cascade's box on Hopper takes in the hairline, up to 1.6 times the
            // truth's side at some distances: IoU 0.32 at worst from 1.5 to 4.75 m.
            assert!(
                faces[0].iou(&t) > 0.3,
                "{face} at {dist} m: {:?} vs {t:?}",
                faces[0]
            );
        }
    }
    scene.subjects[0].facing_deg = 0.0;
    for dist in [2.0, 3.0] {
        let (img, truth) = render(
            &scene,
            Pose {
                x: 0.0,
                y: -dist,
                z: 1.5,
                yaw_deg: 0.0,
            },
        );
        assert!(truth.is_empty(), "turned away, no truth face");
        let seen = pipeline
            .still(&skyframe::vision::mat::to_mat(&img).unwrap())
            .unwrap();
        assert!(
            seen.subjects.iter().all(|s| s.face.is_none()),
            "turned away at {dist} m"
        );
    }
}

/// A head shows one face: seen from 45 degrees off its front, the frontal one and not
/// the profile on the side of the head beside it; from more than 60 degrees off, the
/// profile and not the frontal one.
#[test]
fn a_head_shows_its_profile_only_from_well_off_its_front() {
    let world = World::at(&portrait(), 0.0);
    let p = world.people[0];
    let head = |deg: f64| {
        // The subject faces south (-y); `deg` east of that, 3 m away at head height.
        let (s, c) = deg.to_radians().sin_cos();
        skyframe::sim::camera::V3::new(3.0 * s, -3.0 * c, 1.5)
    };
    // side_quads[0] is the subject's right, on the west when facing south.
    for deg in [0.0, 30.0, 45.0, 55.0] {
        assert!(p.face_quad.seen_from(head(deg)), "front at {deg}");
        assert!(!p.side_quads[1].seen_from(head(deg)), "left side at {deg}");
        assert!(
            !p.side_quads[0].seen_from(head(-deg)),
            "right side at -{deg}"
        );
    }
    for deg in [65.0, 80.0, 90.0, 110.0] {
        assert!(!p.face_quad.seen_from(head(deg)), "no front at {deg}");
        assert!(!p.face_quad.seen_from(head(-deg)), "no front at -{deg}");
        assert!(p.side_quads[1].seen_from(head(deg)), "left side at {deg}");
        assert!(
            p.side_quads[0].seen_from(head(-deg)),
            "right side at -{deg}"
        );
    }
}

/// The portrait's face followed by `pipeline` while the gimbal turns at its full rate,
/// 60 degrees a second (2 a frame), down 8 degrees to up 8 and back, seven times, seen
/// from `dist` m on the bearing the servo flies it to (45 degrees off the subject's
/// front): for each frame after the first ten, the faces seen and how far the first is
/// off the face, px, against the face's height.
fn followed_through_a_gimbal_sweep(pipeline: &mut Pipeline, dist: f64) -> Vec<(usize, f64, f64)> {
    let mut scene = portrait();
    let k = dist / 2.0_f64.hypot(2.0);
    let pose = Pose {
        x: 2.0 * k,
        y: -2.0 * k,
        z: 1.47,
        yaw_deg: 297.8,
    };
    let r = Renderer::new().unwrap();
    let world = World::at(&scene, 0.0);
    let mut out = Vec::new();
    for i in 0..120 {
        let k = (i + 6) % 16;
        let down = if i < 10 {
            8.0
        } else if k <= 8 {
            8.0 - 2.0 * k as f64
        } else {
            -8.0 + 2.0 * (k - 8) as f64
        };
        scene.camera.tilt_deg = down;
        let cam = Camera::new(&scene.camera, pose);
        let mut img = Image::new(cam.width, cam.height);
        r.render(&cam, &world, &mut img);
        let t = truth::subjects(&cam, &world)[0]
            .face
            .expect("the face in view");
        let seen = pipeline
            .process(&skyframe::vision::mat::to_mat(&img).unwrap())
            .unwrap();
        let faces: Vec<_> = seen.subjects.iter().filter_map(|s| s.face).collect();
        if i >= 10 {
            let off = faces.first().map_or(f64::INFINITY, |f| {
                let (a, b) = (f.center(), t.center());
                (a.x - b.x).abs().max((a.y - b.y).abs())
            });
            out.push((faces.len(), off, t.h));
        }
    }
    out
}

/// The cascade's track stays on the face through the sweep (the picture moves some 27 px
/// a frame), one face throughout. Followed by the skin-coloured blob alone (CamShift),
/// it stayed on the neck below a face moving up the frame: more than half a face off on
/// 47 of these 110 frames, 164 px at worst.
#[test]
fn a_face_followed_while_the_gimbal_turns_at_full_rate_stays_on_it() {
    let mut pipeline = cascade();
    for (i, (n, off, h)) in followed_through_a_gimbal_sweep(&mut pipeline, 2.83)
        .into_iter()
        .enumerate()
    {
        assert_eq!(n, 1, "frame {i}: {n} faces");
        assert!(
            off <= 0.25 * h,
            "frame {i}: {off:.0} px off a {h:.0} px face"
        );
    }
}

#[test]
fn the_oracle_beats_the_start_and_stays_in_the_volume() {
    for (name, style) in [
        ("portrait", "single-thirds"),
        ("two-friends", "group"),
        ("circles", "validation"),
    ] {
        let scene = Scene::builtin(name).unwrap().unwrap();
        let style = Style::builtin(style).unwrap();
        let best = oracle::search(&scene, &style);
        let world = World::at(&scene, 0.0);
        let start = oracle::evaluate(&scene, &world, &style, scene.start).e;
        assert!(best.e_best >= start, "{name}: {} < {start}", best.e_best);
        assert!(best.e_best > 0.95, "{name}: {}", best.e_best);
        let p = best.pose;
        assert!(scene.volume.contains([p.x, p.y, p.z]), "{name}: {p:?}");
        let again = oracle::evaluate(&scene, &world, &style, p).e;
        assert!((again - best.e_best).abs() < 1e-12);
    }
}

fn skyframe(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn oracle_and_list_scenes_on_the_command_line() {
    let out = skyframe(&["oracle", "--scene", "portrait", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scene"], "portrait");
    assert_eq!(v["style"], "single-thirds");
    assert!(v["E_best"].as_f64().unwrap() > 0.95);
    assert_eq!(v["pose"].as_array().unwrap().len(), 4);
    let out = skyframe(&["list", "scenes"]);
    let text = String::from_utf8(out.stdout).unwrap();
    for name in [
        "portrait",
        "two-friends",
        "group",
        "walker",
        "circles",
        "landscape",
    ] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name}: {text}");
    }
    let out = skyframe(&["oracle", "--scene", "beach"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("no scene named `beach`; known: portrait")
    );
}

#[test]
fn bad_scene_files_name_the_file_the_key_and_the_fix() {
    let cases = [
        (
            "unknown-key.toml",
            ":16:1: unknown field `hat`, expected one of `kind`",
        ),
        (
            "unknown-face.toml",
            "`subject[0].face` = \"einstein\" is not allowed; use \"astronaut\" or \"hopper\"",
        ),
        (
            "unknown-kind.toml",
            "unknown variant `dog`, expected `person` or `circles`",
        ),
        (
            "wide-fov.toml",
            "`camera.hfov_deg` = 200 is not allowed; use a number from 20 to 150 degrees",
        ),
        (
            "circles-without-radius.toml",
            "`subject[0].radius` = missing",
        ),
        (
            "start-outside.toml",
            "`start` = (9, -3, 1.5) is not allowed; use a point inside [volume]",
        ),
        ("empty-volume.toml", "`volume.max[0]` = -5 is not allowed"),
        (
            "negative-gust.toml",
            "`wind.gust` = -1 is not allowed; use a number from 0 to 10 m/s",
        ),
        ("missing-keys.toml", "missing field `y`"),
        (
            "flat-structure.toml",
            "`structure[0].size[1]` = 0 is not allowed",
        ),
        (
            "turns-out-of-order.toml",
            "`subject[0].turns[1][0]` = 3 is not allowed; use a time from 6 (the turn before) to 3600 s: turns go in time order",
        ),
    ];
    let dir = format!(
        "{}/tests/fixtures/invalid/scenes",
        env!("CARGO_MANIFEST_DIR")
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        cases.len(),
        "every fixture has a case"
    );
    for (file, want) in cases {
        let path = format!("{dir}/{file}");
        let out = skyframe(&["oracle", "--scene", &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want) && err.contains(&path), "{file}: {err}");
    }
}

#[test]
fn the_truth_horizon_turns_with_a_body_mounted_camera_and_stays_level_on_a_gimbal() {
    let world = World::at(&portrait(), 0.0);
    let pose = Pose {
        x: 0.0,
        y: -3.0,
        z: 1.5,
        yaw_deg: 0.0,
    };
    for (mount, want) in [
        (skyframe::drone::Mount::Body, 10.0),
        (skyframe::drone::Mount::Gimbal, 0.0),
    ] {
        let spec = skyframe::drone::CameraSpec {
            mount,
            ..Default::default()
        };
        let cam = Camera::mounted(&spec, pose, 0.0, 10.0);
        let lines = truth::lines(&cam, &world);
        let horizon = lines
            .iter()
            .find(|l| l.angle_deg() < 45.0)
            .unwrap_or_else(|| panic!("{mount:?}: no horizon in {lines:?}"));
        assert!(
            (horizon.angle_deg() - want).abs() < 0.05,
            "{mount:?}: {horizon:?}"
        );
        // It spans the frame.
        assert!(horizon.length() > 1200.0, "{horizon:?}");
    }
}

#[test]
fn a_frame_is_drawn_only_when_looked_at_and_shows_the_instant_it_was_taken() {
    let opts = || SimOptions {
        seed: 5,
        ..SimOptions::default()
    };
    let mut now = SimLink::new(portrait(), opts()).unwrap();
    let mut later = SimLink::new(portrait(), opts()).unwrap();
    now.takeoff().unwrap();
    later.takeoff().unwrap();
    for link in [&mut now, &mut later] {
        link.send(Stick {
            pitch: 0.2,
            ..Stick::HOVER
        })
        .unwrap();
        link.advance(3.0).unwrap();
    }
    let seen_now = now.frame().unwrap();
    let seen_later = later.frame().unwrap();
    assert!(!seen_now.image.is_drawn() && !seen_later.image.is_drawn());
    let drawn_now = seen_now.image.get().clone();
    // The second drone flies on before anyone looks at its frame.
    later.advance(2.0).unwrap();
    assert!(later.frame().is_some());
    assert_eq!(*seen_later.image.get().clone(), *drawn_now);
    assert!(
        drawn_now.bgr.iter().any(|&b| b != drawn_now.bgr[0]),
        "a picture"
    );
    // The simulator's truth source sees a frame without its pixels: the person and the
    // horizon.
    let mut truth = (now.truth_source())().unwrap();
    assert_eq!(truth.detector(), skyframe::vision::Detector::Truth);
    now.advance(0.1).unwrap();
    let fresh = now.frame().unwrap();
    let seen = truth.look(&fresh).unwrap();
    assert!(!fresh.image.is_drawn(), "the truth drew no pixel");
    assert_eq!(seen.subjects.len(), 1);
    assert!(!seen.lines.is_empty());
}

#[test]
fn a_push_shoves_the_drone_to_its_right_once_and_it_comes_back_to_hover() {
    let fly = |faults: &str| {
        let opts = SimOptions {
            seed: 4,
            faults: skyframe::sim::faults::FaultPlan(
                faults
                    .split_whitespace()
                    .map(|f| f.parse().unwrap())
                    .collect(),
            ),
            ..SimOptions::default()
        };
        let mut link = SimLink::new(portrait(), opts).unwrap();
        link.takeoff().unwrap();
        let mut track = Vec::new();
        for _ in 0..60 {
            link.send(Stick::HOVER).unwrap();
            link.advance(0.1).unwrap();
            let t = link.telemetry().unwrap();
            track.push((t.position.unwrap(), t.velocity));
        }
        track
    };
    let still = fly("");
    let pushed = fly("push@3");
    // The portrait's drone looks 12 degrees west of north: its right is east-southeast.
    let (right_x, right_y) = ((-12f64).to_radians().cos(), -(-12f64).to_radians().sin());
    let along = |p: [f64; 3], q: [f64; 3]| (p[0] - q[0]) * right_x + (p[1] - q[1]) * right_y;
    let moved = (0..60)
        .map(|i| along(pushed[i].0, still[i].0))
        .fold(f64::MIN, f64::max);
    assert!(moved > 0.2, "pushed {moved} m to the right");
    // Before the push the two flights are the same; after it, the drone brakes.
    assert!(along(pushed[20].0, still[20].0).abs() < 0.1);
    let speed = |v: [f64; 3]| v[0].hypot(v[1]);
    assert!(speed(pushed[59].1) < 0.2, "{:?}", pushed[59].1);
}

#[test]
fn a_walker_stands_still_from_walk_until() {
    let mut scene = portrait();
    scene.subjects[0].walk = [0.5, 0.0];
    scene.subjects[0].walk_until = Some(4.0);
    let s = &scene.subjects[0];
    assert_eq!(s.position_at(2.0), [s.x + 1.0, s.y]);
    assert_eq!(s.position_at(4.0), s.position_at(30.0));
    assert_eq!(s.position_at(30.0), [s.x + 2.0, s.y]);
}

/// The frame and the vehicle camera's 4000x2250 still of each built-in scene's best
/// view, the still taken the station's way (JPEG, decoded, scaled down with area
/// averaging): the cascade (and YuNet, where its model is installed) sees the same
/// subjects in both, and scores them alike. Faces drawn one texel a pixel failed this on
/// the group (0.956 against 0.809: the frame's aliased faces hid a person).
#[test]
fn the_frame_and_the_still_of_the_best_view_score_alike() {
    let rows = skyframe::bench::still::agreement().unwrap();
    assert!(rows.len() >= 6, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(
            r.subjects.0, r.subjects.1,
            "{} / {}: subjects in the frame and the still",
            r.scene, r.detector
        );
        assert!(
            r.diff <= 0.02,
            "{} / {}: frame E {:.3}, still E {:.3}",
            r.scene,
            r.detector,
            r.frame_e,
            r.still_e
        );
    }
}
