//! The vehicle's other components, as the station finds them: a gimbal (its manager on
//! the autopilot, MAVLink gimbal protocol v2, its device a component of its own) and a
//! camera, from their heartbeats and information messages. Values that are not finite
//! are dropped.

use crate::drone::GimbalReport;
use crate::proto::mavlink::common::{MavMessage, MavType};
use nalgebra::{Quaternion, UnitQuaternion};
use std::time::Instant;

/// Times the station asks the autopilot for its gimbal manager's information before it
/// takes it that there is none (as MAVSDK does).
const MANAGER_ASKS: u8 = 3;

/// What the station has heard of the vehicle's gimbal and camera.
#[derive(Debug, Default)]
pub struct Components {
    /// The gimbal device's component id, from its heartbeat.
    pub gimbal_device: Option<u8>,
    /// The manager's pitch range, degrees (GIMBAL_MANAGER_INFORMATION).
    pub gimbal_range: Option<(f64, f64)>,
    /// The device's pitch and yaw in the vehicle's frame, degrees.
    pub gimbal_attitude: Option<(f64, f64)>,
    /// Who holds primary control (GIMBAL_MANAGER_STATUS).
    pub gimbal_primary: Option<(u8, u8)>,
    /// A camera's component id, from its heartbeat.
    pub camera: Option<u8>,
    /// When the device's attitude was last heard.
    pub gimbal_heard_at: Option<Instant>,
    asks: u8,
}

impl Components {
    /// A message from component `compid` of the vehicle's system (not the autopilot).
    pub fn hear_component(&mut self, compid: u8, msg: &MavMessage) {
        match msg {
            MavMessage::HEARTBEAT(hb) if hb.mavtype == MavType::MAV_TYPE_GIMBAL => {
                self.gimbal_device = Some(compid);
            }
            MavMessage::HEARTBEAT(hb) if hb.mavtype == MavType::MAV_TYPE_CAMERA => {
                self.camera = Some(compid);
            }
            MavMessage::GIMBAL_DEVICE_ATTITUDE_STATUS(a) if self.gimbal_device == Some(compid) => {
                let q = a.q.map(f64::from);
                if q.iter().all(|v| v.is_finite()) {
                    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
                    if q.norm() > 0.5 {
                        let (_, pitch, yaw) = UnitQuaternion::from_quaternion(q).euler_angles();
                        self.gimbal_attitude = Some((pitch.to_degrees(), yaw.to_degrees()));
                        self.gimbal_heard_at = Some(Instant::now());
                    }
                }
            }
            _ => {}
        }
    }

    /// A message from the autopilot that is its gimbal manager's; whether it was one.
    pub fn hear_manager(&mut self, msg: &MavMessage) -> bool {
        match msg {
            MavMessage::GIMBAL_MANAGER_INFORMATION(i) => {
                let (lo, hi) = (
                    i.pitch_min.to_degrees() as f64,
                    i.pitch_max.to_degrees() as f64,
                );
                // A pitch range is within a half turn either way; anything else is not
                // believed (and would overflow the angles sent back).
                if lo.is_finite() && hi.is_finite() && lo < hi && lo >= -180.0 && hi <= 180.0 {
                    self.gimbal_range = Some((lo, hi));
                }
                true
            }
            MavMessage::GIMBAL_MANAGER_STATUS(s) => {
                let p = (s.primary_control_sysid, s.primary_control_compid);
                self.gimbal_primary = (p != (0, 0)).then_some(p);
                true
            }
            _ => false,
        }
    }

    /// Whether to ask the autopilot for its gimbal manager's information now: a gimbal
    /// device is heard, the manager's range is not, and asks are left (one a call).
    pub fn manager_request_due(&mut self) -> bool {
        let due =
            self.gimbal_device.is_some() && self.gimbal_range.is_none() && self.asks < MANAGER_ASKS;
        if due {
            self.asks += 1;
        }
        due
    }

    /// The gimbal as the telemetry reports it, once its manager has answered; `station`
    /// is the station's own (system, component), to tell whether it holds control.
    pub fn gimbal(&self, station: (u8, u8)) -> Option<GimbalReport> {
        let (min, max) = self.gimbal_range?;
        Some(GimbalReport {
            pitch_deg: self.gimbal_attitude.map(|a| a.0),
            yaw_deg: self.gimbal_attitude.map(|a| a.1),
            pitch_min_deg: min,
            pitch_max_deg: max,
            ours: self.gimbal_primary == Some(station),
            controlled: self.gimbal_primary.is_some(),
            attitude_age_s: self.gimbal_heard_at.map(|t| t.elapsed().as_secs_f64()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink::common::*;

    #[test]
    fn a_gimbal_is_found_from_its_heartbeat_its_managers_information_and_its_attitude() {
        let mut c = Components::default();
        assert!(!c.manager_request_due(), "no device heard: nothing to ask");
        c.hear_component(
            154,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GIMBAL,
                ..Default::default()
            }),
        );
        assert!(c.manager_request_due());
        assert_eq!(c.gimbal((255, 190)), None, "not until the manager answers");
        c.hear_manager(&MavMessage::GIMBAL_MANAGER_INFORMATION(
            GIMBAL_MANAGER_INFORMATION_DATA {
                pitch_min: -90f32.to_radians(),
                pitch_max: 30f32.to_radians(),
                gimbal_device_id: 154,
                ..Default::default()
            },
        ));
        assert!(!c.manager_request_due(), "answered");
        let q = UnitQuaternion::from_euler_angles(0.0, (-30f64).to_radians(), 10f64.to_radians());
        c.hear_component(
            154,
            &MavMessage::GIMBAL_DEVICE_ATTITUDE_STATUS(GIMBAL_DEVICE_ATTITUDE_STATUS_DATA {
                q: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
                ..Default::default()
            }),
        );
        // Another component's attitude is not this gimbal's.
        c.hear_component(
            7,
            &MavMessage::GIMBAL_DEVICE_ATTITUDE_STATUS(GIMBAL_DEVICE_ATTITUDE_STATUS_DATA {
                q: [f32::NAN, 0.0, 0.0, 0.0],
                ..Default::default()
            }),
        );
        c.hear_manager(&MavMessage::GIMBAL_MANAGER_STATUS(
            GIMBAL_MANAGER_STATUS_DATA {
                primary_control_sysid: 255,
                primary_control_compid: 190,
                ..Default::default()
            },
        ));
        let g = c.gimbal((255, 190)).unwrap();
        assert!(
            (g.pitch_deg.unwrap() + 30.0).abs() < 1e-3 && (g.yaw_deg.unwrap() - 10.0).abs() < 1e-3
        );
        assert_eq!(
            (g.pitch_min_deg.round(), g.pitch_max_deg.round()),
            (-90.0, 30.0)
        );
        assert!(g.ours && g.controlled);
        assert!(g.attitude_age_s.is_some_and(|a| a < 1.0), "just heard");
        assert!(!c.gimbal((250, 1)).unwrap().ours);
    }

    #[test]
    fn the_manager_is_asked_three_times_at_most_and_a_camera_is_found() {
        let mut c = Components::default();
        c.hear_component(
            154,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GIMBAL,
                ..Default::default()
            }),
        );
        let asks = (0..10).filter(|_| c.manager_request_due()).count();
        assert_eq!(asks, 3);
        c.hear_component(
            100,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_CAMERA,
                ..Default::default()
            }),
        );
        assert_eq!(c.camera, Some(100));
    }
}
