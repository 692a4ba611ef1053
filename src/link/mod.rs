//! One trait for a drone: take off, land, cut motors, send a Stick, read telemetry and
//! the newest frame, and let time pass on the link's own clock. `sim` is the built-in
//! simulator; `ardrone`, `tello` and `mavlink` speak real drones' protocols (`net` holds
//! what they share: the wall clock, health counters, address rules; `video` and `rtp`
//! the H.264 path). This room may use `sim`, `vision` and `config` types, never `flight`
//! or `ui`.

pub mod ardrone;
pub mod mavlink;
pub mod net;
pub mod rtp;
pub mod sim;
pub mod tello;
pub mod video;

use crate::compose::Subject;
use crate::sim::render::Image;
use serde::{Deserialize, Serialize};

/// Which kind of drone a link talks to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LinkKind {
    /// The built-in simulator.
    Sim,
    /// Parrot AR.Drone 2.0.
    Ardrone,
    /// DJI/Ryze Tello (SDK 2.0).
    Tello,
    /// A MAVLink vehicle (PX4 or ArduPilot).
    Mavlink,
}

impl LinkKind {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            LinkKind::Sim => "sim",
            LinkKind::Ardrone => "ardrone",
            LinkKind::Tello => "tello",
            LinkKind::Mavlink => "mavlink",
        }
    }

    /// The kind of a CLI or profile name.
    pub fn from_name(name: &str) -> Option<LinkKind> {
        [
            LinkKind::Sim,
            LinkKind::Ardrone,
            LinkKind::Tello,
            LinkKind::Mavlink,
        ]
        .into_iter()
        .find(|k| k.name() == name)
    }

    /// The drone's usual address.
    pub fn default_addr(self) -> &'static str {
        match self {
            LinkKind::Sim => "",
            LinkKind::Ardrone => ardrone::link::DEFAULT_HOST,
            LinkKind::Tello => tello::link::DEFAULT_HOST,
            LinkKind::Mavlink => mavlink::link::DEFAULT_ADDR,
        }
    }

    /// Opens a link of this kind to `addr` (not the simulator, which needs a scene);
    /// `rates` say what a full stick does, for links that fly velocities.
    pub fn connect(
        self,
        addr: &str,
        rates: crate::config::profiles::Rates,
    ) -> Result<Box<dyn Link>, LinkError> {
        match self {
            LinkKind::Sim => Err(LinkError::Setup(
                "the simulator is not a network link".into(),
            )),
            LinkKind::Ardrone => Ok(Box::new(ardrone::link::ArdroneLink::connect(addr)?)),
            LinkKind::Tello => Ok(Box::new(tello::link::TelloLink::connect(addr)?)),
            LinkKind::Mavlink => Ok(Box::new(mavlink::link::MavlinkLink::connect(addr, rates)?)),
        }
    }
}

/// One control command: each axis a fraction of the drone's largest rate, in [-1, 1].
/// throttle + climbs, roll + moves right, yaw + turns clockwise, pitch + moves forward.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stick {
    /// Climb (+) or descend.
    pub throttle: f64,
    /// Right (+) or left.
    pub roll: f64,
    /// Clockwise (+) or anticlockwise, seen from above.
    pub yaw: f64,
    /// Forward (+) or back.
    pub pitch: f64,
}

/// One of a stick's four axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Climb or descend.
    Throttle,
    /// Right or left.
    Roll,
    /// Clockwise or anticlockwise.
    Yaw,
    /// Forward or back.
    Pitch,
}

/// Which way along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Climb, right, clockwise, forward.
    Plus,
    /// Descend, left, anticlockwise, back.
    Minus,
}

impl Sign {
    /// +1 or -1.
    pub fn value(self) -> f64 {
        match self {
            Sign::Plus => 1.0,
            Sign::Minus => -1.0,
        }
    }
}

impl Stick {
    /// This stick with `axis` set to `value`.
    pub fn with(mut self, axis: Axis, value: f64) -> Stick {
        match axis {
            Axis::Throttle => self.throttle = value,
            Axis::Roll => self.roll = value,
            Axis::Yaw => self.yaw = value,
            Axis::Pitch => self.pitch = value,
        }
        self
    }

    /// All zeros: hover.
    pub const HOVER: Stick = Stick {
        throttle: 0.0,
        roll: 0.0,
        yaw: 0.0,
        pitch: 0.0,
    };

    /// Each axis clamped to [-limit, limit]; NaN becomes 0.
    pub fn clamped(self, limit: f64) -> Stick {
        let c = |v: f64| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(-limit, limit)
            }
        };
        Stick {
            throttle: c(self.throttle),
            roll: c(self.roll),
            yaw: c(self.yaw),
            pitch: c(self.pitch),
        }
    }

    /// Whether every axis is zero.
    pub fn is_hover(&self) -> bool {
        *self == Stick::HOVER
    }
}

/// What the drone is doing, as it reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightState {
    /// On the ground, motors idle.
    Landed,
    /// Climbing to hover height.
    TakingOff,
    /// In the air, taking sticks.
    Flying,
    /// Descending to the ground.
    Landing,
    /// Motors cut.
    Emergency,
}

/// How healthy the link is.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LinkHealth {
    /// Command round trip or acknowledgement latency, ms (None if the link has none).
    pub rtt_ms: Option<f64>,
    /// Share of packets lost or dropped as malformed, 0..1.
    pub loss: f64,
    /// Video frames per second arriving.
    pub fps: f64,
    /// Seconds since the last telemetry sample.
    pub since_telemetry_s: f64,
    /// Seconds since the last video frame (None before the first).
    #[serde(default)]
    pub since_frame_s: Option<f64>,
}

/// A heading in [0, 360) degrees (`rem_euclid` alone gives 360.0 for a tiny negative).
pub fn heading_deg(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// One telemetry sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Telemetry {
    /// Link clock, s.
    pub t: f64,
    /// Flight state.
    pub state: FlightState,
    /// Height above the take-off point, m.
    pub altitude: f64,
    /// Roll, degrees.
    pub roll_deg: f64,
    /// Pitch, degrees.
    pub pitch_deg: f64,
    /// Heading, degrees clockwise from north.
    pub yaw_deg: f64,
    /// Velocity (east, north, up), m/s.
    pub velocity: [f64; 3],
    /// Battery, percent.
    pub battery: f64,
    /// Position (east, north, up) from take-off, m, where the link knows it.
    pub position: Option<[f64; 3]>,
    /// A satellite position fix, where the vehicle has one (MAVLink GLOBAL_POSITION_INT).
    #[serde(default)]
    pub gps: Option<GeoFix>,
    /// Link health.
    pub health: LinkHealth,
}

/// A position on the Earth (WGS 84).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeoFix {
    /// Latitude, degrees, north positive.
    pub lat_deg: f64,
    /// Longitude, degrees, east positive.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_m: f64,
}

/// One camera frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Running number, from 1.
    pub index: u64,
    /// Link clock when it was taken, s.
    pub t: f64,
    /// The pixels (shared: the preview and the photo store read the same buffer).
    pub image: std::sync::Arc<Image>,
    /// The subjects as the scene's geometry places them (simulator only).
    pub truth: Option<Vec<Subject>>,
}

/// A link failure.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The link cannot do this now.
    #[error("{0}")]
    Refused(String),
    /// Sockets or files failed.
    #[error("link I/O: {0}")]
    Io(#[from] std::io::Error),
    /// Setting up the link failed.
    #[error("{0}")]
    Setup(String),
}

/// A drone, real or simulated.
pub trait Link: Send {
    /// A short name and address for the status bar.
    fn describe(&self) -> String;
    /// Starts a take-off.
    fn takeoff(&mut self) -> Result<(), LinkError>;
    /// Starts a landing.
    fn land(&mut self) -> Result<(), LinkError>;
    /// Cuts the motors.
    fn emergency(&mut self) -> Result<(), LinkError>;
    /// Sends a stick command, held until the next.
    fn send(&mut self, stick: Stick) -> Result<(), LinkError>;
    /// The newest telemetry sample.
    fn telemetry(&mut self) -> Option<Telemetry>;
    /// The newest frame not yet taken (older ones are dropped).
    fn frame(&mut self) -> Option<Frame>;
    /// Lets `dt` seconds pass on the link's clock (the simulator steps; real links wait).
    fn advance(&mut self, dt: f64) -> Result<(), LinkError>;
    /// The link's clock, s.
    fn now(&self) -> f64;
    /// Whether the drone has been heard from (a real link waits for its first telemetry;
    /// the simulator is there at once).
    fn ready(&mut self) -> bool {
        true
    }
    /// A failure the link noticed on its own threads since the last call (a refused
    /// command, a reply that never came), for the event log.
    fn take_error(&mut self) -> Option<String> {
        None
    }
}
