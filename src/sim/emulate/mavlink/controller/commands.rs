//! The commands a ground station sends the emulated autopilot (COMMAND_LONG and
//! COMMAND_INT): arming and disarming, modes, landing, and the requests for messages.

use super::{ack, text, Cmd, Controller, Out, LOW_BATTERY_PCT};
use crate::drone::{Stick, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::{Autopilot, FORCE_DISARM};
use crate::sim::emulate::mavlink::modes::Mode;
use crate::sim::emulate::mavlink::streams::IntervalResult;
use crate::sim::emulate::Command;

impl Controller {
    pub(super) fn command(&mut self, c: Cmd, now: f64, tel: &Telemetry) -> Vec<Out> {
        let cmd = c.command;
        match cmd {
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                if c.p[0] >= 0.5 {
                    self.arm(now, tel)
                } else {
                    self.disarm(c.p[1] == FORCE_DISARM)
                }
            }
            MavCmd::MAV_CMD_DO_SET_MODE => {
                let custom = Mode::requested(self.fw, c.p[1], c.p[2]);
                self.set_mode(custom, cmd, now)
            }
            MavCmd::MAV_CMD_NAV_TAKEOFF => self.takeoff(c.p[6], tel),
            MavCmd::MAV_CMD_NAV_LAND => {
                if self.on_ground() {
                    return self.deny(cmd, "Land: already on the ground");
                }
                self.mode = Mode::Land;
                self.takeoff_to = None;
                self.flying = None;
                vec![
                    ack(cmd, MavResult::MAV_RESULT_ACCEPTED),
                    Out::Drone(Command::Land),
                ]
            }
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => {
                let result = match self.streams.set_interval(c.p[0] as u32, c.p[1]) {
                    IntervalResult::Accepted => MavResult::MAV_RESULT_ACCEPTED,
                    IntervalResult::Unsupported => MavResult::MAV_RESULT_UNSUPPORTED,
                };
                vec![ack(cmd, result)]
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                let wanted = c.p[0] as u32;
                match self.message(wanted, tel) {
                    Some(m) => vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED), Out::Send(m)],
                    None => vec![ack(cmd, MavResult::MAV_RESULT_UNSUPPORTED)],
                }
            }
            #[allow(deprecated)]
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => vec![
                ack(cmd, MavResult::MAV_RESULT_ACCEPTED),
                Out::Send(self.version()),
            ],
            #[allow(deprecated)]
            MavCmd::MAV_CMD_GET_HOME_POSITION => vec![
                ack(cmd, MavResult::MAV_RESULT_ACCEPTED),
                Out::Send(self.home_position()),
            ],
            other => vec![ack(other, MavResult::MAV_RESULT_UNSUPPORTED)],
        }
    }

    pub(super) fn arm(&mut self, now: f64, tel: &Telemetry) -> Vec<Out> {
        let cmd = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        if self.armed {
            return vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED)];
        }
        if !self.on_ground() {
            return self.deny(cmd, "Arming denied: not landed");
        }
        if tel.battery < LOW_BATTERY_PCT {
            return self.deny(
                cmd,
                match self.fw {
                    Autopilot::Px4 => "Arming denied: low battery",
                    Autopilot::ArduPilot => "PreArm: Battery below minimum arming capacity",
                },
            );
        }
        match (self.fw, self.mode) {
            (Autopilot::ArduPilot, Mode::Land) => {
                return self.deny(cmd, "Arm: Mode not armable");
            }
            (Autopilot::Px4, Mode::External) if !self.streaming(now) => {
                return self.deny(cmd, "Arming denied: no offboard setpoints");
            }
            _ => {}
        }
        self.armed = true;
        self.flown = false;
        self.idle_since = Some(now);
        // Home is the ground under where it armed.
        let p = tel.position.unwrap_or([0.0; 3]);
        self.home = crate::sim::emulate::mavlink::geo_of([p[0], p[1], 0.0]);
        let mut out = vec![
            ack(cmd, MavResult::MAV_RESULT_ACCEPTED),
            text(
                MavSeverity::MAV_SEVERITY_INFO,
                match self.fw {
                    Autopilot::Px4 => "Armed by external command",
                    Autopilot::ArduPilot => "Arming motors",
                },
            ),
            Out::Send(self.home_position()),
        ];
        if self.mode == Mode::Takeoff {
            // PX4 armed in AUTO.TAKEOFF takes off at once.
            out.extend(self.start_takeoff(None));
        }
        out
    }

    pub(super) fn disarm(&mut self, force: bool) -> Vec<Out> {
        let cmd = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        if !self.on_ground() && !force {
            return self.deny(cmd, "Disarming denied: not landed");
        }
        let mut out = vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED)];
        if self.armed {
            out.push(text(
                MavSeverity::MAV_SEVERITY_INFO,
                "Disarmed by external command",
            ));
        }
        self.armed = false;
        self.takeoff_to = None;
        self.flying = None;
        if force && !self.on_ground() {
            out.push(Out::Drone(Command::Emergency));
        }
        out
    }

    pub(super) fn set_mode(&mut self, custom: u32, cmd: MavCmd, now: f64) -> Vec<Out> {
        tracing::info!("mode requested: custom mode {custom:#x}");
        let Some(mode) = Mode::of(self.fw, custom) else {
            return self.deny(cmd, "Mode change denied: mode not available");
        };
        if mode == self.mode {
            return vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED)];
        }
        if self.fw == Autopilot::Px4 && mode == Mode::External && !self.streaming(now) {
            return self.deny(cmd, "Switching to Offboard is currently not available");
        }
        let mut out = vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED)];
        let leaving_takeoff = self.mode == Mode::Takeoff;
        self.mode = mode;
        match mode {
            Mode::Land if !self.on_ground() => {
                self.takeoff_to = None;
                out.push(Out::Drone(Command::Land));
            }
            Mode::Takeoff if self.armed && self.on_ground() => {
                out.extend(self.start_takeoff(None));
            }
            Mode::External => {}
            _ => {
                if leaving_takeoff {
                    self.takeoff_to = None;
                }
                self.flying = None;
                if !self.on_ground() {
                    out.push(Out::Drone(Command::Stick(Stick::HOVER)));
                }
            }
        }
        out
    }
}
