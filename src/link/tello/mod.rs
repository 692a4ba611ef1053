//! The DJI/Ryze Tello (SDK 2.0): text commands over UDP with `ok`/`error` replies, the
//! state string and raw H.264 on the ground station's ports (the formats are in
//! `proto::tello`).

pub mod flight;
pub mod link;
