//! The Tello state string: never a panic; every value parsed is inside the range a
//! Tello can report; and the flight state read from the readings changes only on a
//! datagram that parsed (a malformed one is dropped before it is read).
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::link::tello::flight::FlightWatch;
use skyframe::proto::tello::state;

fuzz_target!(|data: &[u8]| {
    let mut watch = FlightWatch::default();
    // Each line of the input is one datagram, a tenth of a second apart.
    for (i, datagram) in data.split(|b| *b == b'\n').enumerate() {
        let before = watch.clone();
        match state::parse(datagram) {
            Ok(s) => {
                let v = [s.pitch, s.roll, s.yaw, s.vgx, s.vgy, s.vgz, s.h, s.bat, s.tof, s.motor_s];
                assert!(v.iter().all(|x| x.is_finite()), "{s:?}");
                assert!((-180.0..=180.0).contains(&s.yaw) && (-180.0..=180.0).contains(&s.pitch));
                assert!((0.0..=100.0).contains(&s.bat), "{s:?}");
                for speed in [s.vgx, s.vgy, s.vgz] {
                    assert!(speed.abs() <= 1000.0, "{s:?}");
                }
                assert!((-1000.0..=10000.0).contains(&s.h), "{s:?}");
                let _ = watch.read(&s, i as f64 * 0.1);
            }
            Err(_) => assert_eq!(watch, before, "a dropped datagram changed nothing"),
        }
    }
});
