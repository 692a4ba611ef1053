//! What a flight keeps: for now the photo store (JPEG and JSON sidecar, written so that
//! a crash never leaves half a photo). This room may use `sim::render::Image` and
//! `vision` for encoding, never `flight` or `ui`.

pub mod clock;
pub mod photos;
