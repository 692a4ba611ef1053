//! The emulated gimbal, as the MAVLink gimbal protocol (v2) has it: a gimbal manager on
//! the autopilot (component 1) and the gimbal device it drives, a component of its own
//! (MAV_COMP_ID_GIMBAL, 154) with its own heartbeat.
//!
//! - The manager answers MAV_CMD_REQUEST_MESSAGE for GIMBAL_MANAGER_INFORMATION (its
//!   device is component 154, pitch -90 to +30 degrees, yaw -180 to 180) and
//!   GIMBAL_MANAGER_STATUS, and sends the status at 5 Hz; the device answers for
//!   GIMBAL_DEVICE_INFORMATION and sends GIMBAL_DEVICE_ATTITUDE_STATUS at 10 Hz, yaw in
//!   the vehicle's frame.
//! - Control is the protocol's: MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE takes primary
//!   control (-2: the sender itself), releases it (-3), or leaves it (-1). While one
//!   ground station holds it, another's configure is denied and its angles are ignored
//!   (a command is answered DENIED), as the protocol's "control by whoever configured
//!   it" reads; with nobody in control, anyone may point it.
//! - MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW (degrees) and GIMBAL_MANAGER_SET_PITCHYAW or
//!   GIMBAL_MANAGER_SET_ATTITUDE (radians, a quaternion) set the angles, clamped to the
//!   range; the device turns toward them at its rate (a profile key), never jumps.

use crate::proto::mavlink::common::*;
use crate::sim::gimbal::{GimbalAxis, PITCH_RANGE_DEG};
use nalgebra::UnitQuaternion;

/// The gimbal device's component id (MAV_COMP_ID_GIMBAL).
pub const DEVICE: u8 = 154;
/// The gimbal manager's component: the autopilot's.
pub const MANAGER: u8 = 1;
/// Pitch range, degrees (positive up): the simulated gimbal's.
pub const PITCH_DEG: (f64, f64) = PITCH_RANGE_DEG;
/// Yaw range in the vehicle's frame, degrees.
pub const YAW_DEG: (f64, f64) = (-180.0, 180.0);
/// How fast the emulated gimbal turns, degrees a second, unless told otherwise.
pub const DEFAULT_RATE_DEG_S: f64 = crate::sim::gimbal::DEFAULT_RATE_DEG_S;
/// Seconds between two device attitude reports (10 Hz).
const ATTITUDE_EVERY_S: f64 = 0.1;
/// Seconds between two manager status reports (5 Hz).
const STATUS_EVERY_S: f64 = 0.2;
/// Seconds between two of the device's heartbeats.
const HEARTBEAT_EVERY_S: f64 = 1.0;

/// A sender or holder of control: (system, component).
pub type Address = (u8, u8);

/// A message to send and the component that sends it.
pub type FromComponent = (u8, MavMessage);

/// The gimbal: where it points, where it is asked to point, and who controls it.
#[derive(Debug, Clone)]
pub struct Gimbal {
    pitch: GimbalAxis,
    yaw: GimbalAxis,
    primary: Option<Address>,
    next: [f64; 3],
}

impl Gimbal {
    /// A gimbal at `pitch_deg` (positive up), turning at most `rate_deg_s`, under nobody's
    /// control.
    pub fn new(pitch_deg: f64, rate_deg_s: f64) -> Gimbal {
        Gimbal {
            pitch: GimbalAxis::new(pitch_deg, rate_deg_s, PITCH_DEG),
            yaw: GimbalAxis::new(0.0, rate_deg_s, YAW_DEG),
            primary: None,
            next: [0.0; 3],
        }
    }

    /// Pitch now, degrees, positive up.
    pub fn pitch_deg(&self) -> f64 {
        self.pitch.at()
    }

    /// Yaw now in the vehicle's frame, degrees, positive right.
    pub fn yaw_deg(&self) -> f64 {
        self.yaw.at()
    }

    /// Who holds primary control.
    pub fn primary(&self) -> Option<Address> {
        self.primary
    }

    /// Turns toward the target for `dt` seconds at the gimbal's rate.
    pub fn step(&mut self, dt: f64) {
        self.pitch.step(dt);
        self.yaw.step(dt);
    }

    /// Takes one message from `from`: the answers if it was the gimbal's, `None` if it is
    /// not for the gimbal (the autopilot takes it).
    pub fn handle(
        &mut self,
        from: Address,
        msg: &MavMessage,
        now: f64,
    ) -> Option<Vec<FromComponent>> {
        match msg {
            MavMessage::COMMAND_LONG(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command(from, c.command, p, c.target_component, now)
            }
            MavMessage::COMMAND_INT(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command(from, c.command, p, c.target_component, now)
            }
            MavMessage::GIMBAL_MANAGER_SET_PITCHYAW(m) if addressed(m.target_component) => {
                if self.may_point(from) {
                    self.point(
                        finite(m.pitch).map(f64::to_degrees),
                        finite(m.yaw).map(f64::to_degrees),
                    );
                }
                Some(Vec::new())
            }
            MavMessage::GIMBAL_MANAGER_SET_ATTITUDE(m) if addressed(m.target_component) => {
                if self.may_point(from) && m.q.iter().all(|v| v.is_finite()) {
                    let q = nalgebra::Quaternion::new(m.q[0], m.q[1], m.q[2], m.q[3]);
                    if q.norm() > 0.5 {
                        let (_, pitch, yaw) =
                            UnitQuaternion::from_quaternion(q.cast::<f64>()).euler_angles();
                        self.point(Some(pitch.to_degrees()), Some(yaw.to_degrees()));
                    }
                }
                Some(Vec::new())
            }
            _ => None,
        }
    }

    /// What is due at `now`: the device's heartbeat and attitude, the manager's status.
    pub fn stream(&mut self, now: f64) -> Vec<FromComponent> {
        let mut out = Vec::new();
        if self.due(0, HEARTBEAT_EVERY_S, now) {
            out.push((DEVICE, heartbeat()));
        }
        if self.due(1, ATTITUDE_EVERY_S, now) {
            out.push((DEVICE, self.attitude(now)));
        }
        if self.due(2, STATUS_EVERY_S, now) {
            out.push((MANAGER, self.status(now)));
        }
        out
    }

    /// Whether report `i`, sent `every` seconds, is due at `now` (then it is booked).
    fn due(&mut self, i: usize, every: f64, now: f64) -> bool {
        let is = now >= self.next[i];
        if is {
            self.next[i] = now + every;
        }
        is
    }

    fn may_point(&self, from: Address) -> bool {
        self.primary.is_none_or(|p| p == from)
    }

    fn point(&mut self, pitch_deg: Option<f64>, yaw_deg: Option<f64>) {
        if let Some(p) = pitch_deg {
            self.pitch.point(p);
        }
        if let Some(y) = yaw_deg {
            self.yaw.point(y);
        }
    }

    fn command(
        &mut self,
        from: Address,
        command: MavCmd,
        p: [f32; 7],
        target: u8,
        now: f64,
    ) -> Option<Vec<FromComponent>> {
        let answer = |by: u8, result: MavResult| (by, ack(command, result));
        match command {
            MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                let wanted = p[0] as u32;
                let (by, m) = match (target, wanted) {
                    (MANAGER | 0, 280) => (MANAGER, self.manager_information(now)),
                    (MANAGER | 0, 281) => (MANAGER, self.status(now)),
                    (DEVICE, 283) => (DEVICE, device_information(now)),
                    (DEVICE, 285) => (DEVICE, self.attitude(now)),
                    // The device is no manager: it says so for the manager's messages.
                    (DEVICE, _) => {
                        return Some(vec![answer(DEVICE, MavResult::MAV_RESULT_UNSUPPORTED)])
                    }
                    _ => return None,
                };
                Some(vec![answer(by, MavResult::MAV_RESULT_ACCEPTED), (by, m)])
            }
            MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE if addressed(target) => {
                let result = self.configure(from, p[0], p[1]);
                Some(vec![answer(MANAGER, result), (MANAGER, self.status(now))])
            }
            MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW if addressed(target) => {
                if !self.may_point(from) {
                    return Some(vec![answer(MANAGER, MavResult::MAV_RESULT_DENIED)]);
                }
                let deg = finite;
                self.point(deg(p[0]), deg(p[1]));
                Some(vec![answer(MANAGER, MavResult::MAV_RESULT_ACCEPTED)])
            }
            _ if target == DEVICE => Some(vec![answer(DEVICE, MavResult::MAV_RESULT_UNSUPPORTED)]),
            _ => None,
        }
    }

    /// MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE's primary control (param 1 the system, 2 the
    /// component): -1 leaves it, -2 takes it for the sender, -3 releases it, an id sets it.
    fn configure(&mut self, from: Address, sysid: f32, compid: f32) -> MavResult {
        let wanted = match sysid.round() as i32 {
            -1 => return MavResult::MAV_RESULT_ACCEPTED,
            -2 => Some(from),
            -3 => None,
            s if (0..=255).contains(&s) && (0.0..=255.0).contains(&compid) => {
                Some((s as u8, compid.round() as u8))
            }
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        match self.primary {
            // Held by someone else: neither taken over nor released by a stranger.
            Some(holder) if holder != from => MavResult::MAV_RESULT_DENIED,
            _ => {
                self.primary = wanted.filter(|a| *a != (0, 0));
                MavResult::MAV_RESULT_ACCEPTED
            }
        }
    }

    fn manager_information(&self, now: f64) -> MavMessage {
        let [pitch_min, pitch_max, yaw_min, yaw_max] = range_rad();
        MavMessage::GIMBAL_MANAGER_INFORMATION(GIMBAL_MANAGER_INFORMATION_DATA {
            time_boot_ms: ms(now),
            cap_flags: GimbalManagerCapFlags::GIMBAL_MANAGER_CAP_FLAGS_HAS_PITCH_AXIS
                | GimbalManagerCapFlags::GIMBAL_MANAGER_CAP_FLAGS_HAS_PITCH_LOCK
                | GimbalManagerCapFlags::GIMBAL_MANAGER_CAP_FLAGS_HAS_YAW_AXIS
                | GimbalManagerCapFlags::GIMBAL_MANAGER_CAP_FLAGS_HAS_YAW_FOLLOW,
            roll_min: 0.0,
            roll_max: 0.0,
            pitch_min,
            pitch_max,
            yaw_min,
            yaw_max,
            gimbal_device_id: DEVICE,
        })
    }

    fn status(&self, now: f64) -> MavMessage {
        let (s, c) = self.primary.unwrap_or((0, 0));
        MavMessage::GIMBAL_MANAGER_STATUS(GIMBAL_MANAGER_STATUS_DATA {
            time_boot_ms: ms(now),
            flags: GimbalManagerFlags::GIMBAL_MANAGER_FLAGS_YAW_IN_VEHICLE_FRAME,
            gimbal_device_id: DEVICE,
            primary_control_sysid: s,
            primary_control_compid: c,
            secondary_control_sysid: 0,
            secondary_control_compid: 0,
        })
    }

    fn attitude(&self, now: f64) -> MavMessage {
        let q = UnitQuaternion::from_euler_angles(
            0.0,
            self.pitch_deg().to_radians(),
            self.yaw_deg().to_radians(),
        );
        let q = q.cast::<f32>();
        MavMessage::GIMBAL_DEVICE_ATTITUDE_STATUS(GIMBAL_DEVICE_ATTITUDE_STATUS_DATA {
            time_boot_ms: ms(now),
            q: [q.w, q.i, q.j, q.k],
            angular_velocity_x: f32::NAN,
            angular_velocity_y: f32::NAN,
            angular_velocity_z: f32::NAN,
            failure_flags: GimbalDeviceErrorFlags::empty(),
            flags: GimbalDeviceFlags::GIMBAL_DEVICE_FLAGS_YAW_IN_VEHICLE_FRAME,
            target_system: 0,
            target_component: 0,
        })
    }
}

/// Whether a message for `component` is the manager's (or everyone's).
fn addressed(component: u8) -> bool {
    component == MANAGER || component == 0
}

/// Pitch min and max, yaw min and max, radians, as the information messages give them.
fn range_rad() -> [f32; 4] {
    [PITCH_DEG.0, PITCH_DEG.1, YAW_DEG.0, YAW_DEG.1].map(|d| (d as f32).to_radians())
}

fn finite(v: f32) -> Option<f64> {
    v.is_finite().then_some(v as f64)
}

fn ms(now: f64) -> u32 {
    (now.max(0.0) * 1000.0) as u32
}

fn ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result })
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GIMBAL,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn device_information(now: f64) -> MavMessage {
    let [pitch_min, pitch_max, yaw_min, yaw_max] = range_rad();
    MavMessage::GIMBAL_DEVICE_INFORMATION(GIMBAL_DEVICE_INFORMATION_DATA {
        uid: 0x5eed_9154,
        time_boot_ms: ms(now),
        firmware_version: 1,
        hardware_version: 1,
        roll_min: 0.0,
        roll_max: 0.0,
        pitch_min,
        pitch_max,
        yaw_min,
        yaw_max,
        cap_flags: GimbalDeviceCapFlagsU16::GIMBAL_DEVICE_CAP_FLAGS_HAS_PITCH_AXIS
            | GimbalDeviceCapFlagsU16::GIMBAL_DEVICE_CAP_FLAGS_HAS_PITCH_LOCK
            | GimbalDeviceCapFlagsU16::GIMBAL_DEVICE_CAP_FLAGS_HAS_YAW_AXIS
            | GimbalDeviceCapFlagsU16::GIMBAL_DEVICE_CAP_FLAGS_HAS_YAW_FOLLOW,
        custom_cap_flags: 0,
        vendor_name: "skyframe".into(),
        model_name: "emulated gimbal".into(),
        custom_name: "".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const STATION: Address = (255, 190);
    const STRANGER: Address = (250, 1);

    fn configure(g: &mut Gimbal, from: Address, sysid: f32) -> MavResult {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE,
            param1: sysid,
            param2: if sysid == -2.0 { -2.0 } else { 190.0 },
            param3: -1.0,
            param4: -1.0,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        result(&g.handle(from, &msg, 1.0).unwrap())
    }

    fn pitchyaw(g: &mut Gimbal, from: Address, pitch: f32, yaw: f32) -> MavResult {
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
            param1: pitch,
            param2: yaw,
            param3: f32::NAN,
            param4: f32::NAN,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        result(&g.handle(from, &msg, 1.0).unwrap())
    }

    fn result(out: &[FromComponent]) -> MavResult {
        out.iter()
            .find_map(|(_, m)| match m {
                MavMessage::COMMAND_ACK(a) => Some(a.result),
                _ => None,
            })
            .expect("an ack")
    }

    #[test]
    fn it_turns_toward_the_angles_at_its_rate_within_its_range() {
        let mut g = Gimbal::new(-10.0, 60.0);
        assert_eq!(
            pitchyaw(&mut g, STATION, -120.0, 20.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        g.step(0.5);
        assert!((g.pitch_deg() - -40.0).abs() < 1e-9 && (g.yaw_deg() - 20.0).abs() < 1e-9);
        g.step(5.0);
        assert_eq!(g.pitch_deg(), PITCH_DEG.0, "clamped to -90");
        // NaN leaves an axis as it is.
        pitchyaw(&mut g, STATION, f32::NAN, -30.0);
        g.step(5.0);
        assert_eq!((g.pitch_deg(), g.yaw_deg()), (-90.0, -30.0));
    }

    #[test]
    fn whoever_configured_it_controls_it_and_a_stranger_is_denied() {
        let mut g = Gimbal::new(0.0, 90.0);
        assert_eq!(
            configure(&mut g, STATION, -2.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(g.primary(), Some(STATION));
        assert_eq!(
            configure(&mut g, STRANGER, -2.0),
            MavResult::MAV_RESULT_DENIED
        );
        assert_eq!(
            configure(&mut g, STRANGER, -3.0),
            MavResult::MAV_RESULT_DENIED
        );
        assert_eq!(
            pitchyaw(&mut g, STRANGER, -45.0, 0.0),
            MavResult::MAV_RESULT_DENIED
        );
        let set = MavMessage::GIMBAL_MANAGER_SET_PITCHYAW(GIMBAL_MANAGER_SET_PITCHYAW_DATA {
            pitch: -0.5,
            yaw: f32::NAN,
            target_component: 1,
            ..Default::default()
        });
        g.handle(STRANGER, &set, 1.0);
        g.step(10.0);
        assert_eq!(g.pitch_deg(), 0.0, "a stranger's angles are ignored");
        g.handle(STATION, &set, 1.0);
        g.step(10.0);
        assert!((g.pitch_deg() - (-0.5f32).to_degrees() as f64).abs() < 1e-4);
        // Released by its holder, it is anyone's.
        assert_eq!(
            configure(&mut g, STATION, -3.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
        assert_eq!(g.primary(), None);
        assert_eq!(
            configure(&mut g, STRANGER, -2.0),
            MavResult::MAV_RESULT_ACCEPTED
        );
    }

    #[test]
    fn the_attitude_reads_back_as_the_angles_and_streams_at_10_hz() {
        let mut g = Gimbal::new(-30.0, 90.0);
        let mut attitudes = 0;
        let mut statuses = 0;
        for i in 0..100 {
            for (by, m) in g.stream(i as f64 * 0.01) {
                match m {
                    MavMessage::GIMBAL_DEVICE_ATTITUDE_STATUS(a) => {
                        assert_eq!(by, DEVICE);
                        attitudes += 1;
                        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                            a.q[0] as f64,
                            a.q[1] as f64,
                            a.q[2] as f64,
                            a.q[3] as f64,
                        ));
                        let (_, pitch, _) = q.euler_angles();
                        assert!((pitch.to_degrees() + 30.0).abs() < 1e-3);
                    }
                    MavMessage::GIMBAL_MANAGER_STATUS(_) => {
                        assert_eq!(by, MANAGER);
                        statuses += 1;
                    }
                    _ => {}
                }
            }
        }
        assert_eq!((attitudes, statuses), (10, 5), "one second");
    }

    #[test]
    fn the_manager_and_the_device_answer_for_their_own_messages_only() {
        let mut g = Gimbal::new(0.0, 90.0);
        let ask = |target: u8, id: f32| {
            MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
                param1: id,
                target_system: 1,
                target_component: target,
                ..Default::default()
            })
        };
        let out = g.handle(STATION, &ask(1, 280.0), 0.0).unwrap();
        assert!(
            matches!(&out[1], (MANAGER, MavMessage::GIMBAL_MANAGER_INFORMATION(i)) if i.gimbal_device_id == DEVICE)
        );
        let out = g.handle(STATION, &ask(DEVICE, 283.0), 0.0).unwrap();
        assert!(matches!(
            &out[1],
            (DEVICE, MavMessage::GIMBAL_DEVICE_INFORMATION(_))
        ));
        let out = g.handle(STATION, &ask(DEVICE, 280.0), 0.0).unwrap();
        assert_eq!(result(&out), MavResult::MAV_RESULT_UNSUPPORTED);
        // The autopilot's own requests are not the gimbal's.
        assert!(g.handle(STATION, &ask(1, 148.0), 0.0).is_none());
        assert!(g
            .handle(STATION, &MavMessage::HEARTBEAT(Default::default()), 0.0)
            .is_none());
    }
}
