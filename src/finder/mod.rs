//! View-finding strategies behind one trait: `paper` (Xiong et al. 2017 as described:
//! Algorithm 1 with the text's step rules), `paper-alg1` (Algorithm 1 alone, as printed),
//! `paper-tuned` (skyframe's first reading of it), `simplex` (Nelder-Mead over pose
//! offsets, flown one axis at a time) and `servo` (ours, the default). A strategy maps the newest observation, score and telemetry to
//! a Stick (and, the servo, with a gimbal, a tilt); the flight core clamps and sends it. `nelder_mead` is a generic optimiser.
//!
//! Imports: drone, compose, config, vision.
//! Never flight or link: it proposes sticks and targets, the core decides.

pub mod coach;
pub mod fly_to;
pub mod nelder_mead;
pub mod paper;
pub mod paper_alg1;
pub mod paper_tuned;
pub mod predict;
pub mod servo;
pub mod simplex;

use crate::compose::{Layout, Score, Style};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::{Pose, Stick};
use serde::Serialize;

/// The camera's geometry, as strategies need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    /// Image width, px.
    pub width: f64,
    /// Image height, px.
    pub height: f64,
    /// Focal length, px.
    pub focal: f64,
}

impl CameraModel {
    /// From an image size and horizontal field of view.
    pub fn new(width: f64, height: f64, hfov_deg: f64) -> CameraModel {
        CameraModel {
            width,
            height,
            focal: (width / 2.0) / (hfov_deg.to_radians() / 2.0).tan(),
        }
    }
}

/// Everything a strategy sees on one control tick.
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// Flight seconds.
    pub t: f64,
    /// Seconds since the last tick.
    pub dt: f64,
    /// The newest observation's geometry, or `None` when no new frame arrived.
    pub layout: Option<&'a Layout>,
    /// Its score.
    pub score: Score,
    /// The active style.
    pub style: &'a Style,
    /// The pose as the flight core estimates it.
    pub pose: Pose,
    /// Velocity (east, north, up), m/s.
    pub velocity: [f64; 3],
    /// The camera.
    pub camera: CameraModel,
    /// Largest horizontal speed at full stick, m/s.
    pub top_speed: f64,
    /// Largest climb rate at full throttle, m/s.
    pub max_climb: f64,
    /// Largest yaw rate at full stick, degrees/s.
    pub max_yaw_rate: f64,
    /// Where the drone may fly: no strategy proposes a pose outside it.
    pub fence: crate::drone::Fence,
    /// The camera's pitch gimbal, where the station may point one and it answers (`None`:
    /// a body-mounted or fixed camera, or a gimbal that stopped answering: throttle only).
    pub gimbal: Option<GimbalView>,
}

/// A pitch gimbal as a strategy sees it: where it points and how far it goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GimbalView {
    /// Pitch now, degrees, positive up (as reported by the gimbal).
    pub pitch_deg: f64,
    /// Its lowest and highest pitch, degrees.
    pub range_deg: (f64, f64),
    /// The pitch last asked of it, degrees (`None` before the first).
    pub commanded_deg: Option<f64>,
}

impl GimbalView {
    /// `pitch_deg` within the range.
    pub fn clamp(&self, pitch_deg: f64) -> f64 {
        pitch_deg.clamp(self.range_deg.0, self.range_deg.1)
    }
}

/// A view for the strategies' unit tests: `layout` (`None`: no new frame this tick)
/// scored `score`, in `style`, at rest at `pose` at the flight's start, one tick of
/// 1/30 s, a 1280x720 camera of 80 degrees, no gimbal and a wide fence.
#[cfg(test)]
pub(crate) fn test_view<'a>(
    layout: Option<&'a Layout>,
    score: Score,
    style: &'a Style,
    pose: Pose,
) -> View<'a> {
    View {
        t: 0.0,
        dt: 1.0 / 30.0,
        layout,
        score,
        style,
        pose,
        velocity: [0.0; 3],
        camera: CameraModel::new(1280.0, 720.0, 80.0),
        top_speed: 2.0,
        max_climb: 0.7,
        max_yaw_rate: 90.0,
        fence: crate::drone::Fence::new(None, 10.0, 30.0),
        gimbal: None,
    }
}

impl View<'_> {
    /// A pose moved inside the geofence, with a margin (heading unchanged).
    pub fn inside(&self, p: Pose) -> Pose {
        self.fence.inside(p)
    }

    /// A body-frame move (dz, dlateral, dyaw, dforward) shortened so that it ends inside
    /// the geofence.
    pub fn move_inside(&self, mv: [f64; 4]) -> [f64; 4] {
        let target = self.pose.moved(mv[0], mv[1], mv[2], mv[3]);
        let inside = self.inside(target);
        if inside == target {
            return mv;
        }
        let e = fly_to::errors(inside, self.pose);
        [e[0], e[1], mv[2], e[3]]
    }
}

/// A strategy's answer for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// What to fly.
    pub stick: Stick,
    /// The search is done: capture here.
    pub converged: bool,
    /// Where to point the gimbal, degrees, positive up (`None`: leave it where it is).
    /// Only a strategy that was given a gimbal in its `View` sets it.
    pub gimbal_pitch_deg: Option<f64>,
}

impl Decision {
    /// Hover, still searching.
    pub const HOVER: Decision = Decision {
        stick: Stick::HOVER,
        converged: false,
        gimbal_pitch_deg: None,
    };
    /// Hover here: converged.
    pub const DONE: Decision = Decision {
        stick: Stick::HOVER,
        converged: true,
        gimbal_pitch_deg: None,
    };

    /// Fly `stick`, still searching.
    pub fn fly(stick: Stick) -> Decision {
        Decision {
            stick,
            converged: false,
            gimbal_pitch_deg: None,
        }
    }

    /// This decision, pointing the gimbal at `pitch_deg` too.
    pub fn pointing(self, pitch_deg: Option<f64>) -> Decision {
        Decision {
            gimbal_pitch_deg: pitch_deg,
            ..self
        }
    }
}

/// What a strategy shows the operator.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StrategyDisplay {
    /// What it is doing now.
    pub operation: String,
    /// Iterations (or plans) so far.
    pub iteration: u32,
    /// Paper: lambda_1..lambda_5 against delta.
    pub lambdas: Option<[f64; 5]>,
    /// Simplex: vertices (dz, dlateral, dyaw, dforward) with E (None: not yet flown).
    pub vertices: Vec<([f64; 4], Option<f64>)>,
    /// Best E seen and the pose it was seen at.
    pub best: Option<(f64, Pose)>,
    /// Servo: the planned move (dz, dlateral, dyaw, dforward) and its predicted E.
    pub plan: Option<([f64; 4], f64)>,
}

/// A view-finding strategy.
pub trait Strategy: Send {
    /// Which strategy this is.
    fn kind(&self) -> StrategyKind;
    /// Starts a new search from the current pose.
    fn reset(&mut self);
    /// One control tick.
    fn step(&mut self, view: &View) -> Decision;
    /// Its state, for display.
    fn display(&self) -> StrategyDisplay;
}

/// A fresh strategy of the given kind.
pub fn make(kind: StrategyKind, params: SearchParams) -> Box<dyn Strategy> {
    match kind {
        StrategyKind::Servo => Box::new(servo::Servo::new(params)),
        StrategyKind::Simplex => Box::new(simplex::Simplex::new(params)),
        StrategyKind::Paper => Box::new(paper::Paper::new(params)),
        StrategyKind::PaperAlg1 => Box::new(paper_alg1::PaperAlg1::new(params)),
        StrategyKind::PaperTuned => Box::new(paper_tuned::PaperTuned::new(params)),
    }
}

/// Degrees wrapped into (-180, 180].
pub(crate) fn wrap_deg(a: f64) -> f64 {
    let w = a.rem_euclid(360.0);
    if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}
