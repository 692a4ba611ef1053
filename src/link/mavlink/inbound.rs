//! What comes in on the link, a datagram at a time: each frame (read whole by the
//! transport, its checksum checked) is checked against the signature when signing is
//! on, then against the peer lock, and only then heard by the vehicle model; everything
//! else is counted. Pure, without sockets or clocks of its own, so that the fuzz target
//! reads bytes exactly as the link does.

use super::peer::{Admit, PeerLock, PeerNote, Sender};
use super::signing::SigningState;
use super::vehicle::{Heard, Vehicle};
use crate::link::LinkNote;
use crate::proto::mavlink::common::{MavAutopilot, MavMessage, MavType, HEARTBEAT_DATA};
use crate::proto::mavlink_signing::{parse, SigningKey};
use mavlink::MAVLinkMessageRaw;
use std::net::SocketAddr;
use std::time::Instant;

/// Whether a heartbeat is a vehicle's autopilot's: not a ground station's, and not
/// another component's (a camera, a gimbal) that names no autopilot.
pub fn is_autopilot(hb: &HEARTBEAT_DATA) -> bool {
    hb.mavtype != MavType::MAV_TYPE_GCS && hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
}

/// What one datagram held, for the link's health counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Telemetry frames from the vehicle.
    pub telemetry: u32,
    /// Other frames from the vehicle.
    pub other: u32,
    /// Frames or bytes from the vehicle's address that were not good frames.
    pub malformed: u32,
    /// Frames and datagrams from others, ignored.
    pub foreign: u32,
}

/// The receiving side of a MAVLink link: who the vehicle is, its signature, its state.
pub struct Inbound {
    /// Which sender is the vehicle.
    pub peer: PeerLock,
    /// MAVLink 2 signing, when a key is set.
    pub signing: SigningState,
    /// The vehicle as last heard.
    pub vehicle: Vehicle,
    /// What the operator should be told, oldest first.
    pub notes: Vec<LinkNote>,
}

impl Inbound {
    /// Nothing heard yet; signing with `key`, if one is given.
    pub fn new(key: Option<SigningKey>) -> Inbound {
        Inbound {
            peer: PeerLock::default(),
            signing: SigningState::new(key),
            vehicle: Vehicle::default(),
            notes: Vec::new(),
        }
    }

    /// Takes what one read gave: `frames` from `from`, and `junk` stretches that were
    /// not frames.
    pub fn take(
        &mut self,
        from: SocketAddr,
        frames: &[MAVLinkMessageRaw],
        junk: usize,
        now: Instant,
    ) -> Counts {
        let mut c = Counts::default();
        if junk > 0 {
            match self.peer.junk(from, now) {
                Admit::Vehicle => c.malformed += junk as u32,
                Admit::Stranger | Admit::Unknown => c.foreign += 1,
            }
        }
        for raw in frames {
            match self.frame(from, raw, now) {
                Some(Heard::Foreign) => c.foreign += 1,
                Some(Heard::Malformed) => c.malformed += 1,
                Some(Heard::Telemetry) => c.telemetry += 1,
                Some(Heard::Other) => c.other += 1,
                None => {}
            }
        }
        self.peer_notes();
        c
    }

    /// One frame: what it was (None: before the vehicle's first heartbeat, when nobody
    /// is known yet).
    fn frame(&mut self, from: SocketAddr, raw: &MAVLinkMessageRaw, now: Instant) -> Option<Heard> {
        let Some((ids, msg)) = parse(raw) else {
            return Some(Heard::Malformed);
        };
        // Only an autopilot's heartbeat locks: not a ground station's, nor that of a
        // camera or gimbal beside the autopilot (MAV_AUTOPILOT_INVALID).
        let heartbeat = matches!(&msg, MavMessage::HEARTBEAT(hb) if is_autopilot(hb));
        // A frame that would fail the signature check never counts toward a lock; the
        // check is made once (its replay guard remembers what it saw).
        let verdict = self.signing.verdict(raw);
        let signed_ok = self.signing.would_admit(verdict);
        let sender = Sender {
            addr: from,
            system: ids.0,
            component: ids.1,
        };
        match self.peer.admit(sender, heartbeat && signed_ok, now) {
            Admit::Vehicle => {}
            Admit::Stranger => return Some(Heard::Foreign),
            Admit::Unknown => return None,
        }
        let admitted = self.signing.admit(verdict);
        if let Some(n) = self.signing.warning() {
            self.notes.push(n);
        }
        if !admitted {
            return Some(Heard::Malformed);
        }
        Some(self.vehicle.hear(ids, msg))
    }

    /// Turns what the peer lock noticed into notes.
    fn peer_notes(&mut self) {
        for n in self.peer.take_notes() {
            let text = match n {
                PeerNote::Locked(v) => {
                    tracing::info!(?v, "MAVLink: locked onto the vehicle");
                    continue;
                }
                PeerNote::Moved { from, to } => format!(
                    "the vehicle is now heard from {to} (it was at {from}, silent since): it may have restarted"
                ),
                PeerNote::Strangers { count, newest } => format!(
                    "{count} MAVLink datagrams from others than the vehicle ignored (the newest from {newest}): another ground station or companion computer on this network?"
                ),
            };
            tracing::warn!("{text}");
            self.notes.push(LinkNote::Warning(text));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::mavlink::transport::frames_of;
    use crate::proto::mavlink::common::{MavLandedState, EXTENDED_SYS_STATE_DATA, HEARTBEAT_DATA};
    use mavlink::{MAVLinkV2MessageRaw, MavHeader};

    fn bytes(msg: &MavMessage) -> Vec<u8> {
        bytes_of(1, msg)
    }

    fn bytes_of(component: u8, msg: &MavMessage) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        let h = MavHeader {
            system_id: 1,
            component_id: component,
            sequence: 0,
        };
        raw.serialize_message(h, msg);
        raw.raw_bytes().to_vec()
    }

    #[test]
    fn a_camera_heard_before_its_autopilot_is_not_taken_for_the_vehicle() {
        let vehicle: SocketAddr = "127.0.0.1:40000".parse().unwrap();
        let now = Instant::now();
        let mut inb = Inbound::new(None);
        let camera = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_CAMERA,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        });
        let (f, j) = frames_of(&bytes_of(100, &camera));
        inb.take(vehicle, &f, j, now);
        assert!(inb.peer.vehicle().is_none(), "locked onto the camera");
        let autopilot = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            ..Default::default()
        });
        let (f, j) = frames_of(&bytes(&autopilot));
        inb.take(vehicle, &f, j, now);
        assert_eq!(inb.peer.vehicle().map(|v| v.component), Some(1));
        // The camera's heartbeats from then on are its own, not the autopilot's.
        let (f, j) = frames_of(&bytes_of(100, &camera));
        let c = inb.take(vehicle, &f, j, now);
        assert_eq!((c.other, c.foreign, c.telemetry), (1, 0, 0), "{c:?}");
        assert_eq!(
            inb.vehicle.autopilot,
            Some(crate::proto::mavlink::Autopilot::Px4)
        );
    }

    #[test]
    fn the_forged_landed_frame_of_the_field_report_changes_nothing() {
        let vehicle: SocketAddr = "127.0.0.1:40000".parse().unwrap();
        let forger: SocketAddr = "127.0.0.1:45000".parse().unwrap();
        let now = Instant::now();
        let mut inb = Inbound::new(None);
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            ..Default::default()
        });
        let air = MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
            landed_state: MavLandedState::MAV_LANDED_STATE_IN_AIR,
            ..Default::default()
        });
        for m in [&hb, &air] {
            let (f, j) = frames_of(&bytes(m));
            inb.take(vehicle, &f, j, now);
        }
        assert_eq!(
            inb.vehicle.landed,
            Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)
        );
        let forged = [
            0xfd, 0x02, 0x00, 0x00, 0xc8, 0x01, 0x01, 0xf5, 0x00, 0x00, 0x00, 0x01, 0x68, 0xb4,
        ];
        let (f, j) = frames_of(&forged);
        let c = inb.take(forger, &f, j, now);
        assert_eq!(c.foreign, 1, "{c:?}");
        assert_eq!(
            inb.vehicle.landed,
            Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)
        );
        let c = inb.take(forger, &[], 1, now);
        assert_eq!(
            (c.foreign, c.malformed),
            (1, 0),
            "junk from a stranger is theirs"
        );
        assert!(inb.notes.iter().any(
            |n| matches!(n, LinkNote::Warning(w) if w.contains("from others than the vehicle"))
        ));
    }
}
