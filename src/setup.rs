//! Putting a flight core together: from a profile's settings and a link, and on the
//! built-in simulator from a scene (the only place a scene is loaded for a flight).
//!
//! Part of the edge: `commands` and `bench` both put cores together here, and this
//! imports neither of them.

use crate::compose::Style;
use crate::config::settings::{
    FailsafeSettings, FenceLimits, Limits, SaveFailure, SearchParams, StrategyKind,
};
use crate::drone::Pose;
use crate::finder::CameraModel;
use crate::flight::capture::PhotoSink;
use crate::flight::headless::{self, FlightLabel, FlightReport, HeadlessOptions};
use crate::flight::headless_error;
use crate::flight::{CoreConfig, FlightCore};
use crate::record::photo_queue::PhotoQueue;
use crate::record::photos::PhotoStore;
use crate::sim::faults::FaultPlan;
use crate::sim::link::{SimLink, SimOptions};
use crate::sim::scene::Scene;
use crate::vision::worker::{VisionWorker, WorkerSpec};
use crate::vision::{Detector, FaceDetectorKind, MakeSource, PipelineConfig};
use std::time::Duration;

/// Why a flight core could not be put together, or a headless flight flown.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The simulator could not start on the scene.
    #[error("the simulator cannot start on scene `{scene}`")]
    Sim {
        /// The scene's name.
        scene: String,
        /// What the simulator said.
        #[source]
        source: crate::link::LinkError,
    },
    /// `--detector truth` on a link with no simulator behind it.
    #[error("--detector truth needs the simulator's geometry; a drone's link has only video")]
    TruthNeedsSim,
    /// The vision worker did not start (its cascade, its model, its thread).
    #[error(transparent)]
    Vision(#[from] crate::vision::VisionError),
    /// The thread that writes photos did not start.
    #[error(
        "the photo writer's thread did not start; the system is out of threads or memory: \
         close other programs and start again"
    )]
    PhotoWriter(#[source] std::io::Error),
    /// The headless flight stopped before its mission ended.
    #[error(transparent)]
    Headless(#[from] headless_error::HeadlessError),
}

/// On the wall clock a tick waits this long for vision, then goes on (the answer is
/// taken on a later tick): the command stream never waits on OpenCV.
const REALTIME_VISION_WAIT: Duration = Duration::from_millis(25);
/// Repeatable runs wait for each frame's answer (a healthy pipeline takes milliseconds),
/// so a seed gives the same flight every time; a worker later than this is stalled.
const REPEATABLE_VISION_WAIT: Duration = Duration::from_secs(2);

/// Everything a simulated flight is made of.
#[derive(Debug, Clone)]
pub struct SimFlight {
    /// The scene.
    pub scene: Scene,
    /// The style.
    pub style: Style,
    /// The strategy.
    pub strategy: StrategyKind,
    /// The detector.
    pub detector: Detector,
    /// The seed.
    pub seed: u64,
    /// Take-off point and hover height, if not the scene's.
    pub start: Option<Pose>,
    /// Vision settings (the cascade path, the detection scale).
    pub vision: PipelineConfig,
    /// Keep pace with the wall clock.
    pub realtime: bool,
    /// The profile's settings for the core.
    pub tuning: Tuning,
    /// Injected faults: the simulator's (link silence, battery drain) and vision's.
    pub faults: FaultPlan,
}

/// What a profile sets in the flight core.
#[derive(Debug, Clone)]
pub struct Tuning {
    /// The search's settings.
    pub search: SearchParams,
    /// Stick limits.
    pub limits: Limits,
    /// How long one manual press holds, s.
    pub manual_hold_s: f64,
    /// Failsafe thresholds.
    pub failsafe: FailsafeSettings,
    /// Geofence limits.
    pub fence: FenceLimits,
    /// What happens when a photo cannot be saved.
    pub on_save_failure: SaveFailure,
    /// The camera's pitch gimbal (the simulator flies one when it says so).
    pub gimbal: crate::config::settings::GimbalSettings,
    /// The profile's name.
    pub profile: String,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            search: SearchParams::default(),
            limits: Limits::default(),
            manual_hold_s: 0.3,
            failsafe: FailsafeSettings::default(),
            fence: FenceLimits::default(),
            on_save_failure: SaveFailure::default(),
            gimbal: Default::default(),
            profile: crate::config::profiles::DEFAULT.to_string(),
        }
    }
}

impl Tuning {
    /// The settings of a profile.
    pub fn of(p: &crate::config::profiles::Profile) -> Tuning {
        Tuning {
            search: p.search,
            limits: p.limits,
            manual_hold_s: p.keys.press_hold_s,
            failsafe: p.failsafe,
            fence: p.fence,
            on_save_failure: p.on_save_failure,
            gimbal: p.gimbal,
            profile: p.name.clone(),
        }
    }
}

/// The simulator options of a flight.
pub fn sim_options(f: &SimFlight) -> SimOptions {
    SimOptions {
        seed: f.seed,
        realtime: f.realtime,
        start: f.start,
        faults: f.faults.split().0,
        gimbal_rate_deg_s: f.tuning.gimbal.sim_rate(),
        ..SimOptions::default()
    }
}

/// A flight core on a fresh simulator.
pub fn sim_core(f: &SimFlight) -> Result<FlightCore, SetupError> {
    let link = SimLink::new(f.scene.clone(), sim_options(f)).map_err(|source| SetupError::Sim {
        scene: f.scene.name.clone(),
        source,
    })?;
    let truth = link.truth_source();
    core_on(f, Box::new(link), truth)
}

/// A flight core for `f` on a given link (the simulator, or one wrapped around it), with
/// the simulator's truth source (`SimLink::truth_source`) for the truth detector.
pub fn core_on(
    f: &SimFlight,
    link: Box<dyn crate::link::Link>,
    truth: MakeSource,
) -> Result<FlightCore, SetupError> {
    let airframe = sim_options(f).airframe;
    let cam = f.scene.camera;
    let rates = crate::config::profiles::Rates {
        speed_m_s: airframe.top_speed(),
        climb_m_s: airframe.max_climb,
        yaw_rate_deg_s: airframe.max_yaw_rate_deg,
    };
    core_with(
        &f.parts(),
        link,
        cam,
        rates,
        Some((f.scene.volume.min, f.scene.volume.max)),
        Some(truth),
    )
}

/// What every flight core is made of, whatever the link.
#[derive(Debug, Clone)]
pub struct CoreParts {
    /// The style.
    pub style: Style,
    /// The strategy.
    pub strategy: StrategyKind,
    /// The detector.
    pub detector: Detector,
    /// Vision settings.
    pub vision: PipelineConfig,
    /// The profile's settings for the core.
    pub tuning: Tuning,
    /// Real time (full face passes on a worker thread) or repeatable (in line).
    pub realtime: bool,
    /// Injected vision faults.
    pub faults: FaultPlan,
}

impl SimFlight {
    /// A repeatable flight of `strategy` on `scene` in `style` with `detector`: seed 1,
    /// the scene's own start, default vision, the simulator's clock, the default
    /// profile and no faults (set the rest with struct update syntax).
    pub fn new(scene: Scene, style: Style, strategy: StrategyKind, detector: Detector) -> Self {
        SimFlight {
            scene,
            style,
            strategy,
            detector,
            seed: 1,
            start: None,
            vision: PipelineConfig::default(),
            realtime: false,
            tuning: Tuning::default(),
            faults: FaultPlan::default(),
        }
    }

    /// The parts of its core.
    pub fn parts(&self) -> CoreParts {
        CoreParts {
            style: self.style.clone(),
            strategy: self.strategy,
            detector: self.detector,
            vision: self.vision.clone(),
            tuning: self.tuning.clone(),
            realtime: self.realtime,
            faults: self.faults.split().1,
        }
    }
}

/// A flight core for `f` on `link`, with the camera and full-stick rates given (a real
/// link's come from its profile), the flight volume, if known, and the simulator's truth
/// source on the simulator.
pub fn core_with(
    f: &CoreParts,
    link: Box<dyn crate::link::Link>,
    cam: crate::drone::CameraSpec,
    rates: crate::config::profiles::Rates,
    volume: Option<([f64; 3], [f64; 3])>,
    truth: Option<MakeSource>,
) -> Result<FlightCore, SetupError> {
    let mut vcfg = f.vision.clone();
    // Repeatable runs: full face passes in line, never on a racing worker thread.
    vcfg.background = f.realtime;
    vcfg.circles = f.style.circles.then(Default::default);
    if vcfg.model.is_none() {
        vcfg.model = Some(crate::config::paths::installed_model());
    }
    vcfg.detector = match f.detector {
        Detector::Yunet => FaceDetectorKind::Yunet,
        Detector::Haar | Detector::Truth => FaceDetectorKind::Haar,
    };
    let source = match (f.detector, truth) {
        (Detector::Truth, Some(truth)) => truth,
        (Detector::Truth, None) => return Err(SetupError::TruthNeedsSim),
        _ => vcfg.clone().maker(),
    };
    let vision = VisionWorker::start(WorkerSpec {
        source,
        detector: f.detector,
        circles: vcfg.circles.is_some(),
        faults: f.faults.vision_hook(),
        wait: if f.realtime {
            REALTIME_VISION_WAIT
        } else {
            REPEATABLE_VISION_WAIT
        },
    })?;
    let cfg = CoreConfig {
        style: f.style.clone(),
        strategy: f.strategy,
        search: f.tuning.search,
        limits: f.tuning.limits,
        camera: CameraModel::new(cam.width as f64, cam.height as f64, cam.hfov_deg),
        mount: cam.mount,
        volume,
        fence: f.tuning.fence,
        failsafe: f.tuning.failsafe,
        detector: f.detector,
        top_speed: rates.speed_m_s,
        max_climb: rates.climb_m_s,
        max_yaw_rate: rates.yaw_rate_deg_s,
        manual_hold_s: f.tuning.manual_hold_s,
        on_save_failure: f.tuning.on_save_failure,
        profile: f.tuning.profile.clone(),
    };
    Ok(FlightCore::new(link, vision, cfg))
}

impl SimFlight {
    /// What the headless report calls this flight.
    pub fn label(&self) -> FlightLabel {
        FlightLabel {
            scene: self.scene.name.clone(),
            detector: self.detector.name().into(),
            seed: self.seed,
        }
    }
}

/// Flies `f` headless on a fresh simulator: take off, view finding, capture, land.
pub fn fly(
    f: &SimFlight,
    photos: Option<PhotoStore>,
    opts: &HeadlessOptions,
) -> Result<FlightReport, SetupError> {
    let mut core = sim_core(f)?;
    let mut photos = photos
        .map(|store| PhotoQueue::start(store, !f.realtime))
        .transpose()
        .map_err(SetupError::PhotoWriter)?;
    let photos = photos.as_mut().map(|p| p as &mut dyn PhotoSink);
    Ok(headless::run(&mut core, photos, opts, f.label())?)
}
