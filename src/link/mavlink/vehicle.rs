//! What the ground station knows of a MAVLink vehicle, from the messages it sends.
//! Values that are not finite are dropped: a vehicle's NaN never becomes a pose.

use super::components::Components;
use crate::drone::{FlightState, GeoFix, GpsFix, LinkHealth, ModeName, Telemetry, VehicleReport};
use crate::proto::mavlink::common::{
    GpsFixType, MavCmd, MavLandedState, MavMessage, MavModeFlag, MavResult, MavSeverity, MavType,
};
use crate::proto::mavlink::Autopilot;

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
    /// Battery, percent (BATTERY_STATUS where the vehicle sends it, else SYS_STATUS).
    pub battery: Option<f64>,
    /// Whether BATTERY_STATUS has been heard (it then wins over SYS_STATUS).
    battery_status: bool,
    /// Home, from HOME_POSITION.
    pub home: Option<GeoFix>,
    /// STATUSTEXTs not yet taken: severity and text.
    pub texts: Vec<(MavSeverity, String)>,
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
    /// The satellite fix, when the vehicle reports one.
    pub gps: Option<GeoFix>,
    /// The receiver's fix type and the satellites it sees (GPS_RAW_INT; 255: unknown).
    pub gps_quality: Option<(GpsFix, Option<u8>)>,
    /// Command acknowledgements not yet taken.
    pub acks: Vec<(MavCmd, MavResult)>,
    /// Its gimbal and camera, where it has them.
    pub components: Components,
    /// The camera's answers (acknowledgements, captures, FTP replies) not yet handed to
    /// the camera task.
    pub camera_mail: Vec<MavMessage>,
}

/// Camera messages kept until handed on; more are dropped.
const MAX_CAMERA_MAIL: usize = 4096;

/// The station's own system and component ids on the link.
pub const STATION: (u8, u8) = (255, 190);

/// STATUSTEXTs kept until taken; more are dropped.
const MAX_TEXTS: usize = 32;

/// What one message was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heard {
    /// Telemetry from our vehicle.
    Telemetry,
    /// Something else from it (an ack, a message we do not use, a GCS heartbeat).
    Other,
    /// From another system on the link, or another sender.
    Foreign,
    /// A frame that does not parse, or fails its signature.
    Malformed,
}

/// A vehicle's text as it may be shown: up to the first NUL, control characters (a
/// terminal escape among them) replaced, so nothing it sends can drive the terminal.
pub(crate) fn printable(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|b| *b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end])
        .chars()
        .map(|c| if c.is_control() { '\u{fffd}' } else { c })
        .collect::<String>()
        .trim()
        .to_string()
}

fn finite<const N: usize>(v: [f64; N]) -> Option<[f64; N]> {
    v.iter().all(|x| x.is_finite()).then_some(v)
}

impl Vehicle {
    /// Takes one message from system/component `from`.
    pub fn hear(&mut self, from: (u8, u8), msg: MavMessage) -> Heard {
        match self.target {
            Some(t) if t.0 != from.0 => return Heard::Foreign,
            // Another component of our system (a camera, a gimbal): its words are kept,
            // but it is not the autopilot, whose state this is.
            Some(t) if t.1 != from.1 => {
                self.components.hear_component(from.1, &msg);
                let for_camera = matches!(
                    msg,
                    MavMessage::COMMAND_ACK(_)
                        | MavMessage::CAMERA_IMAGE_CAPTURED(_)
                        | MavMessage::FILE_TRANSFER_PROTOCOL(_)
                );
                if for_camera
                    && self.components.camera == Some(from.1)
                    && self.camera_mail.len() < MAX_CAMERA_MAIL
                {
                    self.camera_mail.push(msg);
                    return Heard::Other;
                }
                if let MavMessage::STATUSTEXT(t) = msg {
                    if self.texts.len() < MAX_TEXTS {
                        self.texts.push((t.severity, printable(&t.text[..])));
                    }
                }
                return Heard::Other;
            }
            _ => {}
        }
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                // A ground station, or a component that is no autopilot (a gimbal or a
                // camera says MAV_AUTOPILOT_INVALID): never the vehicle to lock onto.
                if !super::inbound::is_autopilot(&hb) {
                    // Heard before the autopilot: a component of the system to come.
                    if hb.mavtype != MavType::MAV_TYPE_GCS {
                        self.components
                            .hear_component(from.1, &MavMessage::HEARTBEAT(hb));
                    }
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
                if (0..=100).contains(&st.battery_remaining) && !self.battery_status {
                    self.battery = Some(st.battery_remaining as f64);
                }
            }
            MavMessage::BATTERY_STATUS(b) => {
                if (0..=100).contains(&b.battery_remaining) {
                    self.battery_status = true;
                    self.battery = Some(b.battery_remaining as f64);
                }
            }
            MavMessage::HOME_POSITION(h) => {
                let (lat, lon) = (h.latitude as f64 / 1e7, h.longitude as f64 / 1e7);
                let valid = (lat, lon) != (0.0, 0.0) && lat.abs() <= 90.0 && lon.abs() <= 180.0;
                if valid {
                    self.home = Some(GeoFix {
                        lat_deg: lat,
                        lon_deg: lon,
                        alt_m: h.altitude as f64 / 1000.0,
                    });
                }
                return Heard::Other;
            }
            MavMessage::STATUSTEXT(t) => {
                let text = printable(&t.text[..]);
                if self.texts.len() < MAX_TEXTS {
                    self.texts.push((t.severity, text));
                }
                return Heard::Other;
            }
            MavMessage::ATTITUDE(a) => {
                // MAVLink's pitch is nose-up positive; the station's nose-down.
                self.attitude = finite([a.roll as f64, -(a.pitch as f64), a.yaw as f64])
                    .map(|v| v.map(f64::to_degrees))
                    .or(self.attitude);
            }
            MavMessage::GLOBAL_POSITION_INT(g) => {
                self.relative_alt = Some(g.relative_alt as f64 / 1000.0);
                // NED cm/s to east, north, up m/s.
                self.velocity = Some([
                    g.vy as f64 / 100.0,
                    g.vx as f64 / 100.0,
                    -(g.vz as f64) / 100.0,
                ]);
                if g.hdg != u16::MAX {
                    self.heading = Some(g.hdg as f64 / 100.0);
                }
                // Degrees E7 and mm; (0, 0) is what a vehicle without a fix sends.
                let (lat, lon) = (g.lat as f64 / 1e7, g.lon as f64 / 1e7);
                let valid = (lat, lon) != (0.0, 0.0) && lat.abs() <= 90.0 && lon.abs() <= 180.0;
                self.gps = valid.then_some(GeoFix {
                    lat_deg: lat,
                    lon_deg: lon,
                    alt_m: g.alt as f64 / 1000.0,
                });
            }
            MavMessage::GPS_RAW_INT(g) => {
                let sats = (g.satellites_visible != u8::MAX).then_some(g.satellites_visible);
                self.gps_quality = Some((fix_of(g.fix_type), sats));
            }
            MavMessage::LOCAL_POSITION_NED(l) => {
                self.position = finite([l.y as f64, l.x as f64, -l.z as f64]).or(self.position);
            }
            MavMessage::EXTENDED_SYS_STATE(e) => self.landed = Some(e.landed_state),
            MavMessage::GIMBAL_MANAGER_INFORMATION(_) | MavMessage::GIMBAL_MANAGER_STATUS(_) => {
                self.components.hear_manager(&msg);
                return Heard::Other;
            }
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
            yaw_deg: crate::drone::heading_deg(self.heading.unwrap_or(att[2])),
            velocity: self.velocity.unwrap_or([0.0; 3]),
            battery: self.battery.unwrap_or(100.0),
            position: self.position,
            gps: self.gps,
            vehicle: Some(VehicleReport {
                mode: self
                    .autopilot
                    .map(|ap| ModeName::new(&ap.mode_name(self.custom_mode))),
                fix: self.gps_quality.map(|q| q.0),
                satellites: self.gps_quality.and_then(|q| q.1),
                gimbal: self.components.gimbal(STATION),
                camera: self.components.camera,
            }),
            health,
        })
    }
}

/// MAVLink's fix type in the station's words.
fn fix_of(t: GpsFixType) -> GpsFix {
    match t {
        GpsFixType::GPS_FIX_TYPE_NO_GPS => GpsFix::NoGps,
        GpsFixType::GPS_FIX_TYPE_NO_FIX => GpsFix::NoFix,
        GpsFixType::GPS_FIX_TYPE_2D_FIX => GpsFix::Fix2d,
        GpsFixType::GPS_FIX_TYPE_3D_FIX => GpsFix::Fix3d,
        GpsFixType::GPS_FIX_TYPE_DGPS => GpsFix::Dgps,
        GpsFixType::GPS_FIX_TYPE_RTK_FLOAT => GpsFix::RtkFloat,
        GpsFixType::GPS_FIX_TYPE_RTK_FIXED => GpsFix::RtkFixed,
        GpsFixType::GPS_FIX_TYPE_STATIC => GpsFix::Static,
        GpsFixType::GPS_FIX_TYPE_PPP => GpsFix::Ppp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink::common::{
        MavType, ATTITUDE_DATA, GLOBAL_POSITION_INT_DATA, HEARTBEAT_DATA, SYS_STATUS_DATA,
    };

    fn heard() -> Vehicle {
        let mut v = Vehicle::default();
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            ..Default::default()
        });
        assert_eq!(v.hear((1, 1), hb), Heard::Telemetry);
        v
    }

    #[test]
    fn a_gimbal_or_camera_heard_first_is_not_taken_for_the_vehicle() {
        use crate::proto::mavlink::common::MavAutopilot;
        let mut v = Vehicle::default();
        for (compid, mavtype) in [
            (154, MavType::MAV_TYPE_GIMBAL),
            (100, MavType::MAV_TYPE_CAMERA),
        ] {
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                ..Default::default()
            });
            assert_eq!(v.hear((1, compid), hb), Heard::Other);
            assert_eq!(v.target, None);
        }
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            ..Default::default()
        });
        v.hear((1, 1), hb);
        assert_eq!(v.target, Some((1, 1)));
    }

    #[test]
    fn status_text_is_kept_printable_and_battery_status_wins() {
        use crate::proto::mavlink::common::{BATTERY_STATUS_DATA, STATUSTEXT_DATA};
        let mut v = heard();
        let t = MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity: MavSeverity::MAV_SEVERITY_CRITICAL,
            text: "Arming denied\x1b[2J: low battery".into(),
        });
        assert_eq!(v.hear((1, 1), t), Heard::Other);
        assert_eq!(v.texts.len(), 1);
        assert!(!v.texts[0].1.contains('\x1b'), "{:?}", v.texts[0]);
        assert!(v.texts[0].1.starts_with("Arming denied"));
        v.hear(
            (1, 1),
            MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
                battery_remaining: 40,
                ..Default::default()
            }),
        );
        v.hear(
            (1, 1),
            MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                battery_remaining: 90,
                ..Default::default()
            }),
        );
        assert_eq!(v.battery, Some(40.0), "BATTERY_STATUS is the one read");
    }

    #[test]
    fn the_vehicles_mode_and_its_receivers_fix_and_satellites_are_reported() {
        use crate::proto::mavlink::common::{MavAutopilot, GPS_RAW_INT_DATA};
        let mut v = Vehicle::default();
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            custom_mode: 4,
            ..Default::default()
        });
        v.hear((1, 1), hb);
        let report = |v: &Vehicle| {
            v.telemetry(0.0, FlightState::Flying, LinkHealth::default())
                .unwrap()
                .vehicle
                .unwrap()
        };
        assert_eq!(report(&v).mode.unwrap().as_str(), "GUIDED");
        assert_eq!((report(&v).fix, report(&v).satellites), (None, None));
        let gps = |fix_type, satellites_visible| {
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                fix_type,
                satellites_visible,
                ..Default::default()
            })
        };
        v.hear((1, 1), gps(GpsFixType::GPS_FIX_TYPE_RTK_FIXED, 21));
        assert_eq!(
            (report(&v).fix, report(&v).satellites),
            (Some(GpsFix::RtkFixed), Some(21))
        );
        // 255 satellites is MAVLink's "unknown".
        v.hear((1, 1), gps(GpsFixType::GPS_FIX_TYPE_NO_FIX, u8::MAX));
        assert_eq!(
            (report(&v).fix, report(&v).satellites),
            (Some(GpsFix::NoFix), None)
        );
    }

    #[test]
    fn mavlink_pitch_nose_up_reads_as_negative_nose_down() {
        let mut v = heard();
        v.hear(
            (1, 1),
            MavMessage::ATTITUDE(ATTITUDE_DATA {
                pitch: 0.1,
                ..Default::default()
            }),
        );
        let t = v
            .telemetry(0.0, FlightState::Flying, LinkHealth::default())
            .unwrap();
        assert!(
            (t.pitch_deg + 0.1f64.to_degrees()).abs() < 1e-4,
            "{}",
            t.pitch_deg
        );
    }

    #[test]
    fn the_lowest_climb_rate_on_the_wire_is_read_not_overflowed() {
        // Found by `cargo fuzz run mavlink_input`: -i16::MIN overflowed.
        let mut v = heard();
        let g = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            vz: i16::MIN,
            ..Default::default()
        });
        v.hear((1, 1), g);
        assert_eq!(v.velocity.unwrap()[2], 327.68);
    }

    #[test]
    fn a_heading_a_hair_below_north_reads_as_north() {
        // Found by `cargo fuzz run mavlink_input`: -1e-20_f64.rem_euclid(360.0) is 360.0.
        let mut v = heard();
        v.hear(
            (1, 1),
            MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: -1e-30,
                ..Default::default()
            }),
        );
        let t = v
            .telemetry(0.0, FlightState::Flying, LinkHealth::default())
            .unwrap();
        assert!((0.0..360.0).contains(&t.yaw_deg), "{}", t.yaw_deg);
    }

    #[test]
    fn nan_attitude_foreign_systems_and_impossible_batteries_are_dropped() {
        let mut v = heard();
        let good = MavMessage::ATTITUDE(ATTITUDE_DATA {
            roll: 0.1,
            ..Default::default()
        });
        v.hear((1, 1), good);
        let nan = MavMessage::ATTITUDE(ATTITUDE_DATA {
            roll: f32::NAN,
            ..Default::default()
        });
        v.hear((1, 1), nan);
        assert!((v.attitude.unwrap()[0] - 0.1f32.to_degrees() as f64).abs() < 1e-4);
        let other = MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            battery_remaining: 50,
            ..Default::default()
        });
        assert_eq!(v.hear((7, 1), other), Heard::Foreign);
        let wrong = MavMessage::SYS_STATUS(SYS_STATUS_DATA {
            battery_remaining: 127,
            ..Default::default()
        });
        v.hear((1, 1), wrong);
        assert_eq!(v.battery, None);
        let t = v
            .telemetry(1.0, FlightState::Flying, LinkHealth::default())
            .unwrap();
        // A vehicle that never says reads as full: its own battery failsafe is in charge.
        assert_eq!(t.battery, 100.0);
    }
}
