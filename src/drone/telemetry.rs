//! What a drone reports about itself: its state, attitude, motion, battery, position
//! and the health of the link that carried it.

use serde::{Deserialize, Serialize};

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
    /// Share of the last 5 s of packets lost or dropped as malformed, 0..1.
    pub loss: f64,
    /// Video frames per second arriving.
    pub fps: f64,
    /// Seconds since the last telemetry sample.
    pub since_telemetry_s: f64,
    /// Seconds since the last video frame (None before the first).
    #[serde(default)]
    pub since_frame_s: Option<f64>,
    /// Packets from other senders than the drone, ignored since the link opened.
    #[serde(default)]
    pub foreign: u64,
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
    /// Roll, degrees, right side down positive.
    pub roll_deg: f64,
    /// Pitch, degrees, nose down positive (accelerating forward), as the simulator
    /// reports it; the de-tilt of a body-mounted camera reads both signs.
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
    /// The vehicle's own flight mode and satellite fix, where it reports them (MAVLink).
    #[serde(default)]
    pub vehicle: Option<crate::drone::VehicleReport>,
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
