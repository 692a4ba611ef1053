//! The station's side of the camera protocol and MAVLink FTP: its camera client, with
//! a still asked for, hears the input as a run of the camera's messages, each tagged by
//! a byte (CAMERA_IMAGE_CAPTURED, FILE_TRANSFER_PROTOCOL, COMMAND_ACK or time passing)
//! and parsed as the link parses them. It never panics; every FTP request it sends goes
//! to the camera's system and holds at most a packet's data; every still it hands back
//! is one asked for, once; and the still asked for has come or failed by the end of its
//! budget. A download fed the same bytes as FTP replies never holds more than its file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::{Message, MavlinkVersion};
use skyframe::link::mavlink::camera::{CameraClient, Out};
use skyframe::link::mavlink::ftp_client::{Download, Step};
use skyframe::link::STILL_BUDGET_S;
use skyframe::proto::mavlink::common::MavMessage;
use skyframe::proto::mavlink_ftp::{Packet, MAX_DATA, PAYLOAD_LEN};

const CAM: (u8, u8) = (1, 100);

/// The message a tag names: its id and payload length.
fn kind(tag: u8) -> Option<(u32, usize)> {
    match tag % 4 {
        0 => Some((263, 255)),
        1 => Some((110, 254)),
        2 => Some((77, 10)),
        _ => None,
    }
}

fuzz_target!(|data: &[u8]| {
    let mut client = CameraClient::default();
    let mut download = Download::new("/DCIM/IMG_0000.jpg", 0);
    let _ = download.start();
    let mut asked = vec![1u32, 2];
    let mut outs = client.trigger(1, CAM, 0.0);
    outs.extend(client.trigger(2, CAM, 0.0));
    let mut now = 0.0;
    let mut rest = data;
    loop {
        for out in outs.drain(..) {
            match out {
                Out::Send(MavMessage::FILE_TRANSFER_PROTOCOL(f)) => {
                    assert_eq!(f.target_system, CAM.0);
                    let p = Packet::parse(&f.payload[..PAYLOAD_LEN]).expect("our request parses");
                    assert!(p.data.len() <= MAX_DATA);
                }
                Out::Send(_) => {}
                Out::Done(r) => {
                    let at = asked.iter().position(|t| *t == r.ticket);
                    assert!(at.is_some(), "a still not asked for, or twice: {}", r.ticket);
                    asked.remove(at.unwrap_or_default());
                }
            }
        }
        let Some((&tag, tail)) = rest.split_first() else {
            break;
        };
        let Some((id, len)) = kind(tag) else {
            now += f64::from(tag) / 32.0;
            outs = client.on_tick(CAM, now);
            rest = tail;
            continue;
        };
        let take = len.min(tail.len());
        let (payload, next) = tail.split_at(take);
        rest = next;
        let mut full = payload.to_vec();
        full.resize(len, 0);
        let Ok(msg) = MavMessage::parse(MavlinkVersion::V2, id, &full) else {
            outs = vec![];
            continue;
        };
        if let MavMessage::FILE_TRANSFER_PROTOCOL(f) = &msg {
            if let Ok(p) = Packet::parse(&f.payload[..PAYLOAD_LEN]) {
                if let Step::Done(bytes) = download.on_reply(&p) {
                    assert!(bytes.len() <= skyframe::link::mavlink::ftp_client::MAX_FILE as usize);
                }
                assert!(download.received() <= download.size().unwrap_or(0) as u64);
            }
        }
        outs = client.on_message(CAM, &msg, now);
    }
    // Time runs out for whatever is still in hand: both stills are accounted for.
    for _ in 0..2 {
        now += STILL_BUDGET_S + 1.0;
        for out in client.on_tick(CAM, now) {
            if let Out::Done(r) = out {
                asked.retain(|t| *t != r.ticket);
            }
        }
    }
    assert!(asked.is_empty(), "stills never accounted for: {asked:?}");
});
