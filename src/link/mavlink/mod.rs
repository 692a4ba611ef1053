//! MAVLink vehicles (PX4, ArduPilot) through the `mavlink` crate: the connection, the
//! heartbeat, commands with their acknowledgements, setpoints, and the vehicle's state
//! as telemetry, and message signing (the protocol's facts are in `proto::mavlink`).
//! Only its own vehicle is believed: `peer` locks onto it, `transport` keeps the UDP
//! socket so that frames go to it alone.

pub mod camera;
pub mod components;
pub mod ftp_client;
pub mod gimbal_control;
pub mod inbound;
pub mod link;
pub mod peer;
pub mod signing;
pub mod transport;
pub mod vehicle;
