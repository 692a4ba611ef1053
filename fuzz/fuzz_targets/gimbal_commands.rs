//! MAVLink to the emulated gimbal: any datagram read as frames (a stream, and a frame
//! decoded field by field without its checksum), each message handed to the gimbal
//! manager from the sender it names, then time passing. The gimbal never panics, its
//! angles stay finite and within its range whatever it was told, and whatever it
//! answers can be sent.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::MavlinkReader;
use skyframe::proto::mavlink::common::MavMessage;
use skyframe::sim::emulate::mavlink::gimbal::{Gimbal, PITCH_DEG, YAW_DEG};

fn hand(g: &mut Gimbal, from: (u8, u8), msg: &MavMessage, now: f64) {
    if let Some(out) = g.handle(from, msg, now) {
        for (_, m) in out {
            let mut raw = mavlink::MAVLinkV2MessageRaw::new();
            raw.serialize_message(mavlink::MavHeader::default(), &m);
        }
    }
    g.step(0.05);
    let (p, y) = (g.pitch_deg(), g.yaw_deg());
    assert!(p.is_finite() && (PITCH_DEG.0..=PITCH_DEG.1).contains(&p), "pitch {p}");
    assert!(y.is_finite() && (YAW_DEG.0..=YAW_DEG.1).contains(&y), "yaw {y}");
}

fuzz_target!(|data: &[u8]| {
    let mut g = Gimbal::new(-8.0, 60.0);
    let mut reader = MavlinkReader::new(data);
    let mut now = 0.0;
    for _ in 0..64 {
        match reader.read_any_message::<MavMessage>() {
            Ok((h, msg)) => {
                let sender = (u8::try_from(h.system_id).unwrap_or(u8::MAX), h.component_id);
                hand(&mut g, sender, &msg, now);
            }
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => continue,
        }
        now += 0.05;
        g.stream(now);
    }
    let flags = data.first().copied().unwrap_or(0);
    let rest = data.get(1..).unwrap_or(&[]);
    if let Ok(frame) =
        mavlink::MavFrame::<MavMessage>::deser_with_flags(mavlink::MavlinkVersion::V2, flags, rest)
    {
        let h = frame.header;
        let sender = (u8::try_from(h.system_id).unwrap_or(u8::MAX), h.component_id);
        hand(&mut g, sender, &frame.msg, now);
    }
});
