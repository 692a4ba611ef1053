//! Which kind of drone a link talks to: the CLI's `--link` and a profile's
//! `link.protocol` both read it.

use serde::{Deserialize, Serialize};

/// Which kind of drone a link talks to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LinkKind {
    /// The built-in simulator.
    Sim,
    /// Parrot AR.Drone 2.0.
    Ardrone,
    /// DJI/Ryze Tello (SDK 2.0).
    Tello,
    /// A MAVLink vehicle (PX4 or ArduPilot).
    Mavlink,
}

impl LinkKind {
    /// Every kind, in the order help and errors list them.
    pub const ALL: [LinkKind; 4] = [
        LinkKind::Sim,
        LinkKind::Ardrone,
        LinkKind::Tello,
        LinkKind::Mavlink,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            LinkKind::Sim => "sim",
            LinkKind::Ardrone => "ardrone",
            LinkKind::Tello => "tello",
            LinkKind::Mavlink => "mavlink",
        }
    }

    /// The kind of a CLI or profile name.
    pub fn from_name(name: &str) -> Option<LinkKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}
