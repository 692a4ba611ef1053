//! The DJI/Ryze Tello's wire formats (SDK 2.0): text commands on UDP 8889 with `ok`/`error` replies,
//! `rc a b c d` for the sticks, the state string arriving at local UDP 8890, raw H.264
//! (960x720) at local UDP 11111 after `streamon` (facts in `spec/protocols.md`).

pub mod state;

/// Commands and replies: the drone's UDP port.
pub const COMMAND_PORT: u16 = 8889;
/// The state string: the ground station's UDP port.
pub const STATE_PORT: u16 = 8890;
/// Video: the ground station's UDP port.
pub const VIDEO_PORT: u16 = 11111;
/// Video datagrams are at most this long; a shorter one ends a frame.
pub const VIDEO_CHUNK: usize = 1460;

/// The Tello's camera: 960x720, fixed to the airframe (the emulator renders with it;
/// the `tello` profile says the same).
pub const CAMERA: crate::drone::CameraSpec = crate::drone::CameraSpec {
    width: 960,
    height: 720,
    hfov_deg: 70.0,
    tilt_deg: 8.0,
    mount: crate::drone::Mount::Body,
    // No MAVLink camera to take them on the link: its photos are 5 MP.
    still_width: 2592,
    still_height: 1936,
};

/// The `rc` command for a stick: roll (right), pitch (forward), throttle (up), yaw
/// (clockwise), each -100..100.
pub fn rc(s: crate::drone::Stick) -> String {
    let v = |x: f64| (x.clamp(-1.0, 1.0) * 100.0).round() as i32;
    format!(
        "rc {} {} {} {}",
        v(s.roll),
        v(s.pitch),
        v(s.throttle),
        v(s.yaw)
    )
}

/// The stick of an `rc` command, if it is one and well formed.
pub fn parse_rc(cmd: &str) -> Option<crate::drone::Stick> {
    let mut it = cmd.split_whitespace();
    if it.next()? != "rc" {
        return None;
    }
    let mut v = [0.0; 4];
    for x in v.iter_mut() {
        let n: i32 = it.next()?.parse().ok()?;
        if !(-100..=100).contains(&n) {
            return None;
        }
        *x = n as f64 / 100.0;
    }
    if it.next().is_some() {
        return None;
    }
    Some(crate::drone::Stick {
        roll: v[0],
        pitch: v[1],
        throttle: v[2],
        yaw: v[3],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drone::Stick;

    #[test]
    fn rc_round_trips_and_rejects_junk() {
        let s = Stick {
            throttle: 0.5,
            roll: -0.25,
            yaw: 1.0,
            pitch: 0.0,
        };
        assert_eq!(rc(s), "rc -25 0 50 100");
        assert_eq!(parse_rc("rc -25 0 50 100"), Some(s));
        for bad in [
            "rc 1 2 3",
            "rc 1 2 3 4 5",
            "rc 101 0 0 0",
            "rc a b c d",
            "takeoff",
        ] {
            assert_eq!(parse_rc(bad), None, "{bad}");
        }
    }
}
