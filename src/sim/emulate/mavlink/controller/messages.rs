//! The messages the emulated autopilot sends of its state and the drone's telemetry:
//! heartbeat, status, attitude, position, home, version.

use super::Controller;
use crate::drone::{FlightState, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::Autopilot;
use crate::sim::emulate::mavlink::geo_of;
use crate::sim::emulate::mavlink::streams::id;

impl Controller {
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
                let fix = geo_of(p);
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
            id::GPS_RAW_INT => {
                // The simulated receiver: a steady 3D fix on 14 satellites.
                let fix = geo_of(p);
                MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                    time_usec: ms as u64 * 1000,
                    lat: (fix.lat_deg * 1e7).round() as i32,
                    lon: (fix.lon_deg * 1e7).round() as i32,
                    alt: (fix.alt_m * 1000.0).round() as i32,
                    eph: 80,
                    epv: 120,
                    vel: (v[0].hypot(v[1]) * 100.0) as u16,
                    cog: u16::MAX,
                    fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                    satellites_visible: 14,
                })
            }
            id::VFR_HUD => {
                let ground = v[0].hypot(v[1]);
                MavMessage::VFR_HUD(VFR_HUD_DATA {
                    airspeed: ground as f32,
                    groundspeed: ground as f32,
                    alt: geo_of(p).alt_m as f32,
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

    pub(super) fn home_position(&self) -> MavMessage {
        MavMessage::HOME_POSITION(HOME_POSITION_DATA {
            latitude: (self.home.lat_deg * 1e7).round() as i32,
            longitude: (self.home.lon_deg * 1e7).round() as i32,
            altitude: (self.home.alt_m * 1000.0).round() as i32,
            q: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        })
    }

    pub(super) fn version(&self) -> MavMessage {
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
