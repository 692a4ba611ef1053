//! Quadrotor dynamics with AR.Drone-like limits: the stick sets a tilt (and so an
//! acceleration), a climb rate and a yaw rate, each reached through a first-order lag;
//! air drag relative to the wind caps the horizontal speed. Take-off, hover, landing,
//! ground contact, motor cut, battery drain. Fixed step, deterministic per seed.

use super::rng::Rng;
use super::scene::Wind;
use crate::config::settings::Airframe;
use crate::drone::{body_axes, FlightState, Pose, Stick, G};
use nalgebra::{Vector2, Vector3};

/// The true state of the simulated drone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DroneState {
    /// Position (east, north, up), m.
    pub pos: Vector3<f64>,
    /// Velocity (east, north, up), m/s.
    pub vel: Vector3<f64>,
    /// Heading, degrees clockwise from north, in [0, 360).
    pub yaw_deg: f64,
    /// Yaw rate, degrees/s.
    pub yaw_rate_deg: f64,
    /// Pitch (nose down positive: accelerating forward), degrees.
    pub pitch_deg: f64,
    /// Roll (right side down positive: accelerating right), degrees.
    pub roll_deg: f64,
    /// What the drone is doing.
    pub flight: FlightState,
    /// Battery, percent.
    pub battery: f64,
}

/// The drone, its wind and its clock.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// The airframe.
    pub airframe: Airframe,
    /// The state.
    pub state: DroneState,
    wind: Wind,
    gust: Vector2<f64>,
    rng: Rng,
    hover_height: f64,
    stick: Stick,
}

/// Correlation time of the gusts, s.
const GUST_TAU: f64 = 2.0;

impl Dynamics {
    /// A landed drone at `start` (its z is the height take-off climbs to).
    pub fn new(start: Pose, wind: Wind, airframe: Airframe, seed: u64) -> Dynamics {
        Dynamics {
            airframe,
            state: DroneState {
                pos: Vector3::new(start.x, start.y, 0.0),
                vel: Vector3::zeros(),
                yaw_deg: start.yaw_deg.rem_euclid(360.0),
                yaw_rate_deg: 0.0,
                pitch_deg: 0.0,
                roll_deg: 0.0,
                flight: FlightState::Landed,
                battery: 100.0,
            },
            wind,
            gust: Vector2::zeros(),
            rng: Rng::new(seed ^ 0x9d1c_7e11),
            hover_height: start.z,
            stick: Stick::HOVER,
        }
    }

    /// Sets the command held until the next one.
    pub fn command(&mut self, stick: Stick) {
        self.stick = stick.clamped(1.0);
    }

    /// Starts a take-off (from the ground only).
    pub fn takeoff(&mut self) {
        if self.state.flight == FlightState::Landed && self.state.battery > 0.0 {
            self.state.flight = FlightState::TakingOff;
        }
    }

    /// Starts a landing (from the air only).
    pub fn land(&mut self) {
        if matches!(
            self.state.flight,
            FlightState::Flying | FlightState::TakingOff
        ) {
            self.state.flight = FlightState::Landing;
        }
    }

    /// Cuts the motors.
    pub fn emergency(&mut self) {
        if self.state.flight != FlightState::Landed {
            self.state.flight = FlightState::Emergency;
        }
    }

    /// Takes `pct` percent from the battery at once (an injected fault).
    pub fn drain(&mut self, pct: f64) {
        self.state.battery = (self.state.battery - pct.max(0.0)).max(0.0);
    }

    /// Adds `dv` (east, north, up), m/s, to the velocity at once: a shove.
    pub fn push(&mut self, dv: [f64; 3]) {
        if !matches!(self.state.flight, FlightState::Landed) {
            self.state.vel += Vector3::from(dv);
        }
    }

    /// Advances by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let a = self.airframe;
        let s = &mut self.state;
        let airborne = !matches!(s.flight, FlightState::Landed);
        s.battery = (s.battery
            - dt * if airborne {
                a.drain_flying
            } else {
                a.drain_idle
            })
        .max(0.0);
        if s.battery <= 0.0 && matches!(s.flight, FlightState::Flying | FlightState::TakingOff) {
            s.flight = FlightState::Landing;
        }
        if self.wind.gust > 0.0 {
            let k = (2.0 / GUST_TAU).sqrt() * self.wind.gust * dt.sqrt();
            for g in self.gust.iter_mut() {
                *g += -*g / GUST_TAU * dt + k * self.rng.normal();
            }
        }
        let wind = Vector2::from(self.wind.mean) + self.gust;
        let stick = match s.flight {
            FlightState::Flying => self.stick,
            _ => Stick::HOVER,
        };
        let lag = |v: &mut f64, target: f64, tau: f64| *v += (target - *v) * (dt / tau).min(1.0);
        match s.flight {
            FlightState::Landed => {
                s.vel = Vector3::zeros();
                s.pitch_deg = 0.0;
                s.roll_deg = 0.0;
                s.yaw_rate_deg = 0.0;
                return;
            }
            FlightState::Emergency => {
                s.vel[2] -= G * dt;
                s.vel[0] *= 1.0 - (0.5 * dt).min(1.0);
                s.vel[1] *= 1.0 - (0.5 * dt).min(1.0);
            }
            _ => {
                lag(&mut s.pitch_deg, stick.pitch * a.max_tilt_deg, a.tilt_tau);
                lag(&mut s.roll_deg, stick.roll * a.max_tilt_deg, a.tilt_tau);
                lag(
                    &mut s.yaw_rate_deg,
                    stick.yaw * a.max_yaw_rate_deg,
                    a.yaw_tau,
                );
                let climb = match s.flight {
                    FlightState::TakingOff => a.takeoff_climb,
                    FlightState::Landing => -a.landing_descent,
                    _ => stick.throttle * a.max_climb,
                };
                lag(&mut s.vel[2], climb, a.climb_tau);
                let (fwd, right) = body_axes(s.yaw_deg);
                let af = G * s.pitch_deg.to_radians().tan();
                let ar = G * s.roll_deg.to_radians().tan();
                let acc = fwd * af + right * ar - (s.vel.xy() - wind) * a.drag;
                s.vel.x += acc.x * dt;
                s.vel.y += acc.y * dt;
                s.yaw_deg = (s.yaw_deg + s.yaw_rate_deg * dt).rem_euclid(360.0);
            }
        }
        s.pos += s.vel * dt;
        if s.flight == FlightState::TakingOff && s.pos[2] >= self.hover_height - 0.02 {
            s.flight = FlightState::Flying;
            s.vel[2] = 0.0;
        }
        if s.pos[2] <= 0.0 {
            // The ground holds: a drone descending (landing, motors cut, or flown into
            // it) touches down and stops.
            s.pos[2] = 0.0;
            s.vel[2] = s.vel[2].max(0.0);
            if s.flight != FlightState::TakingOff {
                s.flight = FlightState::Landed;
                s.vel = Vector3::zeros();
            }
        }
    }

    /// The drone's pose (for the camera).
    pub fn pose(&self) -> Pose {
        Pose {
            x: self.state.pos[0],
            y: self.state.pos[1],
            z: self.state.pos[2],
            yaw_deg: self.state.yaw_deg,
        }
    }
}
