//! The Tello state string: never a panic, and every value parsed is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::proto::tello::state;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = state::parse(data) {
        let v = [s.pitch, s.roll, s.yaw, s.vgx, s.vgy, s.vgz, s.h, s.bat];
        assert!(v.iter().all(|x| x.is_finite()), "{s:?}");
    }
});
