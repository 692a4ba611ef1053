//! The built-in simulator as a link: dynamics stepped on a simulated clock, the camera
//! rendered at a fixed frame rate, noisy telemetry. Real time for the ground station, as
//! fast as the computer allows for headless runs; the same seed gives the same flight.

use crate::compose::Layout;
use crate::config::settings::Airframe;
use crate::drone::{
    heading_deg, FlightState, Frame, Image, LinkHealth, Pixels, Pose, Stick, Telemetry,
};
use crate::link::{Link, LinkError};
use crate::sim::camera::Camera;
use crate::sim::dynamics::Dynamics;
use crate::sim::faults::{
    FaultKind, FaultPlan, BATTERY_DRAIN_FLOOR_PCT, BATTERY_DRAIN_PCT_S, PUSH_M_S,
};
use crate::sim::gimbal::{GimbalAxis, PITCH_RANGE_DEG};
use crate::sim::render::Renderer;
use crate::sim::rng::Rng;
use crate::sim::scene::Scene;
use crate::sim::truth::{self, TruthFeed, TruthSource};
use crate::sim::world::World;
use crate::vision::{MakeSource, SubjectSource};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The longest physics step, s. The step used divides the frame interval exactly (at 30
/// frames a second, 7 steps of 1/210 s), so every frame interval holds one frame: a step
/// that does not divide it would take two frames in some intervals and none in others,
/// and the one dropped would make 30 fps effectively 20.
pub(crate) const PHYSICS_DT: f64 = 0.005;

/// How the simulator runs.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Seed of wind gusts and telemetry noise.
    pub seed: u64,
    /// Camera frames per simulated second.
    pub fps: f64,
    /// Keep pace with the wall clock (the ground station) or run flat out (headless).
    pub realtime: bool,
    /// Take-off point and hover height, if not the scene's.
    pub start: Option<Pose>,
    /// The airframe.
    pub airframe: Airframe,
    /// Injected faults (link silence, battery drain).
    pub faults: FaultPlan,
    /// A pitch gimbal the station points, turning at this rate, degrees/s (`None`: the
    /// camera keeps the scene's tilt, as before gimbals; the emulators drive the tilt
    /// with their own gimbal through `set_camera_tilt`).
    pub gimbal_rate_deg_s: Option<f64>,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            seed: 1,
            fps: 30.0,
            realtime: false,
            start: None,
            airframe: Airframe::default(),
            faults: FaultPlan::default(),
            gimbal_rate_deg_s: None,
        }
    }
}

/// The simulator behind the `Link` trait.
pub struct SimLink {
    scene: Scene,
    dynamics: Dynamics,
    renderer: Arc<Renderer>,
    opts: SimOptions,
    t: f64,
    goal: f64,
    dt: f64,
    steps: u64,
    steps_per_frame: u64,
    frames: u64,
    pending: Option<(Frame, Layout)>,
    /// The truth of the frames handed out, for the truth detector.
    truth: TruthFeed,
    noise: Rng,
    wall_start: Instant,
    took_off_at: Option<f64>,
    last_telemetry: Option<Telemetry>,
    silent_since: Option<f64>,
    /// The camera and the world of the newest picture, for a still of the same instant.
    last_view: Option<(Camera, Arc<World>)>,
    /// The station's gimbal, where the options give one, and when its attitude was last
    /// reported (simulated seconds).
    gimbal: Option<(GimbalAxis, f64)>,
}

/// A still of one instant, ready to be drawn (on another thread: it owns what it needs).
pub struct Still {
    cam: Camera,
    world: Arc<World>,
    renderer: Arc<Renderer>,
}

impl Still {
    /// Width and height of the still, px.
    pub fn size(&self) -> (u32, u32) {
        (self.cam.width, self.cam.height)
    }

    /// Draws it.
    pub fn draw(&self) -> Image {
        let mut image = Image::new(self.cam.width, self.cam.height);
        self.renderer.render(&self.cam, &self.world, &mut image);
        image
    }
}

impl SimLink {
    /// A landed drone at the scene's start (or `opts.start`).
    pub fn new(scene: Scene, opts: SimOptions) -> Result<SimLink, LinkError> {
        let start = opts.start.unwrap_or(scene.start);
        let dynamics = Dynamics::new(start, scene.wind, opts.airframe, opts.seed);
        let renderer = Arc::new(Renderer::new().map_err(|e| LinkError::Setup(e.to_string()))?);
        let gimbal = opts.gimbal_rate_deg_s.map(|rate| {
            (
                GimbalAxis::new(-scene.camera.tilt_deg, rate, PITCH_RANGE_DEG),
                0.0,
            )
        });
        Ok(SimLink {
            gimbal,
            noise: Rng::new(opts.seed.wrapping_mul(0x2545_f491_4f6c_dd1d)),
            scene,
            dynamics,
            renderer,
            t: 0.0,
            goal: 0.0,
            dt: 1.0 / opts.fps / (1.0 / opts.fps / PHYSICS_DT).ceil(),
            steps: 0,
            steps_per_frame: (1.0 / opts.fps / PHYSICS_DT).ceil() as u64,
            frames: 0,
            pending: None,
            truth: TruthFeed::default(),
            wall_start: Instant::now(),
            took_off_at: None,
            last_telemetry: None,
            silent_since: None,
            last_view: None,
            opts,
        })
    }

    /// The truth detector of this simulator: what each frame it hands out really shows,
    /// from the scene's geometry (a flight on the simulator is set up with it).
    pub fn truth_source(&self) -> MakeSource {
        let feed = self.truth.clone();
        std::sync::Arc::new(move || {
            Ok(Box::new(TruthSource::new(feed.clone())) as Box<dyn SubjectSource>)
        })
    }

    /// Where the simulated drone really is (not what its sensors report).
    pub fn true_pose(&self) -> Pose {
        self.dynamics.pose()
    }

    /// Seconds since the last take-off command, if there was one.
    pub fn since_takeoff(&self) -> Option<f64> {
        self.took_off_at.map(|at| self.t - at)
    }

    /// Whether an injected `link-silence` keeps telemetry and video from the station now.
    pub fn downlink_silent(&self) -> bool {
        self.opts
            .faults
            .active(FaultKind::LinkSilence, self.since_takeoff())
    }

    /// What the drone's own sensors read now (the emulators send this; the station's
    /// view, `telemetry`, is silent while a `link-silence` fault lasts).
    pub fn sensed(&mut self) -> Telemetry {
        let s = self.dynamics.state;
        let n = &mut self.noise;
        let pos = [
            s.pos[0] + 0.02 * n.normal(),
            s.pos[1] + 0.02 * n.normal(),
            s.pos[2] + 0.01 * n.normal(),
        ];
        Telemetry {
            t: self.t,
            state: s.flight,
            altitude: pos[2].max(0.0),
            roll_deg: s.roll_deg + 0.2 * n.normal(),
            pitch_deg: s.pitch_deg + 0.2 * n.normal(),
            yaw_deg: heading_deg(s.yaw_deg + 0.2 * n.normal()),
            velocity: [0, 1, 2].map(|i| s.vel[i] + 0.02 * n.normal()),
            battery: s.battery,
            position: Some(pos),
            gps: None,
            vehicle: self.gimbal_report(),
            health: LinkHealth {
                rtt_ms: None,
                loss: 0.0,
                fps: self.opts.fps,
                since_telemetry_s: 0.0,
                since_frame_s: Some(0.0),
                foreign: 0,
            },
        }
    }

    /// Whether an injected `gimbal-silence` has the gimbal dead now: it neither reports
    /// nor turns.
    pub fn gimbal_silent(&self) -> bool {
        self.opts
            .faults
            .active(FaultKind::GimbalSilence, self.since_takeoff())
    }

    /// The gimbal as its telemetry reports it (none without one).
    fn gimbal_report(&self) -> Option<crate::drone::VehicleReport> {
        let (g, heard_at) = self.gimbal?;
        Some(crate::drone::VehicleReport {
            gimbal: Some(crate::drone::GimbalReport {
                pitch_deg: Some(g.at()),
                yaw_deg: Some(0.0),
                pitch_min_deg: g.range().0,
                pitch_max_deg: g.range().1,
                ours: true,
                controlled: true,
                attitude_age_s: Some((self.t - heard_at).max(0.0)),
            }),
            ..Default::default()
        })
    }

    /// Turns the gimbal for one physics step, and points the camera where it is.
    fn step_gimbal(&mut self) {
        let silent = self.gimbal_silent();
        let Some((g, heard_at)) = self.gimbal.as_mut() else {
            return;
        };
        if !silent {
            g.step(self.dt);
            *heard_at = self.t;
        }
        self.scene.camera.tilt_deg = -g.at();
    }

    /// Points the camera `tilt_deg` below the horizon from now on (a gimbal's pitch,
    /// sign turned), within a gimbal's reach: 30 degrees up to straight down.
    pub fn set_camera_tilt(&mut self, tilt_deg: f64) {
        if tilt_deg.is_finite() {
            self.scene.camera.tilt_deg = tilt_deg.clamp(-30.0, 90.0);
        }
    }

    /// A still at `width` x `height` px from the pose and the instant of the newest
    /// picture, the camera's field of view kept (`None` before the first picture).
    pub fn still(&self, width: u32, height: u32) -> Option<Still> {
        let (cam, world) = self.last_view.as_ref()?;
        Some(Still {
            cam: cam.resized(width, height),
            world: world.clone(),
            renderer: self.renderer.clone(),
        })
    }

    fn take_picture(&mut self) {
        let s = &self.dynamics.state;
        let cam = Camera::mounted(
            &self.scene.camera,
            self.dynamics.pose(),
            s.pitch_deg,
            s.roll_deg,
        );
        let world = Arc::new(World::at(&self.scene, self.t));
        let truth = Layout {
            width: cam.width as f64,
            height: cam.height as f64,
            subjects: truth::subjects(&cam, &world),
            lines: truth::lines(&cam, &world),
        };
        // The pixels are drawn when something first looks at them (the cascade, a photo,
        // a recording, the preview, an emulator's encoder); the scene at this instant is
        // kept for it. The renderer paints every pixel into a fresh buffer.
        self.last_view = Some((cam, world.clone()));
        let renderer = self.renderer.clone();
        let (w, h) = (cam.width, cam.height);
        let draw = move || {
            let mut image = Image::new(w, h);
            renderer.render(&cam, &world, &mut image);
            image
        };
        self.frames += 1;
        let frame = Frame {
            index: self.frames,
            t: self.t,
            image: Pixels::on_demand(w, h, Arc::new(draw)),
        };
        self.pending = Some((frame, truth));
    }
}

impl Link for SimLink {
    fn describe(&self) -> String {
        format!("sim:{}", self.scene.name)
    }

    fn takeoff(&mut self) -> Result<(), LinkError> {
        match self.dynamics.state.flight {
            FlightState::Landed => {
                self.dynamics.takeoff();
                self.took_off_at = Some(self.t);
                Ok(())
            }
            other => Err(LinkError::Refused(format!(
                "cannot take off while {other:?}"
            ))),
        }
    }

    fn land(&mut self) -> Result<(), LinkError> {
        self.dynamics.land();
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        self.dynamics.emergency();
        Ok(())
    }

    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        self.dynamics.command(stick);
        Ok(())
    }

    fn telemetry(&mut self) -> Option<Telemetry> {
        if self.downlink_silent() {
            // What the station last heard, growing older.
            let since = *self.silent_since.get_or_insert(self.t);
            let mut t = self.last_telemetry?;
            t.health.since_telemetry_s = self.t - since;
            t.health.since_frame_s = Some(self.t - since);
            t.health.fps = 0.0;
            return Some(t);
        }
        self.silent_since = None;
        let t = self.sensed();
        self.last_telemetry = Some(t);
        Some(t)
    }

    fn frame(&mut self) -> Option<Frame> {
        let (frame, truth) = self.pending.take()?;
        if self.downlink_silent() {
            return None;
        }
        self.truth.put(frame.index, truth);
        Some(frame)
    }

    fn advance(&mut self, dt: f64) -> Result<(), LinkError> {
        self.goal += dt.max(0.0);
        let goal_steps = (self.goal / self.dt + 1e-6).floor() as u64;
        while self.steps < goal_steps {
            if self.steps.is_multiple_of(self.steps_per_frame) {
                self.take_picture();
            }
            if self
                .opts
                .faults
                .active(FaultKind::BatteryDrain, self.since_takeoff())
            {
                let room = (self.dynamics.state.battery - BATTERY_DRAIN_FLOOR_PCT).max(0.0);
                self.dynamics
                    .drain((BATTERY_DRAIN_PCT_S * self.dt).min(room));
            }
            if let Some(since) = self.since_takeoff() {
                if self.opts.faults.of(FaultKind::Push).any(|f| f.fire(since)) {
                    let (_, right) = crate::drone::body_axes(self.dynamics.state.yaw_deg);
                    self.dynamics
                        .push([right.x * PUSH_M_S, right.y * PUSH_M_S, 0.0]);
                }
            }
            self.dynamics.step(self.dt);
            self.step_gimbal();
            self.steps += 1;
            self.t = self.steps as f64 * self.dt;
        }
        if self.opts.realtime {
            let due = self.wall_start + Duration::from_secs_f64(self.t);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        Ok(())
    }

    fn now(&self) -> f64 {
        self.t
    }

    fn point_gimbal(&mut self, pitch_deg: f64) -> Result<(), LinkError> {
        if self.gimbal_silent() {
            // A dead gimbal takes nothing: the station notices its silence.
            return Ok(());
        }
        match self.gimbal.as_mut() {
            Some((g, _)) => {
                g.point(pitch_deg);
                Ok(())
            }
            None => Err(LinkError::Refused(
                "the simulator has no gimbal here (profile gimbal.simulated = false)".into(),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The portrait's face, as the camera sees it at `tilt_deg`: its centre's row.
    fn face_row(sim: &mut SimLink, tilt_deg: f64) -> f64 {
        sim.set_camera_tilt(tilt_deg);
        sim.take_picture();
        let (_, truth) = sim.pending.take().unwrap();
        let face = truth.subjects[0].face.expect("the face in view");
        face.y + face.h / 2.0
    }

    #[test]
    fn a_gimbal_tilted_down_brings_the_subject_up_the_frame_and_the_range_is_kept() {
        let scene = Scene::builtin("portrait").unwrap().unwrap();
        let mut sim = SimLink::new(scene, SimOptions::default()).unwrap();
        sim.takeoff().unwrap();
        sim.advance(5.0).unwrap();
        let level = face_row(&mut sim, 0.0);
        let down = face_row(&mut sim, 10.0);
        assert!(down < level - 50.0, "{level} -> {down}");
        sim.set_camera_tilt(200.0);
        assert_eq!(sim.scene.camera.tilt_deg, 90.0);
        sim.set_camera_tilt(f64::NAN);
        assert_eq!(sim.scene.camera.tilt_deg, 90.0, "a NaN changes nothing");
    }
}
