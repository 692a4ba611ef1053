//! The emulated autopilot: what PX4 or ArduCopter does with each message a ground
//! station sends, and what it does on its own as time passes. It holds no sockets and
//! no clock: every call is given the time and the simulated drone's telemetry, and
//! answers with the messages to send and the commands for the drone.
//!
//! What it models, by firmware (docs/links.md gives the sources):
//! - arming: refused in the air, on a low battery, and (ArduCopter) in LAND; disarmed
//!   again when no take-off follows (PX4 COM_DISARM_PRFLT, ArduCopter DISARM_DELAY) and
//!   after landing (COM_DISARM_LAND; ArduCopter at touchdown in LAND);
//! - NAV_TAKEOFF: PX4 from any mode through AUTO.TAKEOFF to MIS_TAKEOFF_ALT (or param 7,
//!   AMSL), then Hold; ArduCopter only in GUIDED and armed, to param 7 (relative);
//! - OFFBOARD (PX4) only with a setpoint stream already coming, and left for Hold when
//!   it stops for COM_OF_LOSS_T; GUIDED (ArduCopter) velocity setpoints stop after
//!   GUID_TIMEOUT;
//! - denials as COMMAND_ACK results (PX4 DENIED, ArduCopter FAILED) with a STATUSTEXT.

//!
//! Its parts: the commands (`commands`), the take-off (`takeoff`), velocity setpoints
//! (`setpoints`) and the messages of its state (`messages`); here the state, the
//! messages taken in, and what it does as time passes.

mod commands;
mod messages;
mod setpoints;
mod takeoff;
#[cfg(test)]
mod tests;

use super::modes::Mode;
use super::params::{name_of, Params, SetError};
use super::streams::Streams;
use crate::drone::{FlightState, GeoFix, Stick, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::Autopilot;
use crate::sim::emulate::Command;

/// What the autopilot does in answer. (A few at a time, sent at once: a message's
/// size is no reason to box it.)
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum Out {
    /// Send this message.
    Send(MavMessage),
    /// Tell the simulated drone.
    Drone(Command),
}

/// How fast the drone flies at full stick: m/s, climb m/s, yaw degrees/s.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Horizontal speed at full stick, m/s.
    pub speed_m_s: f64,
    /// Climb rate at full stick, m/s.
    pub climb_m_s: f64,
    /// Yaw rate at full stick, degrees/s.
    pub yaw_rate_deg_s: f64,
}

/// Battery percentage under which arming is refused.
const LOW_BATTERY_PCT: f64 = 15.0;
/// Within this of the take-off height, m, the climb is done.
const TAKEOFF_DONE_M: f64 = 0.1;
/// How long a setpoint stream must have run before PX4 takes OFFBOARD, s ("PX4
/// enables offboard control only after receiving the signal for more than a second").
const STREAM_BEFORE_OFFBOARD_S: f64 = 1.0;

/// The emulated flight controller.
#[derive(Debug)]
pub struct Controller {
    fw: Autopilot,
    limits: Limits,
    home: GeoFix,
    params: Params,
    streams: Streams,
    mode: Mode,
    armed: bool,
    /// When the vehicle armed or last touched down, for auto-disarm.
    idle_since: Option<f64>,
    /// Height above home to climb to, m, while a take-off is under way.
    takeoff_to: Option<f64>,
    /// When the current setpoint stream began, and its newest setpoint.
    stream: Option<(f64, f64)>,
    /// The setpoint being flown and when it came.
    flying: Option<(f64, Stick)>,
    /// Whether it has taken off since it armed.
    flown: bool,
    state: FlightState,
}

fn text(severity: MavSeverity, s: &str) -> Out {
    Out::Send(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity,
        text: s.into(),
    }))
}

fn ack(command: MavCmd, result: MavResult) -> Out {
    Out::Send(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result,
    }))
}

/// A command's parameters, from COMMAND_LONG or COMMAND_INT.
struct Cmd {
    command: MavCmd,
    p: [f32; 7],
}

impl Controller {
    /// A vehicle of firmware `fw` on the ground at `home`, disarmed, in its boot mode.
    pub fn new(fw: Autopilot, limits: Limits, home: GeoFix) -> Controller {
        Controller {
            fw,
            limits,
            home,
            params: Params::of(fw),
            streams: Streams::default(),
            mode: Mode::at_boot(fw),
            armed: false,
            idle_since: None,
            takeoff_to: None,
            stream: None,
            flying: None,
            flown: false,
            state: FlightState::Landed,
        }
    }

    /// The mode it is in.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Whether it is armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// A parameter's value.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.get(name)
    }

    fn refused(&self) -> MavResult {
        match self.fw {
            Autopilot::Px4 => MavResult::MAV_RESULT_DENIED,
            Autopilot::ArduPilot => MavResult::MAV_RESULT_FAILED,
        }
    }

    fn deny(&self, command: MavCmd, why: &str) -> Vec<Out> {
        vec![
            ack(command, self.refused()),
            text(MavSeverity::MAV_SEVERITY_CRITICAL, why),
        ]
    }

    fn on_ground(&self) -> bool {
        matches!(self.state, FlightState::Landed | FlightState::Emergency)
    }

    /// Takes one message from the ground station at time `now`.
    pub fn handle(&mut self, msg: &MavMessage, now: f64, tel: &Telemetry) -> Vec<Out> {
        self.state = tel.state;
        match msg {
            MavMessage::HEARTBEAT(_) => vec![Out::Drone(Command::KeepAlive)],
            MavMessage::COMMAND_LONG(c) => self.command(
                Cmd {
                    command: c.command,
                    p: [
                        c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                    ],
                },
                now,
                tel,
            ),
            MavMessage::COMMAND_INT(c) => self.command(
                Cmd {
                    command: c.command,
                    p: [
                        c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                    ],
                },
                now,
                tel,
            ),
            #[allow(deprecated)]
            MavMessage::SET_MODE(m) => {
                let mut out = self.set_mode(m.custom_mode, MavCmd::MAV_CMD_DO_SET_MODE, now);
                // SET_MODE has no acknowledgement of its own; the heartbeat tells.
                out.retain(|o| !matches!(o, Out::Send(MavMessage::COMMAND_ACK(_))));
                out
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => self.setpoint(sp, now, tel),
            MavMessage::PARAM_REQUEST_LIST(_) => self
                .params
                .all()
                .into_iter()
                .map(|v| Out::Send(MavMessage::PARAM_VALUE(v)))
                .collect(),
            MavMessage::PARAM_REQUEST_READ(r) => self
                .params
                .read(&name_of(&r.param_id[..]), r.param_index)
                .map(|v| vec![Out::Send(MavMessage::PARAM_VALUE(v))])
                .unwrap_or_default(),
            MavMessage::PARAM_SET(s) => {
                let name = name_of(&s.param_id[..]);
                match self.params.set(&name, s.param_value) {
                    Ok(v) => vec![Out::Send(MavMessage::PARAM_VALUE(v))],
                    // Unknown names get no answer, as on both firmwares.
                    Err(SetError::Unknown) => vec![],
                    Err(SetError::Invalid) => {
                        let now_value = self.params.read(&name, -1);
                        let mut out = vec![text(
                            MavSeverity::MAV_SEVERITY_WARNING,
                            &format!("{name}: value {} refused", s.param_value),
                        )];
                        out.extend(now_value.map(|v| Out::Send(MavMessage::PARAM_VALUE(v))));
                        out
                    }
                }
            }
            _ => vec![],
        }
    }

    /// What the autopilot does by itself by `now`: the take-off climb, the loss of the
    /// setpoint stream, auto-disarm.
    pub fn tick(&mut self, now: f64, tel: &Telemetry) -> Vec<Out> {
        let was = self.state;
        self.state = tel.state;
        let mut out = Vec::new();
        self.touchdown(was, now, &mut out);
        self.climb(tel, &mut out);
        self.setpoints_lapse(now, &mut out);
        self.auto_disarm(now, &mut out);
        out
    }

    /// Once down from the air (`was`): no climb or setpoint any more, the idle clock
    /// starts, and ArduCopter in LAND disarms at touchdown.
    fn touchdown(&mut self, was: FlightState, now: f64, out: &mut Vec<Out>) {
        let landed_now =
            self.on_ground() && !matches!(was, FlightState::Landed | FlightState::Emergency);
        if landed_now {
            self.takeoff_to = None;
            self.flying = None;
            self.idle_since = Some(now);
            if self.fw == Autopilot::ArduPilot && self.mode == Mode::Land && self.armed {
                self.armed = false;
                out.push(text(MavSeverity::MAV_SEVERITY_INFO, "Disarming motors"));
            }
        }
    }

    /// Disarms on the ground after the firmware's delay without a take-off.
    fn auto_disarm(&mut self, now: f64, out: &mut Vec<Out>) {
        if self.armed && self.on_ground() && self.takeoff_to.is_none() {
            let after = match self.fw {
                Autopilot::Px4 if self.flown => self.params.get("COM_DISARM_LAND").unwrap_or(2.0),
                Autopilot::Px4 => self.params.get("COM_DISARM_PRFLT").unwrap_or(10.0),
                Autopilot::ArduPilot => self.params.get("DISARM_DELAY").unwrap_or(10.0),
            };
            let since = *self.idle_since.get_or_insert(now);
            if after > 0.0 && now - since >= after {
                self.armed = false;
                out.push(text(
                    MavSeverity::MAV_SEVERITY_INFO,
                    "Disarmed on the ground",
                ));
            }
        }
    }

    /// The pilot on the vehicle's own radio switches it to Hold (LOITER on ArduCopter):
    /// the station's setpoints are no longer flown.
    pub fn pilot_hold(&mut self) -> Vec<Out> {
        if self.on_ground() {
            return vec![];
        }
        self.mode = Mode::Hold;
        self.flying = None;
        self.takeoff_to = None;
        tracing::info!("emulated pilot switched to Hold");
        vec![
            Out::Drone(Command::Stick(Stick::HOVER)),
            text(
                MavSeverity::MAV_SEVERITY_WARNING,
                match self.fw {
                    Autopilot::Px4 => "RC: pilot switched to Hold",
                    Autopilot::ArduPilot => "RC: pilot switched to LOITER",
                },
            ),
        ]
    }

    /// The telemetry due at `now`.
    pub fn stream(&mut self, now: f64, tel: &Telemetry) -> Vec<MavMessage> {
        self.streams
            .due(now)
            .into_iter()
            .filter_map(|id| self.message(id, tel))
            .collect()
    }
}
