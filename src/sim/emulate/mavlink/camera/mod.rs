//! The vehicle's camera, a MAVLink component of its own (MAV_COMP_ID_CAMERA, camera
//! protocol v2) beside the autopilot: its heartbeat (MAV_TYPE_CAMERA), the messages it
//! is asked for (CAMERA_INFORMATION, CAMERA_SETTINGS, CAMERA_CAPTURE_STATUS,
//! STORAGE_INFORMATION, CAMERA_IMAGE_CAPTURED again by index), by REQUEST_MESSAGE or by
//! the older REQUEST_CAMERA_* commands MAVSDK falls back to, and single captures
//! (MAV_CMD_IMAGE_START_CAPTURE). A capture is acknowledged at once and taken by the
//! serve loop from the pose of the newest frame (`take_orders`); the still, rendered
//! and encoded elsewhere, comes back through `developed`, which files it on the FTP
//! server (`ftp`) and says CAMERA_IMAGE_CAPTURED. No sockets, no clock of its own.

pub mod ftp;
pub mod still;
#[cfg(test)]
mod tests;

use crate::drone::{CameraSpec, Mount, Telemetry};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink_camera::{quaternion, CaptureRequest, FileUrl, Optics, CAMERA_COMPONENT};
use crate::proto::mavlink_ftp::PAYLOAD_LEN;
use crate::sim::emulate::mavlink::geo_of;
use ftp::FtpServer;

/// Message ids the camera answers for.
mod id {
    pub const CAMERA_INFORMATION: u32 = 259;
    pub const CAMERA_SETTINGS: u32 = 260;
    pub const STORAGE_INFORMATION: u32 = 261;
    pub const CAMERA_CAPTURE_STATUS: u32 = 262;
    pub const CAMERA_IMAGE_CAPTURED: u32 = 263;
}

/// Captures waiting or being developed beyond which a new one is refused for now.
const MAX_IN_HAND: usize = 2;
/// How many CAMERA_IMAGE_CAPTURED it can say again.
const KEEP_CAPTURED: usize = 64;
/// The emulated card's size, MiB.
const CARD_MIB: f32 = 32_768.0;

/// A capture to take.
#[derive(Debug, Clone, Copy)]
pub struct Order {
    /// The image's index (from 0).
    pub index: i32,
}

/// When a still was taken, and the vehicle then.
#[derive(Debug, Clone, Copy)]
pub struct Taken {
    /// Milliseconds since the emulator started.
    pub time_boot_ms: u32,
    /// Microseconds since the Unix epoch.
    pub time_utc_us: u64,
    /// The vehicle's telemetry then.
    pub tel: Telemetry,
}

/// The camera component.
#[derive(Debug)]
pub struct Camera {
    spec: CameraSpec,
    next_index: i32,
    last_sequence: Option<u32>,
    orders: Vec<Order>,
    developing: usize,
    captured: Vec<CAMERA_IMAGE_CAPTURED_DATA>,
    ftp: FtpServer,
    heartbeat_at: Option<f64>,
}

/// A command's id and parameters, from COMMAND_LONG or COMMAND_INT.
struct Cmd {
    command: MavCmd,
    p: [f32; 7],
}

fn ack(command: MavCmd, result: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result })
}

fn text<const N: usize>(s: &str) -> [u8; N] {
    let mut out = [0u8; N];
    for (o, b) in out.iter_mut().zip(s.bytes().take(N - 1)) {
        *o = b;
    }
    out
}

impl Camera {
    /// A camera of `spec`: stills of `still_width` x `still_height` px through its
    /// field of view, looking down by its tilt on its mount.
    pub fn new(spec: CameraSpec) -> Camera {
        Camera {
            spec,
            next_index: 0,
            last_sequence: None,
            orders: Vec::new(),
            developing: 0,
            captured: Vec::new(),
            ftp: FtpServer::default(),
            heartbeat_at: None,
        }
    }

    /// The still's size, px.
    pub fn still_size(&self) -> (u32, u32) {
        (self.spec.still_width, self.spec.still_height)
    }

    /// Its heartbeat, when one is due at `now`, s (1 Hz).
    pub fn heartbeat(&mut self, now: f64) -> Option<MavMessage> {
        if self.heartbeat_at.is_some_and(|t| now - t < 1.0 - 1e-6) {
            return None;
        }
        self.heartbeat_at = Some(now);
        Some(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_CAMERA,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        }))
    }

    /// Whether `msg` is for the camera (addressed to its component).
    pub fn addressed(msg: &MavMessage) -> bool {
        use mavlink::Message;
        msg.target_component_id() == Some(CAMERA_COMPONENT)
    }

    /// The answers to one message from `from` (system, component) at `ms` since start
    /// and `now` s.
    pub fn handle(
        &mut self,
        msg: &MavMessage,
        from: (u8, u8),
        ms: u32,
        now: f64,
    ) -> Vec<MavMessage> {
        let cmd = match msg {
            MavMessage::COMMAND_LONG(c) => Cmd {
                command: c.command,
                p: [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ],
            },
            MavMessage::COMMAND_INT(c) => Cmd {
                command: c.command,
                p: [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ],
            },
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => return self.file_transfer(f, from, now),
            _ => return vec![],
        };
        self.command(cmd, ms)
    }

    fn file_transfer(
        &mut self,
        f: &FILE_TRANSFER_PROTOCOL_DATA,
        from: (u8, u8),
        now: f64,
    ) -> Vec<MavMessage> {
        self.ftp
            .handle(&f.payload[..PAYLOAD_LEN], now)
            .into_iter()
            .map(|p| {
                MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
                    target_network: 0,
                    target_system: from.0,
                    target_component: from.1,
                    payload: p.encode(),
                })
            })
            .collect()
    }

    fn command(&mut self, c: Cmd, ms: u32) -> Vec<MavMessage> {
        tracing::debug!(command = ?c.command, p1 = c.p[0], p2 = c.p[1], "camera command");
        #[allow(deprecated)]
        let (wanted, index) = match c.command {
            MavCmd::MAV_CMD_REQUEST_MESSAGE => (c.p[0], c.p[1]),
            MavCmd::MAV_CMD_REQUEST_CAMERA_INFORMATION => (id::CAMERA_INFORMATION as f32, 0.0),
            MavCmd::MAV_CMD_REQUEST_CAMERA_SETTINGS => (id::CAMERA_SETTINGS as f32, 0.0),
            MavCmd::MAV_CMD_REQUEST_STORAGE_INFORMATION => (id::STORAGE_INFORMATION as f32, 0.0),
            MavCmd::MAV_CMD_REQUEST_CAMERA_CAPTURE_STATUS => {
                (id::CAMERA_CAPTURE_STATUS as f32, 0.0)
            }
            MavCmd::MAV_CMD_REQUEST_CAMERA_IMAGE_CAPTURE => {
                (id::CAMERA_IMAGE_CAPTURED as f32, c.p[0])
            }
            MavCmd::MAV_CMD_IMAGE_START_CAPTURE => {
                return vec![ack(c.command, self.start_capture(CaptureRequest::of(&c.p)))]
            }
            // Single captures end by themselves: there is nothing to stop.
            MavCmd::MAV_CMD_IMAGE_STOP_CAPTURE => {
                return vec![ack(c.command, MavResult::MAV_RESULT_ACCEPTED)]
            }
            other => return vec![ack(other, MavResult::MAV_RESULT_UNSUPPORTED)],
        };
        let messages = if wanted.is_finite() && (0.0..=u32::MAX as f32).contains(&wanted) {
            self.message(wanted as u32, index, ms)
        } else {
            None
        };
        match messages {
            Some(m) => std::iter::once(ack(c.command, MavResult::MAV_RESULT_ACCEPTED))
                .chain(m)
                .collect(),
            None => vec![ack(c.command, MavResult::MAV_RESULT_UNSUPPORTED)],
        }
    }

    /// A capture asked for: taken (once per sequence number), or why not.
    fn start_capture(&mut self, r: CaptureRequest) -> MavResult {
        if !r.single() {
            // Interval and endless captures are not built: say so.
            return MavResult::MAV_RESULT_UNSUPPORTED;
        }
        if r.sequence != 0 && self.last_sequence == Some(r.sequence) {
            // The same command again (its acknowledgement was lost): no second image.
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if self.orders.len() + self.developing >= MAX_IN_HAND {
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        self.last_sequence = (r.sequence != 0).then_some(r.sequence);
        self.orders.push(Order {
            index: self.next_index,
        });
        self.next_index += 1;
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// The captures ordered since the last call; each is being developed until
    /// `developed` is told of it.
    pub fn take_orders(&mut self) -> Vec<Order> {
        self.developing += self.orders.len();
        std::mem::take(&mut self.orders)
    }

    /// The name of image `index` in the FTP server's `/DCIM`.
    pub fn file_name(index: i32) -> String {
        format!("IMG_{:04}.jpg", index.max(0))
    }

    /// A still came back (its JPEG, or why there is none): filed, and told.
    pub fn developed(
        &mut self,
        order: Order,
        taken: &Taken,
        jpeg: Result<Vec<u8>, still::StillError>,
    ) -> MavMessage {
        self.developing = self.developing.saturating_sub(1);
        let name = Camera::file_name(order.index);
        let ok = match jpeg {
            Ok(bytes) => {
                self.ftp.put(name.clone(), bytes);
                true
            }
            Err(why) => {
                tracing::warn!(
                    index = order.index,
                    "the emulated camera failed a still: {why}"
                );
                false
            }
        };
        let url = FileUrl {
            component: Some(CAMERA_COMPONENT),
            path: format!("/{}/{name}", ftp::DIR),
        };
        let t = &taken.tel;
        let p = t.position.unwrap_or([0.0, 0.0, t.altitude]);
        let fix = geo_of(p);
        let (roll, pitch, yaw) = self.attitude(t);
        let data = CAMERA_IMAGE_CAPTURED_DATA {
            time_utc: taken.time_utc_us,
            time_boot_ms: taken.time_boot_ms,
            lat: (fix.lat_deg * 1e7).round() as i32,
            lon: (fix.lon_deg * 1e7).round() as i32,
            alt: (fix.alt_m * 1000.0).round() as i32,
            relative_alt: (p[2] * 1000.0).round() as i32,
            q: quaternion(roll, pitch, yaw),
            image_index: order.index,
            camera_id: 0,
            capture_result: if ok {
                MavBool::MAV_BOOL_TRUE
            } else {
                MavBool::MAV_BOOL_FALSE
            },
            file_url: if ok {
                url.write().as_str().into()
            } else {
                "".into()
            },
        };
        self.captured.push(data.clone());
        if self.captured.len() > KEEP_CAPTURED {
            self.captured.remove(0);
        }
        MavMessage::CAMERA_IMAGE_CAPTURED(data)
    }

    /// Looks `tilt_deg` below the horizon from now on (the gimbal's pitch, sign turned):
    /// what CAMERA_IMAGE_CAPTURED says of the camera's attitude follows it.
    pub fn point(&mut self, tilt_deg: f64) {
        if tilt_deg.is_finite() {
            self.spec.tilt_deg = tilt_deg;
        }
    }

    /// The camera's roll, pitch (nose up positive) and yaw, degrees: a stabilised
    /// mount holds it level at its tilt, a body mount adds the body's roll and pitch.
    fn attitude(&self, t: &Telemetry) -> (f64, f64, f64) {
        match self.spec.mount {
            Mount::Gimbal => (0.0, -self.spec.tilt_deg, t.yaw_deg),
            Mount::Body => (t.roll_deg, -(self.spec.tilt_deg + t.pitch_deg), t.yaw_deg),
        }
    }

    /// A message it is asked for; `index` picks CAMERA_IMAGE_CAPTURED (-1: all kept).
    fn message(&self, which: u32, index: f32, ms: u32) -> Option<Vec<MavMessage>> {
        let (w, h) = self.still_size();
        Some(vec![match which {
            id::CAMERA_INFORMATION => {
                let o = Optics::of(w, h, self.spec.hfov_deg);
                MavMessage::CAMERA_INFORMATION(CAMERA_INFORMATION_DATA {
                    time_boot_ms: ms,
                    firmware_version: 1,
                    focal_length: o.focal_mm,
                    sensor_size_h: o.sensor_w_mm,
                    sensor_size_v: o.sensor_h_mm,
                    flags: CameraCapFlags::CAMERA_CAP_FLAGS_CAPTURE_IMAGE,
                    resolution_h: w.min(u16::MAX as u32) as u16,
                    resolution_v: h.min(u16::MAX as u32) as u16,
                    cam_definition_version: 0,
                    vendor_name: text("skyframe"),
                    model_name: text("simulated still camera"),
                    lens_id: 0,
                    cam_definition_uri: "".into(),
                })
            }
            id::CAMERA_SETTINGS => MavMessage::CAMERA_SETTINGS(CAMERA_SETTINGS_DATA {
                time_boot_ms: ms,
                mode_id: CameraMode::CAMERA_MODE_IMAGE,
            }),
            id::CAMERA_CAPTURE_STATUS => {
                MavMessage::CAMERA_CAPTURE_STATUS(CAMERA_CAPTURE_STATUS_DATA {
                    time_boot_ms: ms,
                    image_interval: 0.0,
                    recording_time_ms: 0,
                    available_capacity: CARD_MIB - self.used_mib(),
                    image_status: u8::from(self.developing + self.orders.len() > 0),
                    video_status: 0,
                })
            }
            id::STORAGE_INFORMATION => MavMessage::STORAGE_INFORMATION(STORAGE_INFORMATION_DATA {
                time_boot_ms: ms,
                total_capacity: CARD_MIB,
                used_capacity: self.used_mib(),
                available_capacity: CARD_MIB - self.used_mib(),
                read_speed: f32::NAN,
                write_speed: f32::NAN,
                storage_id: 1,
                storage_count: 1,
                status: StorageStatus::STORAGE_STATUS_READY,
            }),
            id::CAMERA_IMAGE_CAPTURED => {
                let all = index.is_finite() && index < -0.5;
                let found: Vec<MavMessage> = self
                    .captured
                    .iter()
                    .filter(|c| all || (index.is_finite() && c.image_index as f32 == index.round()))
                    .map(|c| MavMessage::CAMERA_IMAGE_CAPTURED(c.clone()))
                    .collect();
                return (!found.is_empty()).then_some(found);
            }
            _ => return None,
        }])
    }

    fn used_mib(&self) -> f32 {
        let bytes: usize = (0..self.next_index)
            .filter_map(|i| self.ftp.file(&Camera::file_name(i)))
            .map(|b| b.len())
            .sum();
        (bytes as f64 / 1_048_576.0) as f32
    }
}
