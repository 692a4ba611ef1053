//! What a flight keeps: the photo store (JPEG and JSON sidecar) and recordings (frames
//! and a JSONL stream of everything the core did), both written so that a crash never
//! leaves half a file, and the replay of recordings. The recorder is a sink
//! of the drivers (`sinks.rs`), the photo store a sink of captures.
//!
//! Imports: drone, compose, config, vision, flight.

pub mod catalogue;
pub mod disk;
pub mod exif;
pub mod format;
pub mod photo_queue;
pub mod photos;
pub mod reader;
pub mod replay;
pub mod shelf;
pub mod sinks;
pub mod stills;
pub mod writer;
