//! The wire formats, pure and fuzzed: the AR.Drone's AT commands, navdata and PaVE
//! video framing, the Tello's commands and state string, MAVLink's modes and masks, its
//! message signing, its camera protocol's values and its FTP packets, and H.264 over
//! RTP. No sockets (the signing reads the clock for its timestamps): `link/` and the
//! emulators in `sim/emulate` both speak through here.
//!
//! Imports: drone.

pub mod ardrone;
pub mod mavlink;
pub mod mavlink_camera;
pub mod mavlink_ftp;
pub mod mavlink_signing;
pub mod rtp;
pub mod tello;
