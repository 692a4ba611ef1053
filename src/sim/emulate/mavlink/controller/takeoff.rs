//! Taking off: the height each firmware climbs to, and when it may.

use super::{ack, text, Controller, Out, TAKEOFF_DONE_M};
use crate::drone::{FlightState, Stick, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::Autopilot;
use crate::sim::emulate::mavlink::modes::Mode;
use crate::sim::emulate::Command;

impl Controller {
    /// The take-off height above home, m, that param 7 asks for, else the parameter's.
    pub(super) fn takeoff_height(&self, param7: Option<f32>) -> Option<f64> {
        match self.fw {
            Autopilot::Px4 => {
                let default = self.params.get("MIS_TAKEOFF_ALT").unwrap_or(2.5);
                // PX4 reads param 7 as AMSL; one at or under home means the default.
                Some(match param7.filter(|a| a.is_finite()) {
                    Some(amsl) if amsl as f64 > self.home.alt_m + 0.5 => {
                        amsl as f64 - self.home.alt_m
                    }
                    _ => default,
                })
            }
            Autopilot::ArduPilot => {
                let pilot = self.params.get("PILOT_TKOFF_ALT").unwrap_or(0.0) / 100.0;
                match param7.filter(|a| a.is_finite() && *a > 0.0) {
                    Some(rel) => Some(rel as f64),
                    None if pilot > 0.0 => Some(pilot),
                    None => None,
                }
            }
        }
    }

    pub(super) fn takeoff(&mut self, param7: f32, tel: &Telemetry) -> Vec<Out> {
        let cmd = MavCmd::MAV_CMD_NAV_TAKEOFF;
        self.state = tel.state;
        if !self.armed {
            return self.deny(
                cmd,
                match self.fw {
                    Autopilot::Px4 => "Takeoff denied: disarmed",
                    Autopilot::ArduPilot => "Takeoff: not armed",
                },
            );
        }
        if !self.on_ground() {
            return self.deny(cmd, "Takeoff denied: already flying");
        }
        if self.fw == Autopilot::ArduPilot && self.mode != Mode::External {
            return self.deny(cmd, "Takeoff: mode not GUIDED");
        }
        let Some(height) = self.takeoff_height(Some(param7)) else {
            return self.deny(cmd, "Takeoff: no altitude given");
        };
        let mut out = vec![ack(cmd, MavResult::MAV_RESULT_ACCEPTED)];
        out.extend(self.start_takeoff(Some(height)));
        out
    }

    pub(super) fn start_takeoff(&mut self, height: Option<f64>) -> Vec<Out> {
        let h = height.or_else(|| self.takeoff_height(None)).unwrap_or(2.5);
        self.takeoff_to = Some(h.clamp(0.5, 100.0));
        self.idle_since = None;
        self.flown = true;
        if self.fw == Autopilot::Px4 {
            self.mode = Mode::Takeoff;
        }
        vec![Out::Drone(Command::TakeOff)]
    }

    /// The take-off climb toward its height; at it, a hover (and PX4 holds).
    pub(super) fn climb(&mut self, tel: &Telemetry, out: &mut Vec<Out>) {
        if let Some(h) = self.takeoff_to {
            if tel.state == FlightState::Flying {
                let err = h - tel.altitude;
                if err.abs() < TAKEOFF_DONE_M {
                    self.takeoff_to = None;
                    out.push(Out::Drone(Command::Stick(Stick::HOVER)));
                    if self.fw == Autopilot::Px4 {
                        self.mode = Mode::Hold;
                        out.push(text(
                            MavSeverity::MAV_SEVERITY_INFO,
                            "Takeoff complete: holding",
                        ));
                    }
                } else {
                    let climb = (1.5 * err).clamp(-self.limits.climb_m_s, self.limits.climb_m_s);
                    out.push(Out::Drone(Command::Stick(Stick {
                        throttle: climb / self.limits.climb_m_s,
                        ..Stick::HOVER
                    })));
                }
            }
        }
    }
}
