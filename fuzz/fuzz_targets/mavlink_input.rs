//! MAVLink from the vehicle: the bytes of a UDP stream read by the `mavlink` crate,
//! each message heard by our vehicle model, and the telemetry it gives always finite.
//! The same bytes read as the signing link reads them (whole frames, the signature
//! checked, then parsed) never panic either.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::MavlinkReader;
use skyframe::proto::mavlink::common::MavMessage;
use skyframe::link::mavlink::vehicle::Vehicle;
use skyframe::drone::{FlightState, LinkHealth, SigningKey};
use skyframe::proto::mavlink_signing::{parse, Signer};

fuzz_target!(|data: &[u8]| {
    let mut vehicle = Vehicle::default();
    let signer = Signer::new(&SigningKey::from_bytes([7; 32]), 0);
    let mut raw_reader = MavlinkReader::new(data);
    for _ in 0..64 {
        match raw_reader.read_any_raw_message::<MavMessage>() {
            Ok(raw) => {
                let _ = signer.check(&raw);
                if let Some((from, msg)) = parse(&raw) {
                    vehicle.hear(from, msg);
                }
            }
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => continue,
        }
    }
    let mut reader = MavlinkReader::new(data);
    for _ in 0..64 {
        match reader.read_any_message::<MavMessage>() {
            Ok((h, msg)) => {
                vehicle.hear((h.system_id as u8, h.component_id), msg);
            }
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => continue,
        }
    }
    // A frame without its checksum (incompatibility flags, then the frame from its
    // sequence number on), decoded field by field as the crate would.
    let flags = data.first().copied().unwrap_or(0);
    let rest = data.get(1..).unwrap_or(&[]);
    if let Ok(frame) =
        mavlink::MavFrame::<MavMessage>::deser_with_flags(mavlink::MavlinkVersion::V2, flags, rest)
    {
        vehicle.hear((frame.header.system_id as u8, frame.header.component_id), frame.msg);
    }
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
});
