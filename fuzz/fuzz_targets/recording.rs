//! A recording folder: header.json and events.jsonl from the input (split at the first
//! NUL), opened by the reader. Never a panic; what it reads is sane.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::record::format::{HEADER_FILE, LINES_FILE};
use skyframe::record::reader;

fuzz_target!(|data: &[u8]| {
    let (head, lines) = match data.iter().position(|b| *b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (&data[..0], data),
    };
    let dir = tempfile::tempdir().expect("a temp folder");
    std::fs::write(dir.path().join(HEADER_FILE), head).expect("written");
    std::fs::write(dir.path().join(LINES_FILE), lines).expect("written");
    if let Ok(r) = reader::open(dir.path()) {
        // Every frame line it kept points at a file inside the recording.
        for line in &r.lines {
            if let skyframe::record::format::Line::Frame { file, .. } = line {
                assert!(!file.contains(".."));
                assert!(dir.path().join(file).is_file());
            }
        }
    }
});
