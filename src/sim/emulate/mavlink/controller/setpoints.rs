//! Velocity setpoints (SET_POSITION_TARGET_LOCAL_NED): the stream PX4 wants before
//! OFFBOARD, and the stick each setpoint flies.

use super::{text, Controller, Out, STREAM_BEFORE_OFFBOARD_S};
use crate::drone::{Stick, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::Autopilot;
use crate::sim::emulate::mavlink::modes::Mode;
use crate::sim::emulate::Command;

impl Controller {
    pub(super) fn loss_s(&self) -> f64 {
        self.params.get("COM_OF_LOSS_T").unwrap_or(0.5)
    }

    /// Whether a setpoint stream is coming: unbroken (no gap over the offboard loss
    /// time) for more than a second, the newest within that loss time.
    pub(super) fn streaming(&self, now: f64) -> bool {
        self.stream.is_some_and(|(since, last)| {
            now - since > STREAM_BEFORE_OFFBOARD_S && now - last <= self.loss_s()
        })
    }

    pub(super) fn setpoint(
        &mut self,
        sp: &SET_POSITION_TARGET_LOCAL_NED_DATA,
        now: f64,
        tel: &Telemetry,
    ) -> Vec<Out> {
        let mask = sp.type_mask.bits();
        // Velocity used (bits 3-5 clear), position ignored (bits 0-2 set).
        if mask & 0b111 != 0b111 || mask & 0b111_000 != 0 {
            return vec![];
        }
        let v = [sp.vx, sp.vy, sp.vz].map(|x| x as f64);
        if v.iter().any(|x| !x.is_finite()) {
            return vec![];
        }
        let yaw_rate = if mask & 0x800 == 0 && sp.yaw_rate.is_finite() {
            sp.yaw_rate as f64
        } else {
            0.0
        };
        #[allow(deprecated)]
        let (forward, right) = match sp.coordinate_frame {
            MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_FRD => (v[0], v[1]),
            MavFrame::MAV_FRAME_LOCAL_NED => {
                let (s, c) = tel.yaw_deg.to_radians().sin_cos();
                (v[0] * c + v[1] * s, -v[0] * s + v[1] * c)
            }
            _ => return vec![],
        };
        let loss = self.loss_s();
        self.stream = Some(match self.stream {
            Some((since, last)) if now - last <= loss => (since, now),
            _ => (now, now),
        });
        if self.mode != Mode::External || self.takeoff_to.is_some() || self.on_ground() {
            return vec![];
        }
        let l = self.limits;
        let k = |x: f64, full: f64| (x / full).clamp(-1.0, 1.0);
        let stick = Stick {
            pitch: k(forward, l.speed_m_s),
            roll: k(right, l.speed_m_s),
            throttle: k(-v[2], l.climb_m_s),
            yaw: k(yaw_rate.to_degrees(), l.yaw_rate_deg_s),
        };
        self.flying = Some((now, stick));
        vec![Out::Drone(Command::Stick(stick))]
    }

    /// Setpoints that stopped coming: PX4 leaves OFFBOARD for Hold after
    /// COM_OF_LOSS_T, ArduCopter hovers in GUIDED after GUID_TIMEOUT.
    pub(super) fn setpoints_lapse(&mut self, now: f64, out: &mut Vec<Out>) {
        if let Some((at, _)) = self.flying {
            match self.fw {
                Autopilot::Px4 => {
                    if now - at > self.loss_s() && self.mode == Mode::External {
                        self.mode = Mode::Hold;
                        self.flying = None;
                        out.push(Out::Drone(Command::Stick(Stick::HOVER)));
                        out.push(text(
                            MavSeverity::MAV_SEVERITY_WARNING,
                            "Failsafe: offboard setpoints lost, holding",
                        ));
                    }
                }
                Autopilot::ArduPilot => {
                    let timeout = self.params.get("GUID_TIMEOUT").unwrap_or(3.0);
                    if now - at > timeout {
                        self.flying = None;
                        out.push(Out::Drone(Command::Stick(Stick::HOVER)));
                    }
                }
            }
        }
    }
}
