//! What a flight keeps: the photo store (JPEG and JSON sidecar) and recordings (frames
//! and a JSONL stream of everything the core did), both written so that a crash never
//! leaves half a file, and the replay of recordings. This room may use `sim::render`,
//! `vision`, `compose`, `config` and the flight core's types, never `ui`.

pub mod clock;
pub mod exif;
pub mod format;
pub mod photos;
pub mod reader;
pub mod replay;
pub mod writer;
