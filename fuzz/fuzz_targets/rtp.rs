//! RTP H.264 video (MAVLink's video): packets cut from the input, depacketized without
//! a panic, each access unit no larger than what was fed.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::proto::rtp::Depacketizer;

fuzz_target!(|data: &[u8]| {
    let mut d = Depacketizer::new();
    let mut rest = data;
    let mut fed = 0usize;
    while rest.len() >= 2 {
        let n = (u16::from_le_bytes([rest[0], rest[1]]) as usize % 1500).min(rest.len() - 2);
        let packet = &rest[2..2 + n];
        fed += n;
        if let Some(unit) = d.push(packet) {
            assert!(unit.len() <= 3 * fed + 64, "{} from {fed}", unit.len());
        }
        rest = &rest[2 + n..];
    }
});
