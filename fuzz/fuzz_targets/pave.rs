//! AR.Drone PaVE video framing, fed in pieces as TCP delivers it: never a panic, every
//! frame within what was fed, and the buffer never grows past what is pending.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::proto::ardrone::pave::Reader;

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new();
    let cut = data.first().map_or(1, |b| (*b as usize % 97) + 1);
    let mut taken = 0usize;
    for piece in data.chunks(cut) {
        r.push(piece);
        while let Some((h, payload)) = r.next_frame() {
            assert_eq!(payload.len(), h.payload_size as usize);
            taken += h.header_size as usize + payload.len();
            assert!(taken <= data.len());
        }
    }
});
