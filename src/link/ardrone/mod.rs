//! The Parrot AR.Drone 2.0, the paper's drone: AT commands over UDP 5556, navdata over
//! UDP 5554, PaVE-framed H.264 video over TCP 5555 (facts in `spec/protocols.md`).

pub mod at;
pub mod navdata;
pub mod pave;
