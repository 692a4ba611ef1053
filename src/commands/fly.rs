//! `skyframe fly`: the ground station on the simulator, or (`--headless --auto`) a whole
//! view-finding mission with no terminal.

use super::score::choose_vision;
use super::{Context, Failure, FailureKind};
use crate::cli::FlyArgs;
use crate::config::profiles::{self, Profile};
use crate::config::styles;
use crate::drone::LinkKind;
use crate::drone::Pose;
use crate::flight::headless::{self, FlightLabel, HeadlessOptions};
use crate::flight::sink::FlightSink;
use crate::flight::sink::SinkContext;
use crate::flight::FlightCore;
use crate::record::format::Header;
use crate::record::photo_queue::PhotoQueue;
use crate::record::photos::{self, PhotoStore};
use crate::record::sinks::{RecordPlan, RecordingSink};
use crate::record::writer;
use crate::setup::{core_with, sim_core, CoreParts, SimFlight, Tuning};
use crate::sim::faults::FaultPlan;
use crate::sim::scene::Scene;
use crate::vision::Detector;
use std::io::Write;

/// Parses `X,Y,Z,YAW_DEG`.
pub(crate) fn parse_start(text: &str) -> Result<Pose, Failure> {
    let v: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            Failure::input(format!(
                "--start {text:?}: give four numbers X,Y,Z,YAW_DEG, such as 0.5,-3,1.5,10"
            ))
        })?;
    match v.as_slice() {
        [x, y, z, yaw] if v.iter().all(|n| n.is_finite()) => Ok(Pose {
            x: *x,
            y: *y,
            z: *z,
            yaw_deg: *yaw,
        }),
        _ => Err(Failure::input(format!(
            "--start {text:?}: give four finite numbers X,Y,Z,YAW_DEG"
        ))),
    }
}

/// The scene `fly` flies on the simulator when `--scene` names none.
const DEFAULT_SCENE: &str = "portrait";

/// A flight as the command line and the profile describe it, whatever the link.
struct Setup {
    parts: CoreParts,
    /// What `--detector auto` chose and why, for the event log.
    detector_note: Option<String>,
    store: PhotoStore,
    profile: Profile,
}

fn setup(args: &FlyArgs, realtime: bool) -> Result<Setup, Failure> {
    // Without --profile, the drone --link names flies with its own shipped profile.
    let name = args.profile.clone().unwrap_or_else(|| {
        let kind = args.link.unwrap_or(crate::drone::LinkKind::Sim);
        profiles::shipped_for(kind).to_string()
    });
    let profile = profiles::load(&name)?;
    let style = styles::load(args.style.as_deref().unwrap_or(&profile.style))?;
    let dir = args.photos.clone().unwrap_or_else(photos::default_dir);
    let store = PhotoStore::open(&dir).map_err(|e| Failure::of(FailureKind::Input, e))?;
    let chosen = choose_vision(&args.vision, Some(&profile.vision))?;
    let store = store.scoring_stills_with(chosen.pipeline.clone());
    let parts = CoreParts {
        style,
        strategy: args.strategy.unwrap_or(profile.strategy),
        detector: chosen.detector,
        vision: chosen.pipeline,
        tuning: Tuning::of(&profile),
        realtime,
        faults: FaultPlan(args.inject.clone()).split().1,
    };
    Ok(Setup {
        parts,
        detector_note: chosen.note,
        store,
        profile,
    })
}

/// The simulated flight: the one place `fly` loads a scene.
fn sim_flight(args: &FlyArgs, s: &Setup) -> Result<SimFlight, Failure> {
    if let Some(f) = args.inject.iter().find(|f| f.kind.mavlink_only()) {
        return Err(Failure::input(format!(
            "--inject {f}: the simulator has no flight modes for a pilot to switch; give it to `skyframe emulate --protocol mavlink-px4 --inject {f}` and fly --link mavlink"
        )));
    }
    let scene = Scene::load(args.scene.as_deref().unwrap_or(DEFAULT_SCENE))?;
    let start = args.start.as_deref().map(parse_start).transpose()?;
    if let Some(p) = start {
        if !scene.volume.contains([p.x, p.y, p.z]) {
            return Err(Failure::input(format!(
                "--start {},{},{} is outside the scene's flight volume {:?} to {:?}",
                p.x, p.y, p.z, scene.volume.min, scene.volume.max
            )));
        }
    }
    let p = &s.parts;
    Ok(SimFlight {
        scene,
        style: p.style.clone(),
        strategy: p.strategy,
        detector: p.detector,
        seed: args.seed,
        start,
        vision: p.vision.clone(),
        realtime: p.realtime,
        tuning: p.tuning.clone(),
        faults: FaultPlan(args.inject.clone()),
    })
}

/// The link a flight uses: the command line's, else the profile's.
fn link_kind(args: &FlyArgs, profile: &Profile) -> LinkKind {
    args.link.unwrap_or(profile.link.protocol)
}

/// A flight ready to drive: its core, the photo store, the profile and its label.
struct Built {
    core: FlightCore,
    store: PhotoStore,
    /// The simulator on its own clock: the disk is waited for, so a seed repeats.
    repeatable: bool,
    profile: Profile,
    label: FlightLabel,
}

/// The flight core for `s`: on the simulator, or on the network link the command line
/// or the profile names (connecting to it).
fn build_core(args: &FlyArgs, s: Setup) -> Result<Built, Failure> {
    let note = s.detector_note.clone();
    let mut built = connect_core(args, s)?;
    if let Some(note) = note {
        built.core.note_detector(&note);
    }
    Ok(built)
}

/// The flight core for `s`, before anything is logged.
fn connect_core(args: &FlyArgs, s: Setup) -> Result<Built, Failure> {
    let kind = link_kind(args, &s.profile);
    if kind == LinkKind::Sim {
        if args.addr.is_some() {
            return Err(Failure::input(
                "--addr is for a drone's link (--link ardrone); the simulator has none",
            ));
        }
        let flight = sim_flight(args, &s)?;
        let label = flight.label();
        let core = sim_core(&flight)?;
        return Ok(Built {
            core,
            store: s.store,
            repeatable: !flight.realtime,
            profile: s.profile,
            label,
        });
    }
    for (given, flag) in [
        (args.scene.is_some(), "--scene"),
        (args.start.is_some(), "--start"),
    ] {
        if given {
            return Err(Failure::input(format!(
                "{flag} is for the simulator; a drone on --link {} flies from where it is",
                kind.name()
            )));
        }
    }
    if s.parts.detector == Detector::Truth {
        return Err(Failure::input(
            "--detector truth needs the simulator's geometry; a drone's link has only video",
        ));
    }
    if let Some(f) = args.inject.iter().find(|f| f.kind.on_drone()) {
        return Err(Failure::input(format!(
            "--inject {f} happens on the drone's side: give it to `skyframe emulate --inject`, or fly the simulator"
        )));
    }
    let addr = args
        .addr
        .clone()
        .or_else(|| s.profile.link.address.clone())
        .unwrap_or_else(|| crate::link::default_addr(kind).to_string());
    let link = crate::link::connect(
        kind,
        &addr,
        s.profile.rates,
        s.profile.link.signing_key.clone(),
    )
    .with_runtime(|| {
        format!(
            "--link {} --addr {addr}: cannot connect to the drone; check the address, \
             and that the drone (or `skyframe emulate`) is there",
            kind.name()
        )
    })?;
    let label = FlightLabel {
        scene: link.describe(),
        detector: s.parts.detector.name().into(),
        seed: args.seed,
    };
    let mut parts = s.parts;
    parts.realtime = true;
    let core = core_with(&parts, link, s.profile.camera, s.profile.rates, None, None)?;
    Ok(Built {
        core,
        store: s.store,
        repeatable: false,
        profile: s.profile,
        label,
    })
}

/// Runs `fly`: the ground station, or with `--headless` the mission (exit code 0 when a
/// photo was captured, 3 when not).
pub fn run(args: &FlyArgs) -> Result<(String, i32), Failure> {
    if args.headless {
        headless_run(args)
    } else {
        let s = setup(args, true)?;
        let b = build_core(args, s)?;
        let plan = record_plan(args, &b.core, &b.label, b.repeatable)?;
        super::station::run(args, b.core, b.store, &b.profile, plan)
    }
}

/// Where recordings go, and what they start with.
fn record_plan(
    args: &FlyArgs,
    core: &FlightCore,
    label: &FlightLabel,
    repeatable: bool,
) -> Result<RecordPlan, Failure> {
    if !(args.record_every.is_finite() && (0.0..=60.0).contains(&args.record_every)) {
        return Err(Failure::input(format!(
            "--record-every {} is out of range; use 0 (every frame) to 60 seconds",
            args.record_every
        )));
    }
    if let Some(name) = &args.record {
        if name.contains(['/', '\\']) || name.starts_with('.') {
            return Err(Failure::input(format!(
                "--record {name:?}: give a plain name; --record-dir says where recordings go"
            )));
        }
    }
    let now = core.subscribe().borrow().clone();
    let header = Header {
        format: String::new(),
        version: 0,
        started: String::new(),
        link: label.scene.clone(),
        style: now.style.clone(),
        strategy: now.strategy.name().into(),
        frame_every_s: args.record_every,
    };
    Ok(RecordPlan {
        dir: args.record_dir.clone().unwrap_or_else(writer::default_dir),
        header,
        start: args.record.clone(),
        repeatable,
    })
}

fn headless_run(args: &FlyArgs) -> Result<(String, i32), Failure> {
    if !(args.max_time.is_finite() && args.max_time > 0.0 && args.max_time <= 3600.0) {
        return Err(Failure::input(format!(
            "--max-time {} is out of range; use 1 to 3600 seconds",
            args.max_time
        )));
    }
    let Built {
        mut core,
        store,
        repeatable,
        label,
        ..
    } = build_core(args, setup(args, false)?)?;
    let mut photos =
        PhotoQueue::start(store, repeatable).map_err(crate::setup::SetupError::PhotoWriter)?;
    let opts = HeadlessOptions {
        max_time: args.max_time,
        trace: args.trace.clone(),
        captures: 1,
        look_while_landing: true,
    };
    let mut recording = match &args.record {
        Some(_) => {
            let plan = record_plan(args, &core, &label, repeatable)?;
            let sink = RecordingSink::new(Some(plan), &mut SinkContext::of(&mut core));
            if let Some(why) = sink.failed_to_start() {
                return Err(Failure::input(why.to_string()));
            }
            Some(sink)
        }
        None => None,
    };
    let r = headless::run_recorded(
        &mut core,
        Some(&mut photos),
        &opts,
        label,
        recording.as_mut().map(|r| r as &mut dyn FlightSink),
    )?;
    let recorded = recording.and_then(|rec| {
        if let Some(why) = &rec.ended().stopped {
            let _ = writeln!(std::io::stderr(), "skyframe: warning: {why}");
        }
        rec.ended().dir.clone()
    });
    // cli.md: 0 captured and landed, 3 landed without a photo, 4 the landing was never
    // confirmed (whatever else happened).
    let code = match (r.landed, r.captured) {
        (false, _) => 4,
        (true, true) => 0,
        (true, false) => 3,
    };
    if !r.landed {
        let give_up = core.failsafe().landing_give_up_s;
        let _ = writeln!(
            std::io::stderr(),
            "skyframe: the landing was never confirmed within failsafe.landing_give_up_s ({give_up:.0} s): the drone may still be in the air"
        );
    }
    let mut r = r;
    r.recording = recorded.map(|d| d.display().to_string());
    let text = if args.json {
        super::to_json(&r)?
    } else {
        let e = |s: &Option<crate::compose::ScoreReport>| {
            s.as_ref()
                .map_or("-".to_string(), |s| format!("{:.4}", s.score.e))
        };
        format!(
            "{} / {} / {} / {}: {}{}, final E {}, best E {}, {} ticks, {:.2} m flown{}",
            r.scene,
            r.style,
            r.strategy,
            r.detector,
            r.phase,
            r.time_to_capture_s
                .map_or(String::new(), |t| format!(" after {t:.1} s")),
            e(&r.final_score),
            e(&r.best),
            r.ticks,
            r.path_m,
            r.photo
                .as_ref()
                .map_or(String::from(", no photo"), |p| format!("\nphoto: {p}"))
        ) + &r
            .recording
            .as_ref()
            .map_or(String::new(), |d| format!("\nrecording: {d}"))
    };
    Ok((text, code))
}
