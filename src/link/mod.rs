//! One trait for a drone: take off, land, cut motors, send a Stick, read telemetry and
//! the newest frame, and let time pass on the link's own clock. `ardrone`, `tello`
//! and `mavlink` speak real drones' protocols (`net_link` is the part of `Link` they
//! share, `net` the pieces it is made of: the wall clock, health counters, the sender's
//! wake-up, address rules; `video` the H.264 decoder). Their sockets, timers, retries and keep-alives are tasks on one tokio
//! runtime (`runtime`), cancelled when the link is dropped; the `Link` methods the
//! flight core calls from its own thread only take locks and send on channels.
//!
//! Imports: drone, config, proto.
//! Never sim: the simulator is a link of its own, in `sim/`.

pub mod ardrone;
pub mod mavlink;
pub mod net;
pub mod net_link;
pub mod runtime;
pub mod tello;
pub mod video;

use crate::drone::{Frame, LinkKind, Stick, StillResult, Telemetry};

/// The drone's usual address for a kind of link.
pub fn default_addr(kind: LinkKind) -> &'static str {
    match kind {
        LinkKind::Sim => "",
        LinkKind::Ardrone => ardrone::link::DEFAULT_HOST,
        LinkKind::Tello => tello::link::DEFAULT_HOST,
        LinkKind::Mavlink => mavlink::link::DEFAULT_ADDR,
    }
}

/// Opens a link of `kind` to `addr` (not the simulator, which needs a scene: `sim::link`);
/// `rates` say what a full stick does, for links that fly velocities; `signing` is a
/// MAVLink vehicle's signing key.
pub fn connect(
    kind: LinkKind,
    addr: &str,
    rates: crate::config::profiles::Rates,
    signing: Option<crate::proto::mavlink_signing::SigningKey>,
) -> Result<Box<dyn Link>, LinkError> {
    match kind {
        LinkKind::Sim => Err(LinkError::Setup(
            "the simulator is not a network link".into(),
        )),
        LinkKind::Ardrone => Ok(Box::new(ardrone::link::ArdroneLink::connect(addr)?)),
        LinkKind::Tello => Ok(Box::new(tello::link::TelloLink::connect(addr)?)),
        LinkKind::Mavlink => Ok(Box::new(mavlink::link::MavlinkLink::connect(
            addr, rates, signing,
        )?)),
    }
}

/// A link failure.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The link cannot do this now.
    #[error("{0}")]
    Refused(String),
    /// Sockets or files failed.
    #[error("link I/O: {0}")]
    Io(#[from] std::io::Error),
    /// Setting up the link failed.
    #[error("{0}")]
    Setup(String),
    /// The drone's address names no IPv4 host.
    #[error("{0}")]
    Address(#[from] net::AddressError),
}

/// What a link tells the flight core of its own accord.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkNote {
    /// A command failed or was refused, with the drone's reason where it gave one.
    Error(String),
    /// Something the operator should know that is not a failure (no signing, strangers
    /// on the network, readings dropped).
    Warning(String),
    /// The vehicle left the mode that flies the station's sticks (a MAVLink autopilot
    /// dropping out of OFFBOARD or GUIDED): auto must stop, and the mode is not asked
    /// for again.
    ControlLost(String),
    /// The drone restarted (how the link knows, in words): it is on the ground with its
    /// motors off, whatever the station thought.
    Restarted(String),
}

/// A drone, real or simulated.
pub trait Link: Send {
    /// A short name and address for the status bar.
    fn describe(&self) -> String;
    /// Starts a take-off.
    fn takeoff(&mut self) -> Result<(), LinkError>;
    /// Starts a landing.
    fn land(&mut self) -> Result<(), LinkError>;
    /// Cuts the motors.
    fn emergency(&mut self) -> Result<(), LinkError>;
    /// Sends a stick command, held until the next.
    fn send(&mut self, stick: Stick) -> Result<(), LinkError>;
    /// The newest telemetry sample.
    fn telemetry(&mut self) -> Option<Telemetry>;
    /// The newest frame not yet taken (older ones are dropped).
    fn frame(&mut self) -> Option<Frame>;
    /// Lets `dt` seconds pass on the link's clock (the simulator steps; real links wait).
    fn advance(&mut self, dt: f64) -> Result<(), LinkError>;
    /// The link's clock, s.
    fn now(&self) -> f64;
    /// Whether the drone has been heard from (a real link waits for its first telemetry;
    /// the simulator is there at once).
    fn ready(&mut self) -> bool {
        true
    }
    /// The oldest thing the link noticed in its own tasks and not yet told (a refused
    /// command, a reply that never came, the vehicle taking control back), for the
    /// event log.
    fn take_note(&mut self) -> Option<LinkNote> {
        None
    }
    /// Asks the vehicle's own camera for a still, without waiting: its ticket, `None`
    /// where the link has no camera (nothing to trigger), or why it cannot now. The
    /// still (or why it failed) comes later from `take_still`, within
    /// `STILL_BUDGET_S`.
    fn trigger_still(&mut self) -> Result<Option<u32>, LinkError> {
        Ok(None)
    }
    /// The oldest still triggered that has come (or failed) and was not yet taken.
    fn take_still(&mut self) -> Option<StillResult> {
        None
    }
    /// Points the camera's gimbal at `pitch_deg` (degrees, positive up, clamped to the
    /// range its telemetry reports: `Telemetry::vehicle`'s gimbal). The flight core calls
    /// it every tick it wants the gimbal pointed; a link that streams the angle to the
    /// vehicle stops once the calls stop. A link without a gimbal refuses.
    fn point_gimbal(&mut self, pitch_deg: f64) -> Result<(), LinkError> {
        let _ = pitch_deg;
        Err(LinkError::Refused(
            "this drone has no gimbal the station can point".into(),
        ))
    }
}

/// Seconds from a still's trigger to its bytes downloaded, beyond which it has failed.
pub const STILL_BUDGET_S: f64 = 10.0;
