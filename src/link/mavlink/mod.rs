//! MAVLink vehicles (PX4, ArduPilot) through the `mavlink` crate: the connection, the
//! heartbeat, commands with their acknowledgements, setpoints, and the vehicle's state
//! as telemetry, and message signing (the protocol's facts are in `proto::mavlink`).

pub mod link;
pub mod signing;
pub mod vehicle;
