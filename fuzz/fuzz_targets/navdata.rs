//! AR.Drone navdata packets: parse never panics, and a parsed demo option is finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::proto::ardrone::navdata;

fuzz_target!(|data: &[u8]| {
    if let Ok(nav) = navdata::parse(data) {
        if let Some(d) = nav.demo {
            let floats = [d.theta, d.phi, d.psi, d.v_mm_s[0], d.v_mm_s[1], d.v_mm_s[2]];
            assert!(floats.iter().all(|f| f.is_finite()), "{d:?}");
        }
        // What parses, builds back to a packet that parses the same.
        let again = navdata::parse(&navdata::build(&nav)).expect("a built packet parses");
        assert_eq!(again.state, nav.state);
        assert_eq!(again.sequence, nav.sequence);
    }
});
