//! MAVLink about the vehicle's gimbal, as the station hears it: any datagram read as
//! frames, each message heard from the gimbal device (component 154) and from the
//! autopilot's gimbal manager, then the station's gimbal control asked for a pitch made
//! of the same bytes. Nothing panics; the report the core sees stays finite with its
//! pitch range in order; every pitch the station sends is a finite angle inside the
//! reported range, and every message it sends can be serialised.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mavlink::MavlinkReader;
use skyframe::link::mavlink::components::Components;
use skyframe::link::mavlink::gimbal_control::GimbalControl;
use skyframe::proto::mavlink::common::MavMessage;
use std::time::{Duration, Instant};

const STATION: (u8, u8) = (255, 190);

fuzz_target!(|data: &[u8]| {
    let mut c = Components::default();
    let mut control = GimbalControl::default();
    let t0 = Instant::now();
    let mut reader = MavlinkReader::new(data);
    for i in 0..64u64 {
        let msg = match reader.read_any_message::<MavMessage>() {
            Ok((_, msg)) => msg,
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => continue,
        };
        c.hear_component(154, &msg);
        c.hear_manager(&msg);
        let report = c.gimbal(STATION);
        if let Some(g) = report {
            assert!(g.pitch_min_deg.is_finite() && g.pitch_max_deg.is_finite());
            assert!(g.pitch_min_deg < g.pitch_max_deg);
            assert!(g.pitch_deg.is_none_or(f64::is_finite));
        }
        let now = t0 + Duration::from_millis(100 * i);
        let ask = data
            .get(i as usize..i as usize + 8)
            .map_or(0.0, |b| f64::from_le_bytes(b.try_into().unwrap()));
        let _ = control.point(ask, report, now);
        let (out, _) = control.due((1, 1), STATION, report, now);
        if let Some(m) = out {
            if let (MavMessage::GIMBAL_MANAGER_SET_PITCHYAW(p), Some(g)) = (&m, report) {
                let deg = (p.pitch as f64).to_degrees();
                assert!(deg.is_finite(), "{deg}");
                assert!(
                    deg >= g.pitch_min_deg - 0.01 && deg <= g.pitch_max_deg + 0.01,
                    "{deg} outside {:?}",
                    (g.pitch_min_deg, g.pitch_max_deg)
                );
            }
            let mut raw = mavlink::MAVLinkV2MessageRaw::new();
            raw.serialize_message(mavlink::MavHeader::default(), &m);
        }
    }
});
