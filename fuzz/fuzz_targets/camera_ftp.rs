//! The camera protocol and MAVLink FTP, both ends: any bytes as an FTP payload parse
//! or are refused without a panic, and what parses encodes back to itself; any text as
//! a file URL, and any seven parameters as a capture request, come out in range. Then
//! the emulated camera (holding one still) hears the input as a run of messages, each
//! a FILE_TRANSFER_PROTOCOL or a COMMAND_LONG (a tag byte, then the payload): it never
//! panics, every FTP reply is a packet addressed back to the sender that answers its
//! request with a sequence number one on (a burst's count on from there), and no reply
//! carries more than a packet's data.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::{Message, MavlinkVersion};
use skyframe::drone::{CameraSpec, FlightState, Telemetry};
use skyframe::proto::mavlink::common::MavMessage;
use skyframe::proto::mavlink_camera::{CaptureRequest, FileUrl};
use skyframe::proto::mavlink_ftp::{Opcode, Packet, MAX_DATA, PAYLOAD_LEN};
use skyframe::sim::emulate::mavlink::camera::{Camera, Taken};

const GCS: (u8, u8) = (255, 190);

fn camera() -> Camera {
    let mut cam = Camera::new(CameraSpec::default());
    let capture = MavMessage::parse(
        MavlinkVersion::V2,
        76,
        &command_long(2000, [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
    )
    .expect("a capture command");
    cam.handle(&capture, GCS, 0, 0.0);
    let tel = Telemetry {
        t: 0.0,
        state: FlightState::Flying,
        altitude: 1.0,
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
        velocity: [0.0; 3],
        battery: 50.0,
        position: Some([0.0, 0.0, 1.0]),
        gps: None,
        vehicle: None,
        health: Default::default(),
    };
    let taken = Taken {
        time_boot_ms: 0,
        time_utc_us: 0,
        tel,
    };
    for order in cam.take_orders() {
        cam.developed(order, &taken, Ok((0..600u32).map(|i| i as u8).collect()));
    }
    cam
}

/// COMMAND_LONG's payload: seven params, the command, target 1/100, confirmation.
fn command_long(command: u16, p: [f32; 7]) -> Vec<u8> {
    let mut out = Vec::new();
    for v in p {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&command.to_le_bytes());
    out.extend_from_slice(&[1, 100, 0]);
    out
}

fuzz_target!(|data: &[u8]| {
    if let Ok(p) = Packet::parse(data) {
        assert!(p.data.len() <= MAX_DATA);
        assert_eq!(Packet::parse(&p.encode()).as_ref(), Ok(&p));
    }
    if let Some(u) = FileUrl::parse(&String::from_utf8_lossy(data)) {
        assert!(u.path.starts_with('/'));
        assert_eq!(FileUrl::parse(&u.write()), Some(u));
    }
    let mut p = [0f32; 7];
    for (i, c) in data.chunks_exact(4).take(7).enumerate() {
        p[i] = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    }
    let r = CaptureRequest::of(&p);
    assert!(r.interval_s.is_finite() && (0.0..=3600.0).contains(&r.interval_s));

    let mut cam = camera();
    let mut rest = data;
    let mut now = 0.0;
    while let Some((&tag, tail)) = rest.split_first() {
        let (id, len) = if tag % 2 == 0 { (110, 254) } else { (76, 33) };
        let take = len.min(tail.len());
        let (payload, next) = tail.split_at(take);
        rest = next;
        now += f64::from(tag) / 64.0;
        let mut full = payload.to_vec();
        full.resize(len, 0);
        let Ok(msg) = MavMessage::parse(MavlinkVersion::V2, id, &full) else {
            continue;
        };
        let request = match &msg {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => Some(f.payload),
            _ => None,
        };
        let replies = cam.handle(&msg, GCS, 0, now);
        for (i, reply) in replies.iter().enumerate() {
            let MavMessage::FILE_TRANSFER_PROTOCOL(f) = reply else {
                assert!(request.is_none(), "an FTP request answered with {reply:?}");
                continue;
            };
            assert_eq!((f.target_system, f.target_component), GCS);
            let req = request.expect("an FTP reply to an FTP request");
            let seq = u16::from_le_bytes([req[0], req[1]]);
            let out = Packet::parse(&f.payload[..PAYLOAD_LEN]).expect("a reply parses");
            assert!(matches!(out.op(), Some(Opcode::Ack | Opcode::Nak)), "{out:?}");
            assert_eq!(out.req_opcode, req[3]);
            assert_eq!(out.seq, seq.wrapping_add(1 + i as u16));
        }
    }
});
