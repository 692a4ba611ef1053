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

use super::modes::Mode;
use super::params::{name_of, Params, SetError};
use super::streams::{id, IntervalResult, Streams};
use crate::drone::{FlightState, GeoFix, Stick, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::{Autopilot, FORCE_DISARM};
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

    fn command(&mut self, c: Cmd, now: f64, tel: &Telemetry) -> Vec<Out> {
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

    fn arm(&mut self, now: f64, tel: &Telemetry) -> Vec<Out> {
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
        self.home = super::geo_of([p[0], p[1], 0.0]);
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

    fn disarm(&mut self, force: bool) -> Vec<Out> {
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

    /// The take-off height above home, m, that param 7 asks for, else the parameter's.
    fn takeoff_height(&self, param7: Option<f32>) -> Option<f64> {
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

    fn takeoff(&mut self, param7: f32, tel: &Telemetry) -> Vec<Out> {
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

    fn start_takeoff(&mut self, height: Option<f64>) -> Vec<Out> {
        let h = height.or_else(|| self.takeoff_height(None)).unwrap_or(2.5);
        self.takeoff_to = Some(h.clamp(0.5, 100.0));
        self.idle_since = None;
        self.flown = true;
        if self.fw == Autopilot::Px4 {
            self.mode = Mode::Takeoff;
        }
        vec![Out::Drone(Command::TakeOff)]
    }

    fn loss_s(&self) -> f64 {
        self.params.get("COM_OF_LOSS_T").unwrap_or(0.5)
    }

    /// Whether a setpoint stream is coming: unbroken (no gap over the offboard loss
    /// time) for more than a second, the newest within that loss time.
    fn streaming(&self, now: f64) -> bool {
        self.stream.is_some_and(|(since, last)| {
            now - since > STREAM_BEFORE_OFFBOARD_S && now - last <= self.loss_s()
        })
    }

    fn set_mode(&mut self, custom: u32, cmd: MavCmd, now: f64) -> Vec<Out> {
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

    fn setpoint(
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

    /// What the autopilot does by itself by `now`: the take-off climb, the loss of the
    /// setpoint stream, auto-disarm.
    pub fn tick(&mut self, now: f64, tel: &Telemetry) -> Vec<Out> {
        let was = self.state;
        self.state = tel.state;
        let mut out = Vec::new();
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
        out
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

    /// One message, as streamed or as REQUEST_MESSAGE asks for it.
    pub fn message(&self, which: u32, tel: &Telemetry) -> Option<MavMessage> {
        let ms = (tel.t * 1000.0) as u32;
        let p = tel.position.unwrap_or([0.0, 0.0, tel.altitude]);
        let v = tel.velocity;
        Some(match which {
            id::HEARTBEAT => MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: self.mode.custom(self.fw),
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: self.fw.mav(),
                base_mode: self.mode.base_mode(self.armed),
                system_status: if self.armed {
                    MavState::MAV_STATE_ACTIVE
                } else {
                    MavState::MAV_STATE_STANDBY
                },
                mavlink_version: 3,
            }),
            id::SYS_STATUS => {
                let sensors = MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_GYRO
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_ACCEL
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_3D_MAG
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS
                    | MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_BATTERY;
                MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                    onboard_control_sensors_present: sensors,
                    onboard_control_sensors_enabled: sensors,
                    onboard_control_sensors_health: sensors,
                    voltage_battery: battery_mv(tel.battery),
                    current_battery: -1,
                    battery_remaining: battery_pct(tel.battery),
                    ..Default::default()
                })
            }
            id::BATTERY_STATUS => {
                let mut voltages = [u16::MAX; 10];
                voltages[0] = battery_mv(tel.battery);
                MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                    current_consumed: -1,
                    energy_consumed: -1,
                    temperature: i16::MAX,
                    voltages,
                    current_battery: -1,
                    id: 0,
                    battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
                    mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
                    battery_remaining: battery_pct(tel.battery),
                })
            }
            id::ATTITUDE => MavMessage::ATTITUDE(ATTITUDE_DATA {
                time_boot_ms: ms,
                roll: tel.roll_deg.to_radians() as f32,
                // MAVLink's pitch is nose-up positive; the simulator's nose-down.
                pitch: (-tel.pitch_deg).to_radians() as f32,
                yaw: wrap_pi(tel.yaw_deg.to_radians()) as f32,
                ..Default::default()
            }),
            id::LOCAL_POSITION_NED => MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: ms,
                x: p[1] as f32,
                y: p[0] as f32,
                z: -p[2] as f32,
                vx: v[1] as f32,
                vy: v[0] as f32,
                vz: -v[2] as f32,
            }),
            id::GLOBAL_POSITION_INT => {
                let fix = super::geo_of(p);
                MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms: ms,
                    lat: (fix.lat_deg * 1e7).round() as i32,
                    lon: (fix.lon_deg * 1e7).round() as i32,
                    alt: (fix.alt_m * 1000.0).round() as i32,
                    relative_alt: ((fix.alt_m - self.home.alt_m) * 1000.0).round() as i32,
                    vx: (v[1] * 100.0) as i16,
                    vy: (v[0] * 100.0) as i16,
                    vz: (-v[2] * 100.0) as i16,
                    hdg: (tel.yaw_deg.rem_euclid(360.0) * 100.0) as u16,
                })
            }
            id::VFR_HUD => {
                let ground = v[0].hypot(v[1]);
                MavMessage::VFR_HUD(VFR_HUD_DATA {
                    airspeed: ground as f32,
                    groundspeed: ground as f32,
                    alt: super::geo_of(p).alt_m as f32,
                    climb: v[2] as f32,
                    heading: tel.yaw_deg.rem_euclid(360.0) as i16,
                    throttle: if self.on_ground() { 0 } else { 50 },
                })
            }
            id::EXTENDED_SYS_STATE => MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                vtol_state: MavVtolState::MAV_VTOL_STATE_MC,
                landed_state: match tel.state {
                    FlightState::Landed | FlightState::Emergency => {
                        MavLandedState::MAV_LANDED_STATE_ON_GROUND
                    }
                    FlightState::TakingOff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
                    FlightState::Flying if self.takeoff_to.is_some() => {
                        MavLandedState::MAV_LANDED_STATE_TAKEOFF
                    }
                    FlightState::Flying => MavLandedState::MAV_LANDED_STATE_IN_AIR,
                    FlightState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
                },
            }),
            id::HOME_POSITION => self.home_position(),
            id::AUTOPILOT_VERSION => self.version(),
            _ => return None,
        })
    }

    fn home_position(&self) -> MavMessage {
        MavMessage::HOME_POSITION(HOME_POSITION_DATA {
            latitude: (self.home.lat_deg * 1e7).round() as i32,
            longitude: (self.home.lon_deg * 1e7).round() as i32,
            altitude: (self.home.alt_m * 1000.0).round() as i32,
            q: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        })
    }

    fn version(&self) -> MavMessage {
        let caps = MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | match self.fw {
                Autopilot::Px4 => {
                    MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                }
                Autopilot::ArduPilot => {
                    MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                }
            };
        // Major.minor.patch and FIRMWARE_VERSION_TYPE_OFFICIAL (255): PX4 1.15.0,
        // ArduCopter 4.5.0.
        let (major, minor) = match self.fw {
            Autopilot::Px4 => (1, 15),
            Autopilot::ArduPilot => (4, 5),
        };
        MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
            capabilities: caps,
            uid: 0x5eed_0001,
            flight_sw_version: (major << 24) | (minor << 16) | 255,
            ..Default::default()
        })
    }
}

/// The battery voltage of a 4-cell pack at `pct` percent, mV.
fn battery_mv(pct: f64) -> u16 {
    (14_000.0 + pct.clamp(0.0, 100.0) * 28.0) as u16
}

fn battery_pct(pct: f64) -> i8 {
    pct.round().clamp(0.0, 100.0) as i8
}

fn wrap_pi(a: f64) -> f64 {
    let a = a.rem_euclid(2.0 * std::f64::consts::PI);
    if a > std::f64::consts::PI {
        a - 2.0 * std::f64::consts::PI
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: Limits = Limits {
        speed_m_s: 5.0,
        climb_m_s: 1.0,
        yaw_rate_deg_s: 90.0,
    };

    fn tel(state: FlightState, altitude: f64, battery: f64) -> Telemetry {
        Telemetry {
            state,
            altitude,
            battery,
            position: Some([0.0, 0.0, altitude]),
            ..super::super::idle_telemetry()
        }
    }

    fn long(command: MavCmd, p: [f32; 7]) -> MavMessage {
        crate::proto::mavlink::command_long(command, p, (1, 1), 0)
    }

    fn result_of(out: &[Out], command: MavCmd) -> Option<MavResult> {
        out.iter().find_map(|o| match o {
            Out::Send(MavMessage::COMMAND_ACK(a)) if a.command == command => Some(a.result),
            _ => None,
        })
    }

    fn said(out: &[Out]) -> Vec<String> {
        out.iter()
            .filter_map(|o| match o {
                Out::Send(MavMessage::STATUSTEXT(t)) => Some(params::name_of(&t.text[..])),
                _ => None,
            })
            .collect()
    }

    fn drone(out: &[Out]) -> Vec<Command> {
        out.iter()
            .filter_map(|o| match o {
                Out::Drone(c) => Some(c.clone()),
                _ => None,
            })
            .collect()
    }

    fn setpoint(vx: f32) -> MavMessage {
        #[allow(deprecated)]
        let frame = MavFrame::MAV_FRAME_BODY_NED;
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            vx,
            type_mask: crate::proto::mavlink::velocity_mask(),
            coordinate_frame: frame,
            ..Default::default()
        })
    }

    const ARM: [f32; 7] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    use super::super::params;

    fn offboard() -> MavMessage {
        long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    #[test]
    fn px4_offboard_wants_a_setpoint_stream_first_and_falls_to_hold_when_it_stops() {
        let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        let air = tel(FlightState::Flying, 2.5, 90.0);
        assert_eq!(
            result_of(
                &c.handle(
                    &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
                    0.0,
                    &ground
                ),
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM
            ),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        let out = c.handle(&offboard(), 1.0, &air);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        assert!(said(&out)[0].contains("Offboard"), "{:?}", said(&out));
        assert_eq!(c.mode(), Mode::Hold);
        // A stream at 10 Hz, not flown outside OFFBOARD; after 0.5 s of it OFFBOARD is
        // still refused, after more than a second it is taken.
        for i in 0..=5 {
            let out = c.handle(&setpoint(2.5), 1.0 + 0.1 * i as f64, &air);
            assert!(drone(&out).is_empty());
        }
        let out = c.handle(&offboard(), 1.55, &air);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        for i in 6..=12 {
            c.handle(&setpoint(2.5), 1.0 + 0.1 * i as f64, &air);
        }
        let out = c.handle(&offboard(), 2.25, &air);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(c.mode(), Mode::External);
        let out = c.handle(&setpoint(2.5), 2.3, &air);
        match drone(&out).as_slice() {
            [Command::Stick(s)] => assert!((s.pitch - 0.5).abs() < 1e-6, "{s:?}"),
            other => panic!("{other:?}"),
        }
        // 0.4 s without a setpoint is within COM_OF_LOSS_T; 0.6 s is not.
        assert!(c.tick(2.7, &air).is_empty());
        assert_eq!(c.mode(), Mode::External);
        let out = c.tick(2.9, &air);
        assert_eq!(c.mode(), Mode::Hold);
        assert_eq!(drone(&out), vec![Command::Stick(Stick::HOVER)]);
        assert!(
            said(&out)[0].contains("offboard setpoints lost"),
            "{:?}",
            said(&out)
        );
        assert!(c.armed(), "it holds, armed");
    }

    #[test]
    fn px4_takes_off_from_any_mode_to_mis_takeoff_alt_then_holds() {
        let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        let posctl = long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        c.handle(&posctl, 0.0, &ground);
        assert_eq!(c.mode(), Mode::Position);
        let up = long(
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN],
        );
        let out = c.handle(&up, 0.1, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
            Some(MavResult::MAV_RESULT_DENIED),
            "disarmed"
        );
        c.handle(
            &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
            0.2,
            &ground,
        );
        let out = c.handle(&up, 0.3, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(drone(&out), vec![Command::TakeOff]);
        assert_eq!(c.mode(), Mode::Takeoff);
        match drone(&c.tick(2.0, &tel(FlightState::Flying, 1.0, 90.0))).as_slice() {
            [Command::Stick(s)] => assert!(s.throttle > 0.5, "climbing: {s:?}"),
            other => panic!("{other:?}"),
        }
        let out = c.tick(3.0, &tel(FlightState::Flying, 2.45, 90.0));
        assert_eq!(c.mode(), Mode::Hold, "MIS_TAKEOFF_ALT 2.5 reached");
        assert!(said(&out)[0].contains("Takeoff complete"));
        // Landing, touchdown, and COM_DISARM_LAND (2 s) later it disarms itself.
        let land = long(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]);
        let out = c.handle(&land, 4.0, &tel(FlightState::Flying, 2.5, 90.0));
        assert_eq!(drone(&out), vec![Command::Land]);
        c.tick(8.0, &ground);
        assert!(c.armed());
        c.tick(10.1, &ground);
        assert!(!c.armed());
    }

    #[test]
    fn ardupilot_takes_off_only_in_guided_and_armed_and_guided_setpoints_time_out() {
        let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
        assert_eq!(c.mode(), Mode::Manual, "boots in STABILIZE");
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        let up = long(
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0],
        );
        let out = c.handle(&up, 0.0, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
            Some(MavResult::MAV_RESULT_FAILED)
        );
        c.handle(
            &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
            0.1,
            &ground,
        );
        assert!(c.armed());
        let out = c.handle(&up, 0.2, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
            Some(MavResult::MAV_RESULT_FAILED),
            "not in GUIDED"
        );
        assert!(said(&out)[0].contains("GUIDED"));
        let guided = long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        c.handle(&guided, 0.3, &ground);
        let out = c.handle(&up, 0.4, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!(drone(&out), vec![Command::TakeOff]);
        c.tick(3.0, &tel(FlightState::Flying, 2.95, 90.0));
        assert_eq!(c.mode(), Mode::External, "ArduCopter stays in GUIDED");
        let air = tel(FlightState::Flying, 3.0, 90.0);
        assert_eq!(drone(&c.handle(&setpoint(1.0), 4.0, &air)).len(), 1);
        assert!(drone(&c.tick(6.9, &air)).is_empty(), "within GUID_TIMEOUT");
        assert_eq!(
            drone(&c.tick(7.1, &air)),
            vec![Command::Stick(Stick::HOVER)]
        );
        assert_eq!(c.mode(), Mode::External);
        // LAND disarms at touchdown.
        let land = long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 9.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(drone(&c.handle(&land, 8.0, &air)), vec![Command::Land]);
        c.tick(12.0, &ground);
        assert!(!c.armed());
    }

    #[test]
    fn arming_is_refused_on_a_low_battery_and_lapses_without_a_take_off() {
        let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
        let arm = long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM);
        let out = c.handle(&arm, 0.0, &tel(FlightState::Landed, 0.0, 10.0));
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        assert!(said(&out)[0].contains("low battery"));
        assert!(!c.armed());
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        c.handle(&arm, 1.0, &ground);
        assert!(c.armed());
        c.tick(10.9, &ground);
        assert!(c.armed());
        c.tick(11.1, &ground);
        assert!(!c.armed(), "COM_DISARM_PRFLT: 10 s without a take-off");
    }

    #[test]
    fn disarming_in_the_air_needs_force_and_force_cuts_the_motors() {
        let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
        c.handle(
            &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
            0.0,
            &tel(FlightState::Landed, 0.0, 90.0),
        );
        let air = tel(FlightState::Flying, 2.0, 90.0);
        let disarm = long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7]);
        let out = c.handle(&disarm, 1.0, &air);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
            Some(MavResult::MAV_RESULT_FAILED)
        );
        assert!(c.armed());
        let force = long(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [0.0, FORCE_DISARM, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        let out = c.handle(&force, 1.1, &air);
        assert_eq!(drone(&out), vec![Command::Emergency]);
        assert!(!c.armed());
    }

    #[test]
    fn messages_are_requested_intervals_set_and_parameters_set_over_the_protocol() {
        let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        let home = long(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [242.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        let out = c.handle(&home, 0.0, &ground);
        assert_eq!(
            result_of(&out, MavCmd::MAV_CMD_REQUEST_MESSAGE),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert!(out.iter().any(
            |o| matches!(o, Out::Send(MavMessage::HOME_POSITION(h)) if h.altitude == 488_000)
        ));
        let odd = long(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(
            result_of(
                &c.handle(&odd, 0.0, &ground),
                MavCmd::MAV_CMD_REQUEST_MESSAGE
            ),
            Some(MavResult::MAV_RESULT_UNSUPPORTED)
        );
        // Attitude at 50 Hz asked for: capped at the 30 Hz the simulator steps.
        let fast = long(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(
            result_of(
                &c.handle(&fast, 0.0, &ground),
                MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL
            ),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        let attitudes = (0..100)
            .flat_map(|i| c.stream(i as f64 * 0.01, &ground))
            .filter(|m| matches!(m, MavMessage::ATTITUDE(_)))
            .count();
        assert!((29..=31).contains(&attitudes), "{attitudes} in 1 s");
        let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 4.0,
            target_system: 1,
            target_component: 1,
            param_id: "MIS_TAKEOFF_ALT".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        });
        let out = c.handle(&set, 0.0, &ground);
        assert!(
            matches!(&out[..], [Out::Send(MavMessage::PARAM_VALUE(v))] if v.param_value == 4.0)
        );
        assert_eq!(c.param("MIS_TAKEOFF_ALT"), Some(4.0));
        let unknown = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_id: "NOT_A_PARAM".into(),
            ..Default::default()
        });
        assert!(c.handle(&unknown, 0.0, &ground).is_empty());
    }

    #[test]
    fn the_pilot_switching_to_hold_ends_the_setpoints() {
        let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
        let ground = tel(FlightState::Landed, 0.0, 90.0);
        c.handle(
            &long(
                MavCmd::MAV_CMD_DO_SET_MODE,
                [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            0.0,
            &ground,
        );
        c.handle(
            &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
            0.0,
            &ground,
        );
        let air = tel(FlightState::Flying, 2.0, 90.0);
        assert!(c.pilot_hold().is_empty(), "on the ground: nothing");
        assert_eq!(c.mode(), Mode::External);
        c.tick(1.0, &air);
        let out = c.pilot_hold();
        assert_eq!(c.mode(), Mode::Hold);
        assert!(said(&out)[0].contains("LOITER"));
        assert!(
            drone(&c.handle(&setpoint(1.0), 1.1, &air)).is_empty(),
            "setpoints no longer flown"
        );
    }
}
