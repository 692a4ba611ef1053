//! MAVLink from the vehicle: the bytes of a UDP datagram read as the link reads them
//! (whole frames, checksums checked, the peer lock, the signature), each frame heard by
//! the vehicle model, and the telemetry it gives always finite and in range. The same
//! bytes from a stranger's address change nothing the station believes; read as a stream
//! by the `mavlink` crate, or decoded field by field without a checksum, they never
//! panic either and the model stays in range.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::MavlinkReader;
use skyframe::drone::{FlightState, LinkHealth, SigningKey};
use skyframe::link::mavlink::inbound::Inbound;
use skyframe::link::mavlink::transport::frames_of;
use skyframe::link::mavlink::vehicle::Vehicle;
use skyframe::proto::mavlink::common::{MavMessage, MavType, HEARTBEAT_DATA};
use std::net::SocketAddr;
use std::time::Instant;

fn heartbeat() -> Vec<u8> {
    let mut raw = mavlink::MAVLinkV2MessageRaw::new();
    let h = mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_QUADROTOR,
        ..Default::default()
    });
    raw.serialize_message(h, &hb);
    raw.raw_bytes().to_vec()
}

fuzz_target!(|data: &[u8]| {
    let vehicle: SocketAddr = "127.0.0.1:40000".parse().unwrap();
    let stranger: SocketAddr = "127.0.0.1:45000".parse().unwrap();
    let now = Instant::now();
    for key in [None, Some(SigningKey::from_bytes([7; 32]))] {
        let mut inbound = Inbound::new(key);
        let (f, j) = frames_of(&heartbeat());
        inbound.take(vehicle, &f, j, now);
        // From a stranger: nothing the station believes moves.
        let before = format!("{:?} {:?}", inbound.vehicle, inbound.peer.vehicle());
        let (frames, junk) = frames_of(data);
        let c = inbound.take(stranger, &frames, junk, now);
        assert_eq!(c.telemetry + c.other, 0, "{c:?}");
        assert_eq!(before, format!("{:?} {:?}", inbound.vehicle, inbound.peer.vehicle()));
        // From the vehicle: heard, and its telemetry stays in range.
        inbound.take(vehicle, &frames, junk, now);
        check(&inbound.vehicle);
    }
    let mut v = Vehicle::default();
    let mut reader = MavlinkReader::new(data);
    for _ in 0..64 {
        match reader.read_any_message::<MavMessage>() {
            Ok((h, msg)) => {
                v.hear((h.system_id as u8, h.component_id), msg);
            }
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => continue,
        }
    }
    // A frame without its checksum (incompatibility flags, then the frame from its
    // sequence number on), decoded field by field as the crate would: any field value
    // at all, heard by the model.
    let flags = data.first().copied().unwrap_or(0);
    let rest = data.get(1..).unwrap_or(&[]);
    if let Ok(frame) =
        mavlink::MavFrame::<MavMessage>::deser_with_flags(mavlink::MavlinkVersion::V2, flags, rest)
    {
        v.hear((frame.header.system_id as u8, frame.header.component_id), frame.msg);
    }
    check(&v);
});

fn check(vehicle: &Vehicle) {
    if let Some(t) = vehicle.telemetry(0.0, FlightState::Flying, LinkHealth::default()) {
        let v = [
            t.altitude,
            t.roll_deg,
            t.pitch_deg,
            t.yaw_deg,
            t.velocity[0],
            t.velocity[1],
            t.velocity[2],
            t.battery,
        ];
        assert!(v.iter().all(|x| x.is_finite()), "{t:?}");
        assert!((0.0..=100.0).contains(&t.battery));
        assert!((0.0..360.0).contains(&t.yaw_deg));
        if let Some(p) = t.position {
            assert!(p.iter().all(|x| x.is_finite()));
        }
    }
}
