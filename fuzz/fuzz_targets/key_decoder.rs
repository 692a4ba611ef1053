//! Terminal input bytes, split at any point across reads: never a panic, and nothing
//! piles up in the decoder (an unfinished sequence is at most a key's length).
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::ui::decode::Decoder;

fuzz_target!(|data: &[u8]| {
    let split = data.first().map_or(0, |b| *b as usize) % (data.len() + 1);
    let mut d = Decoder::default();
    let mut keys = d.feed(&data[..split]);
    keys.extend(d.feed(&data[split..]));
    assert!(keys.len() <= data.len(), "more keys than bytes");
    assert!(d.pending_len() <= 32, "{} bytes pending", d.pending_len());
});
