//! What the ground station knows of a MAVLink vehicle, from the messages it sends.
//! Values that are not finite are dropped: a vehicle's NaN never becomes a pose.

use super::common::{MavCmd, MavLandedState, MavMessage, MavModeFlag, MavResult, MavType};
use super::Autopilot;
use crate::link::{FlightState, LinkHealth, Telemetry};

/// The vehicle as last heard.
#[derive(Debug, Default)]
pub struct Vehicle {
    /// Its system and component ids, from its first heartbeat.
    pub target: Option<(u8, u8)>,
    /// Its autopilot.
    pub autopilot: Option<Autopilot>,
    /// Whether it says it is armed.
    pub armed: bool,
    /// Its custom mode number.
    pub custom_mode: u32,
    /// Its landed state.
    pub landed: Option<MavLandedState>,
    /// Battery, percent.
    pub battery: Option<f64>,
    /// Roll, pitch, yaw, degrees.
    pub attitude: Option<[f64; 3]>,
    /// Altitude above home, m.
    pub relative_alt: Option<f64>,
    /// East, north, up, m/s.
    pub velocity: Option<[f64; 3]>,
    /// Heading, degrees.
    pub heading: Option<f64>,
    /// East, north, up from the local origin, m.
    pub position: Option<[f64; 3]>,
    /// Command acknowledgements not yet taken.
    pub acks: Vec<(MavCmd, MavResult)>,
}

/// What one message was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heard {
    /// Telemetry from our vehicle.
    Telemetry,
    /// Something else from it (an ack, a message we do not use, a GCS heartbeat).
    Other,
    /// From another system on the link.
    Foreign,
}

fn finite<const N: usize>(v: [f64; N]) -> Option<[f64; N]> {
    v.iter().all(|x| x.is_finite()).then_some(v)
}

impl Vehicle {
    /// Takes one message from system/component `from`.
    pub fn hear(&mut self, from: (u8, u8), msg: MavMessage) -> Heard {
        if self.target.is_some_and(|t| t.0 != from.0) {
            return Heard::Foreign;
        }
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                if hb.mavtype == MavType::MAV_TYPE_GCS {
                    return Heard::Other;
                }
                self.target = Some(from);
                self.autopilot = Some(Autopilot::of(hb.autopilot));
                self.armed = hb
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                self.custom_mode = hb.custom_mode;
            }
            MavMessage::SYS_STATUS(st) => {
                if (0..=100).contains(&st.battery_remaining) {
                    self.battery = Some(st.battery_remaining as f64);
                }
            }
            MavMessage::ATTITUDE(a) => {
                self.attitude = finite([a.roll as f64, a.pitch as f64, a.yaw as f64])
                    .map(|v| v.map(f64::to_degrees))
                    .or(self.attitude);
            }
            MavMessage::GLOBAL_POSITION_INT(g) => {
                self.relative_alt = Some(g.relative_alt as f64 / 1000.0);
                // NED cm/s to east, north, up m/s.
                self.velocity = Some([
                    g.vy as f64 / 100.0,
                    g.vx as f64 / 100.0,
                    -g.vz as f64 / 100.0,
                ]);
                if g.hdg != u16::MAX {
                    self.heading = Some(g.hdg as f64 / 100.0);
                }
            }
            MavMessage::LOCAL_POSITION_NED(l) => {
                self.position = finite([l.y as f64, l.x as f64, -l.z as f64]).or(self.position);
            }
            MavMessage::EXTENDED_SYS_STATE(e) => self.landed = Some(e.landed_state),
            MavMessage::COMMAND_ACK(a) => {
                self.acks.push((a.command, a.result));
                return Heard::Other;
            }
            _ => return Heard::Other,
        }
        Heard::Telemetry
    }

    /// Telemetry at link time `t`, once the vehicle has been heard.
    pub fn telemetry(&self, t: f64, state: FlightState, health: LinkHealth) -> Option<Telemetry> {
        self.target?;
        let att = self.attitude.unwrap_or([0.0; 3]);
        Some(Telemetry {
            t,
            state,
            altitude: self
                .relative_alt
                .or(self.position.map(|p| p[2]))
                .unwrap_or(0.0)
                .max(0.0),
            roll_deg: att[0],
            pitch_deg: att[1],
            yaw_deg: self.heading.unwrap_or(att[2]).rem_euclid(360.0),
            velocity: self.velocity.unwrap_or([0.0; 3]),
            battery: self.battery.unwrap_or(100.0),
            position: self.position,
            health,
        })
    }
}
