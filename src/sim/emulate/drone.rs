//! The simulated drone behind every emulator: the simulator stepped on the wall clock,
//! its newest frame H.264-encoded, and a watchdog that hovers it when commands stop.

use super::EmulatorError;
use crate::drone::{body_velocity, CameraSpec, FlightState, Stick, Telemetry};
use crate::link::video::H264Encoder;
use crate::link::Link;
use crate::sim::faults::{FaultKind, FaultPlan};
use crate::sim::link::{SimLink, SimOptions};
use crate::sim::scene::Scene;
use nalgebra::Vector2;
use std::time::Instant;

/// Frames a second every emulator sends.
pub(crate) const FPS: f64 = 30.0;
/// A key frame (with SPS and PPS) this often, frames: a receiver that joins late or lost
/// packets is never more than a second from a picture.
pub(crate) const KEY_EVERY: u64 = 30;

/// The drone's motion as it reports it of itself: forward and right speed, m/s, and
/// its heading in (-180, 180] degrees (the simulator's is in [0, 360)).
pub(crate) fn body_motion(t: &Telemetry) -> (f64, f64, f64) {
    let body = body_velocity(Vector2::new(t.velocity[0], t.velocity[1]), t.yaw_deg);
    let yaw = if t.yaw_deg > 180.0 {
        t.yaw_deg - 360.0
    } else {
        t.yaw_deg
    };
    (body.x, body.y, yaw)
}

/// One encoded frame.
pub struct EncodedFrame {
    /// Running number from 1.
    pub index: u64,
    /// Milliseconds since the emulator started (the frame's time).
    pub t_ms: u32,
    /// When the simulator rendered it.
    pub taken: Instant,
    /// Annex-B H.264.
    pub h264: Vec<u8>,
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// A key frame.
    pub key: bool,
}

/// The simulator as a drone on the other end of a socket.
pub struct Drone {
    sim: SimLink,
    encoder: H264Encoder,
    started: Instant,
    frames: u64,
    last_command: Instant,
    /// Seconds without a command after which the drone hovers on its own.
    pub watchdog_s: f64,
    /// Whether the watchdog is holding the drone in a hover now.
    pub watchdog_tripped: bool,
    faults: FaultPlan,
}

impl Drone {
    /// A landed drone in `scene` with the camera `camera` (the real drone's).
    pub fn new(
        mut scene: Scene,
        camera: Option<CameraSpec>,
        seed: u64,
        watchdog_s: f64,
        faults: FaultPlan,
    ) -> Result<Drone, EmulatorError> {
        if let Some(c) = camera {
            scene.camera = c;
        }
        let faults_kept = faults.clone();
        let sim = SimLink::new(
            scene,
            SimOptions {
                seed,
                fps: FPS,
                realtime: false,
                faults,
                ..SimOptions::default()
            },
        )?;
        Ok(Drone {
            sim,
            encoder: H264Encoder::new(FPS as f32, 4_000_000)?,
            started: Instant::now(),
            frames: 0,
            last_command: Instant::now(),
            watchdog_s,
            watchdog_tripped: false,
            faults: faults_kept,
        })
    }

    /// A still at `width` x `height` px of the newest frame's instant and pose, to be
    /// drawn on another thread (`None` before the first frame).
    pub fn still(&self, width: u32, height: u32) -> Option<crate::sim::link::Still> {
        self.sim.still(width, height)
    }

    /// Seconds of flight the physics has stepped.
    #[cfg(test)]
    pub(crate) fn flown_s(&self) -> f64 {
        use crate::link::Link;
        self.sim.now()
    }

    /// Milliseconds since start.
    pub fn ms(&self) -> u32 {
        self.started.elapsed().as_millis() as u32
    }

    /// A command came (any kind): the watchdog is fed.
    pub fn fed(&mut self) {
        self.last_command = Instant::now();
        self.watchdog_tripped = false;
    }

    /// Flies this stick (clamped to [-1, 1]).
    pub fn stick(&mut self, s: Stick) {
        self.fed();
        let _ = self.sim.send(s.clamped(1.0));
    }

    /// Does what one command from the ground station says.
    pub fn apply(&mut self, c: super::Command) {
        match c {
            super::Command::Stick(s) => self.stick(s),
            super::Command::TakeOff => {
                self.takeoff();
            }
            super::Command::Land => self.land(),
            super::Command::Emergency => self.emergency(),
            super::Command::KeepAlive => self.fed(),
        }
    }

    /// Points the stabilised camera `tilt_deg` below the horizon (a gimbal's pitch,
    /// sign turned): the next frame is rendered so.
    pub fn tilt_camera(&mut self, tilt_deg: f64) {
        self.sim.set_camera_tilt(tilt_deg);
    }

    /// Starts a take-off (from the ground).
    pub fn takeoff(&mut self) -> bool {
        self.fed();
        self.sim.takeoff().is_ok()
    }

    /// Starts a landing.
    pub fn land(&mut self) {
        self.fed();
        let _ = self.sim.land();
    }

    /// Cuts the motors.
    pub fn emergency(&mut self) {
        self.fed();
        let _ = self.sim.emergency();
    }

    /// The flight state.
    pub fn state(&mut self) -> FlightState {
        self.telemetry().state
    }

    /// Whether an injected `pilot-hold` is due now (true once).
    pub fn pilot_hold_due(&self) -> bool {
        self.sim
            .since_takeoff()
            .is_some_and(|t| self.faults.of(FaultKind::PilotHold).any(|f| f.fire(t)))
    }

    /// Whether an injected `gimbal-silence` has the gimbal's device dead now.
    pub fn gimbal_silent(&self) -> bool {
        self.sim.gimbal_silent()
    }

    /// Whether an injected `link-silence` keeps this drone from sending telemetry and
    /// video now (commands still reach it).
    pub fn silent(&self) -> bool {
        self.sim.downlink_silent()
    }

    /// Where the drone really is.
    pub fn true_pose(&self) -> crate::drone::Pose {
        self.sim.true_pose()
    }

    /// Noisy telemetry, as the real drone's sensors would give it.
    pub fn telemetry(&mut self) -> Telemetry {
        self.sim.sensed()
    }

    /// Lets `dt` pass; returns the newest frame, encoded, if one was taken.
    pub fn step(&mut self, dt: f64) -> Result<Option<EncodedFrame>, EmulatorError> {
        if self.last_command.elapsed().as_secs_f64() > self.watchdog_s && !self.watchdog_tripped {
            self.watchdog_tripped = true;
            let _ = self.sim.send(Stick::HOVER);
        }
        self.sim.advance(dt)?;
        let Some(frame) = self.sim.frame() else {
            return Ok(None);
        };
        let taken = Instant::now();
        let key = self.frames.is_multiple_of(KEY_EVERY);
        let h264 = self.encoder.encode(frame.image.get(), key)?;
        self.frames += 1;
        Ok(Some(EncodedFrame {
            index: self.frames,
            t_ms: self.ms(),
            taken,
            h264,
            width: frame.image.width(),
            height: frame.image.height(),
            key,
        }))
    }
}
