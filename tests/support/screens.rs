//! Snapshots of the flight core made by hand, one per phase, for the screen tests.

use skyframe::compose::{score, Layout, Point, Rect, Segment, Style, Subject};
use skyframe::config::settings::StrategyKind;
use skyframe::drone::{FlightState, Image, LinkHealth, Stick, Telemetry};
use skyframe::finder::StrategyDisplay;
use skyframe::flight::{Event, EventKind, Mode, Phase, Snapshot};
use std::sync::Arc;

/// A portrait layout: one person right of centre, a horizon line.
pub fn layout() -> Layout {
    Layout {
        width: 1280.0,
        height: 720.0,
        subjects: vec![Subject {
            bbox: Rect {
                x: 760.0,
                y: 150.0,
                w: 180.0,
                h: 520.0,
            },
            face: Some(Rect {
                x: 815.0,
                y: 190.0,
                w: 70.0,
                h: 70.0,
            }),
            anchor: Some(Point::new(850.0, 225.0)),
            weight: 1.0,
        }],
        lines: vec![Segment {
            x1: 0.0,
            y1: 470.0,
            x2: 1280.0,
            y2: 476.0,
        }],
    }
}

/// A frame: a sky above a ground, and a darker figure where the layout puts the person.
pub fn image() -> Arc<Image> {
    let mut img = Image::new(1280, 720);
    for y in 0..720usize {
        for x in 0..1280usize {
            let i = (y * 1280 + x) * 3;
            let px = if (760..940).contains(&x) && (150..670).contains(&y) {
                [40, 40, 60]
            } else if y < 473 {
                [230, 200, 150]
            } else {
                [60, 120, 90]
            };
            img.bgr[i..i + 3].copy_from_slice(&px);
        }
    }
    Arc::new(img)
}

fn telemetry(state: FlightState, altitude: f64) -> Telemetry {
    Telemetry {
        t: 42.0,
        state,
        altitude,
        roll_deg: -1.2,
        pitch_deg: 2.5,
        yaw_deg: 12.0,
        velocity: [0.1, 0.4, 0.0],
        battery: 76.0,
        position: Some([0.5, -2.5, altitude]),
        gps: None,
        vehicle: None,
        health: LinkHealth {
            rtt_ms: Some(18.0),
            loss: 0.004,
            fps: 30.0,
            since_telemetry_s: 0.03,
            since_frame_s: Some(0.02),
            foreign: 0,
        },
    }
}

fn ev(t: f64, kind: EventKind, detail: &str) -> Event {
    Event {
        t,
        kind,
        detail: detail.into(),
    }
}

/// The snapshot of a flight in `phase` (with the mode that phase comes with).
pub fn snapshot(phase: Phase) -> Snapshot {
    let style = Style::builtin("single-thirds").unwrap();
    let layout = layout();
    let sc = score(&layout, &style);
    let mode = match phase {
        Phase::Idle => Mode::Armed,
        Phase::Manual => Mode::Manual,
        _ => Mode::Auto,
    };
    let mut events = vec![
        ev(30.1, EventKind::Armed, "motors armed"),
        ev(30.4, EventKind::Takeoff, "taking off"),
        ev(32.0, EventKind::SubjectFound, "1 subject(s) in view"),
    ];
    let mut display = StrategyDisplay {
        operation: "servoing".into(),
        iteration: 12,
        best: Some((0.91, skyframe::drone::Pose::new(-0.6, -1.4, 1.5, 10.0))),
        plan: Some(([0.1, -0.3, 4.0, 0.5], 0.96)),
        ..StrategyDisplay::default()
    };
    let mut stick = Stick {
        throttle: 0.1,
        roll: -0.3,
        yaw: 0.2,
        pitch: 0.5,
    };
    let mut with_layout = true;
    match phase {
        Phase::Idle => {
            events.clear();
            events.push(ev(0.5, EventKind::Armed, "motors armed"));
            with_layout = false;
            stick = Stick::HOVER;
            display = StrategyDisplay::default();
        }
        Phase::Scanning => {
            with_layout = false;
            stick = Stick {
                yaw: 0.25,
                ..Stick::HOVER
            };
            display.operation = "scanning".into();
        }
        Phase::Converged => {
            events.push(ev(39.8, EventKind::Converged, "E 0.962"));
            stick = Stick::HOVER;
        }
        Phase::Holding => {
            events.push(ev(39.8, EventKind::Converged, "E 0.962"));
            events.push(ev(
                40.1,
                EventKind::Captured,
                "photo 1 in /home/op/Pictures/skyframe/: /home/op/Pictures/skyframe/skyframe-20261213-101500.000-f001203.jpg (converged, E 0.962)",
            ));
            stick = Stick::HOVER;
        }
        Phase::Lost => {
            events.push(ev(
                41.0,
                EventKind::SubjectLost,
                "the subject left the view",
            ));
            with_layout = false;
            display.operation = "returning to the best view".into();
        }
        Phase::Manual => {
            events.push(ev(41.5, EventKind::Manual, "abort: hovering"));
            stick = Stick::HOVER;
        }
        Phase::Searching => {}
    }
    let airborne = mode.airborne();
    Snapshot {
        t: 42.0,
        ticks: 1260,
        link: "sim:portrait".into(),
        profile: "sim".into(),
        mode,
        phase,
        telemetry: Some(telemetry(
            if airborne {
                FlightState::Flying
            } else {
                FlightState::Landed
            },
            if airborne { 1.5 } else { 0.0 },
        )),
        layout: with_layout.then_some(layout),
        score: if with_layout { sc } else { Default::default() },
        style: "single-thirds".into(),
        strategy: StrategyKind::Servo,
        display,
        stick,
        last_photo: None,
        photos: usize::from(phase == Phase::Holding),
        events_total: events.len(),
        recording: None,
        events,
        frame: Some((1203, image().into())),
        pose: skyframe::drone::Pose::new(0.5, -2.5, 1.5, 12.0),
        home: airborne.then_some([0.0, -3.0, 0.0]),
        tau: 0.95,
        flight_time_s: if airborne { 11.6 } else { 0.0 },
        operator_lost_landing_in: None,
        battery_thresholds: [30.0, 15.0],
        battery_left_s: airborne.then_some(610.0),
        auto_queued: false,
        target: skyframe::compose::Target::Thirds,
        fence: Some(fence()),
        placed: if with_layout {
            Arc::from([[1.4, 3.1]])
        } else {
            Arc::from([])
        },
        best: airborne.then(|| skyframe::flight::viewfinder::BestView {
            score: sc,
            layout: self::layout(),
            pose: skyframe::drone::Pose::new(-0.6, -1.4, 1.5, 10.0),
            tilt_deg: None,
        }),
        ..Snapshot::default()
    }
}

/// The flight volume of the fixture's flights: a box around the scene, 30 m from home.
pub fn fence() -> skyframe::drone::Fence {
    skyframe::drone::Fence::new(Some(([-6.0, -8.0, 0.3], [6.0, 5.0, 3.0])), 3.0, 30.0)
        .homed([0.0, -3.0])
}
