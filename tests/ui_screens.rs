//! The ground station's screens on ratatui's TestBackend, as snapshots: the main screen
//! at 80x24 and 160x48 in each phase, the help overlay, the dialogs and the too-small
//! message. Review changes with `cargo insta review` (or INSTA_UPDATE=always).

mod support;

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use ratatui_image::picker::Picker;
use skyframe::config::themes;
use skyframe::flight::{Phase, Snapshot};
use skyframe::ui::app::{App, Dialog};
use skyframe::ui::keymap::KeyMap;
use skyframe::ui::preview::{Painter, PreviewMode, Rendered};
use skyframe::ui::styles::Palette;
use skyframe::ui::view;
use support::screens::snapshot;

fn app_with(snap: Snapshot) -> App {
    let mut app = App::new(
        KeyMap::default(),
        snap.clone(),
        vec![
            PreviewMode::Ascii,
            PreviewMode::Halfblocks,
            PreviewMode::Off,
        ],
    );
    // A little history for the chart.
    for i in 0..40 {
        let mut s = snap.clone();
        s.t = 20.0 + i as f64 * 0.5;
        s.ticks = i;
        s.frame = Some((i, snap.frame.as_ref().unwrap().1.clone()));
        s.score.e = (i as f64 / 40.0).min(0.96);
        // Flown from home, with a turn, to where the snapshot is.
        let k = i as f64 / 39.0;
        s.pose.x = 0.5 * k - 1.2 * (k * std::f64::consts::PI).sin();
        s.pose.y = -3.0 + 0.5 * k;
        app.on_snapshot(s);
    }
    app.on_snapshot(snap);
    app
}

fn painter() -> Painter {
    Painter {
        picker: Picker::halfblocks(),
        sixel_max: None,
        colors: themes::load("dark", false).unwrap().overlay,
    }
}

/// Draws twice: once to learn the preview's area, then with the preview made for it.
fn screen(app: &App, w: u16, h: u16) -> String {
    let palette = Palette::new(themes::load("dark", false).unwrap());
    let mut term = Terminal::new(TestBackend::new(w, h)).unwrap();
    let mut area = None;
    term.draw(|f| area = view::draw(f, app, None, &palette))
        .unwrap();
    let rendered: Option<Rendered> =
        area.and_then(|a| painter().render(&app.preview_request(a.width, a.height)?));
    term.draw(|f| {
        view::draw(f, app, rendered.as_ref(), &palette);
    })
    .unwrap();
    format!("{}", term.backend())
}

const PHASES: [Phase; 7] = [
    Phase::Idle,
    Phase::Scanning,
    Phase::Searching,
    Phase::Converged,
    Phase::Holding,
    Phase::Lost,
    Phase::Manual,
];

#[test]
fn main_screen_in_each_phase_at_80x24_and_160x48() {
    for phase in PHASES {
        let app = app_with(snapshot(phase));
        for (w, h) in [(80, 24), (160, 48)] {
            let text = screen(&app, w, h);
            assert!(text.contains(phase.name()), "{phase:?} {w}x{h}");
            insta::assert_snapshot!(format!("main_{}_{w}x{h}", phase.name()), text);
        }
    }
}

#[test]
fn help_overlay_lists_every_binding_at_both_sizes() {
    let mut app = app_with(snapshot(Phase::Searching));
    app.help = true;
    for (w, h) in [(80, 24), (160, 48)] {
        let text = screen(&app, w, h);
        for b in &app.keys.bindings {
            assert!(text.contains(b.help), "{w}x{h}: {} missing", b.help);
        }
        insta::assert_snapshot!(format!("help_{w}x{h}"), text);
    }
}

#[test]
fn confirmation_dialogs() {
    for (d, name, says) in [
        (Dialog::Emergency, "emergency", "Cut the motors now?"),
        (Dialog::Quit, "quit", "Land it, then quit?"),
    ] {
        let mut app = app_with(snapshot(Phase::Searching));
        app.dialog = Some(d);
        let text = screen(&app, 80, 24);
        assert!(text.contains(says), "{text}");
        insta::assert_snapshot!(format!("dialog_{name}_80x24"), text);
    }
}

#[test]
fn too_small_terminal_says_so_instead_of_a_broken_layout() {
    let app = app_with(snapshot(Phase::Searching));
    let text = screen(&app, 60, 16);
    assert!(text.contains("Terminal too small"));
    assert!(text.contains("60x16"));
    assert!(!text.contains("Telemetry"));
    insta::assert_snapshot!("too_small_60x16", text);
}

#[test]
fn preview_modes_draw_the_overlay_or_say_why_not() {
    let mut app = app_with(snapshot(Phase::Searching));
    let ascii = screen(&app, 160, 48);
    // The ASCII preview draws the face box as O, the grid as +, the target as X.
    assert!(ascii.contains("OOO"), "{ascii}");
    assert!(ascii.contains('X'));
    app.preview = PreviewMode::Off;
    let off = screen(&app, 160, 48);
    assert!(off.contains("preview off (p cycles the modes)"));
    app.preview = PreviewMode::Halfblocks;
    let hb = screen(&app, 160, 48);
    assert!(hb.contains('▀') || hb.contains('▄'), "{hb}");
}

#[test]
fn every_event_kind_stands_apart_from_its_text_and_the_flight_time_left_shows() {
    use skyframe::flight::{Event, EventKind};
    let mut snap = snapshot(Phase::Searching);
    for (kind, detail) in [
        (EventKind::SearchRestarted, "the subjects changed"),
        (EventKind::BatteryCritical, "battery 15 %"),
        (
            EventKind::Setting,
            "style group (was single-thirds), searching again",
        ),
    ] {
        snap.events.push(Event {
            t: 41.0,
            kind,
            detail: detail.into(),
        });
    }
    let app = app_with(snap);
    for (w, h) in [(80, 24), (160, 48)] {
        let text = screen(&app, w, h);
        for want in [
            "search_restarted the subjects changed",
            "battery_critical battery 15 %",
            "setting          style group",
        ] {
            assert!(text.contains(want), "{w}x{h}: no {want:?} in\n{text}");
        }
    }
    let text = screen(&app, 160, 48);
    assert!(text.contains("76 %  ~10 min to 15 %"), "{text}");
    let text = screen(&app, 80, 24);
    assert!(text.contains("bat 76% ~10 min"), "{text}");
}

/// A photo folder with two real photos (tests/fixtures/photos) and their sidecars: an
/// earlier flight's and this one's.
fn photo_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/photos");
    for (stamp, from, e, style, strategy) in [
        (
            "20261217-101500.000",
            "butterfly.jpg",
            0.912,
            "single-thirds",
            "paper",
        ),
        ("20261218-090000.000", "aloeL.jpg", 0.987, "group", "servo"),
    ] {
        let name = format!("skyframe-{stamp}-f000042");
        std::fs::copy(
            format!("{fixtures}/{from}"),
            dir.path().join(format!("{name}.jpg")),
        )
        .unwrap();
        std::fs::write(
            dir.path().join(format!("{name}.json")),
            format!(
                r#"{{"score": {{"E": {e}, "E_RT": 0.95, "E_point": 0.95, "E_line": null,
                    "E_VB": 0.99, "E_RS": 0.93}}, "style": "{style}", "strategy": "{strategy}",
                    "detector": "yunet", "link": "sim:portrait", "flight_time_s": 7.5,
                    "wall_time": "{stamp}"}}"#
            ),
        )
        .unwrap();
    }
    dir
}

#[test]
fn the_photo_review_lists_the_photos_and_shows_the_selected_one() {
    let folder = photo_folder();
    let mut app = app_with(snapshot(Phase::Idle));
    let mut review = skyframe::ui::review::Review::open(folder.path(), "20261218-080000.000");
    review.load();
    // Paths as an operator's, so the snapshot does not carry the temporary folder.
    review.dir = "/home/op/Pictures/skyframe".into();
    for p in &mut review.photos {
        p.photo = review.dir.join(p.photo.file_name().unwrap());
    }
    app.review = Some(review);
    for (w, h) in [(80, 24), (160, 48)] {
        let palette = Palette::new(themes::load("dark", false).unwrap());
        let mut term = Terminal::new(TestBackend::new(w, h)).unwrap();
        let mut area = None;
        term.draw(|f| area = view::draw(f, &app, None, &palette))
            .unwrap();
        let rendered =
            area.and_then(|a| painter().render(&app.preview_request(a.width, a.height)?));
        assert!(rendered.is_some(), "the selected photo is drawn");
        term.draw(|f| {
            view::draw(f, &app, rendered.as_ref(), &palette);
        })
        .unwrap();
        let text = format!("{}", term.backend());
        assert!(text.contains("1 this flight, 2 in all"), "{text}");
        assert!(text.contains("0.987") && text.contains("0.912"), "{text}");
        assert!(!text.contains("drawing…"), "{text}");
        if w >= 160 {
            assert!(text.contains("strategy servo · detector yunet"), "{text}");
            assert!(
                text.contains("skyframe-20261218-090000.000-f000042.jpg"),
                "{text}"
            );
        }
        insta::assert_snapshot!(format!("photo_review_{w}x{h}"), text);
    }
}

#[test]
fn a_mavlink_vehicle_s_mode_fix_and_position_show_in_the_telemetry_panel() {
    use skyframe::drone::{GeoFix, GpsFix, ModeName, VehicleReport};
    let mut snap = snapshot(Phase::Searching);
    let t = snap.telemetry.as_mut().unwrap();
    t.gps = Some(GeoFix {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_m: 489.5,
    });
    t.vehicle = Some(VehicleReport {
        mode: Some(ModeName::new("OFFBOARD")),
        fix: Some(GpsFix::Fix3d),
        satellites: Some(14),
        gimbal: Some(skyframe::drone::GimbalReport {
            pitch_deg: Some(-12.0),
            yaw_deg: Some(0.0),
            pitch_min_deg: -90.0,
            pitch_max_deg: 30.0,
            ours: true,
            controlled: true,
            attitude_age_s: Some(0.1),
        }),
        camera: None,
    });
    snap.link = "mavlink:udpin:0.0.0.0:14550".into();
    let app = app_with(snap);
    let text = screen(&app, 160, 48);
    assert!(
        text.contains("vehicle   OFFBOARD · 3D fix, 14 sats · 47.39774N 8.54559E · gimbal -12° of -90..+30° ours"),
        "{text}"
    );
    insta::assert_snapshot!("telemetry_mavlink_160x48", text);
}

#[test]
fn the_search_panel_shows_the_tilt_asked_and_reported_and_a_gimbal_that_does_not_answer() {
    use skyframe::flight::TiltShown;
    let mut snap = snapshot(Phase::Searching);
    snap.tilt = Some(TiltShown {
        asked_deg: Some(-14.0),
        pitch_deg: Some(-12.5),
        answering: true,
    });
    let text = screen(&app_with(snap.clone()), 160, 48);
    assert!(text.contains("tilt asked -14.0° at -12.5°"), "{text}");
    insta::assert_snapshot!("search_tilt_160x48", text);
    snap.tilt = Some(TiltShown {
        asked_deg: Some(-14.0),
        pitch_deg: None,
        answering: false,
    });
    let text = screen(&app_with(snap.clone()), 80, 24);
    assert!(text.contains("tilt asked -14.0° at -"), "{text}");
    let wide = screen(&app_with(snap), 160, 48);
    assert!(
        wide.contains("gimbal not answering: throttle only"),
        "{wide}"
    );
}

#[test]
fn the_map_shows_the_drone_home_path_fence_subjects_and_best_view_and_goes_first() {
    let app = app_with(snapshot(Phase::Searching));
    let text = screen(&app, 160, 48);
    let map_line = text
        .lines()
        .find(|l| l.contains("map · N↑"))
        .expect("a map panel");
    assert!(
        map_line.contains("m/cell") && map_line.contains("home 0.7 m"),
        "{map_line}"
    );
    // The nearest edge of the fence is the box's east side, 6 m east of home.
    assert!(map_line.contains("fence 5.5 m"), "{map_line}");
    for mark in ["◆", "H", "●", "★"] {
        assert!(text.contains(mark), "{mark} missing:\n{text}");
    }
    // The path is drawn in braille dots.
    assert!(text.chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)));
    insta::assert_snapshot!("map_searching_160x48", text);
    // At the full layout's smallest size the map still fits; below it, it goes first.
    assert!(screen(&app, 120, 40).contains("map · N↑"));
    let compact = screen(&app, 100, 30);
    assert!(
        !compact.contains("map · N↑") && compact.contains("Search"),
        "{compact}"
    );
}

/// The coach's own advice for the fixture's view.
fn advice_for(layout: &skyframe::compose::Layout) -> skyframe::flight::Advice {
    let style = skyframe::compose::Style::builtin("single-thirds").unwrap();
    let view = skyframe::finder::View {
        t: 42.0,
        dt: 1.0 / 30.0,
        layout: Some(layout),
        score: skyframe::compose::score(layout, &style),
        style: &style,
        pose: skyframe::drone::Pose::new(0.5, -2.5, 1.5, 12.0),
        velocity: [0.0; 3],
        camera: skyframe::finder::CameraModel::new(1280.0, 720.0, 70.0),
        top_speed: 2.0,
        max_climb: 1.0,
        max_yaw_rate: 90.0,
        fence: support::screens::fence(),
        gimbal: None,
    };
    skyframe::finder::coach::Coach::new().advise(&view)
}

fn coached(
    advice: Option<skyframe::flight::Advice>,
    layout: Option<skyframe::compose::Layout>,
) -> App {
    let mut snap = snapshot(Phase::Manual);
    if let Some(l) = layout {
        snap.score = skyframe::compose::score(
            &l,
            &skyframe::compose::Style::builtin("single-thirds").unwrap(),
        );
        snap.layout = Some(l);
    }
    snap.coaching = true;
    snap.advice = advice.map(std::sync::Arc::new);
    let mut app = app_with(snap);
    app.preview = PreviewMode::Ascii;
    app
}

#[test]
fn coaching_draws_the_advised_move_on_the_preview_and_the_map() {
    use skyframe::flight::Advice;
    // The fixture's person moved to the middle of the frame and seen from farther, at
    // 0.7 of the size: off the thirds, and worth closing in on.
    let mut centred = support::screens::layout();
    let s = &mut centred.subjects[0];
    let (ax, ay) = (640.0, s.anchor.unwrap().y);
    let shrink = |r: &mut skyframe::compose::Rect| {
        *r = skyframe::compose::Rect::new(
            ax + 0.7 * (r.x - ax),
            ay + 0.7 * (r.y - ay),
            0.7 * r.w,
            0.7 * r.h,
        );
    };
    let dx = ax - s.anchor.unwrap().x;
    s.bbox.x += dx;
    s.face.as_mut().unwrap().x += dx;
    shrink(&mut s.bbox);
    shrink(s.face.as_mut().unwrap());
    s.anchor = Some(skyframe::compose::Point::new(ax, ay));
    let advice = advice_for(&centred);
    let Advice::Move { predicted, mv, .. } = &advice else {
        panic!("the fixture's view is worth a move: {advice:?}");
    };
    assert!(mv[3] > 0.1, "it closes in: {mv:?}");
    let app = coached(Some(advice.clone()), Some(centred));
    for (w, h, words) in [
        (80, 24, format!("→E {predicted:.3}")),
        (160, 48, format!("→ E {predicted:.3}")),
    ] {
        let text = screen(&app, w, h);
        assert!(
            text.contains("coach") && text.contains(&words),
            "{w}x{h}:\n{text}"
        );
        insta::assert_snapshot!(format!("coaching_move_{w}x{h}"), text);
    }
    // On the map, the target of the move; in the ASCII preview, the arrow's marks.
    let text = screen(&app, 160, 48);
    assert!(text.contains("◎"), "{text}");
    let plain = screen(&coached(None, app.snap.layout.clone()), 160, 48);
    let marks = |t: &str| t.matches('X').count();
    assert!(
        marks(&text) > marks(&plain) + 3,
        "the arrow is drawn on the frame"
    );
}

#[test]
fn coaching_says_hold_here_at_the_best_view_and_when_there_is_no_subject() {
    use skyframe::flight::Advice;
    let hold = screen(&coached(Some(Advice::Hold { now: 0.987 }), None), 160, 48);
    assert!(hold.contains("● hold here · E 0.987"), "{hold}");
    insta::assert_snapshot!("coaching_hold_160x48", hold);
    let none = screen(&coached(Some(Advice::NoSubject), None), 80, 24);
    assert!(none.contains("coach: no subject in view"), "{none}");
    insta::assert_snapshot!("coaching_no_subject_80x24", none);
    // Coaching on, but not flying by hand (auto): says so.
    let mut snap = snapshot(Phase::Searching);
    snap.coaching = true;
    let auto = screen(&app_with(snap), 160, 48);
    assert!(auto.contains("coach: fly by hand to be coached"), "{auto}");
}
