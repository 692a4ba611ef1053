//! The Parrot AR.Drone 2.0, the paper's drone: AT commands over UDP, navdata over UDP,
//! PaVE-framed H.264 over TCP (the formats are in `proto::ardrone`).

pub mod link;
