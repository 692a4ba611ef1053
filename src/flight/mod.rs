//! The flight core: the mode machine, command arbitration, the view finder's phases,
//! capture, and the one writer of Stick commands. The UI and the headless runner only
//! send it Intents and read its Snapshots. Abort and manual input win over everything.
//! `core/` is in parts (intents, the finder's side, failsafe actions and the fence, the
//! Snapshot); `failsafes.rs` watches the link, battery, vision and operator and returns
//! actions; `capture.rs` and `sink.rs` are its outputs; `live.rs` and `headless.rs`
//! drive it.
//!
//! Imports: drone, compose, config, vision, finder, link.
//! Never record, sim or ui: photos and recordings are sinks, and cores are put together
//! at the edge (`commands::setup`).

pub mod capture;
pub mod core;
pub mod driver;
pub mod events;
pub mod failsafes;
pub mod headless;
pub mod intent;
pub mod live;
pub mod mode;
pub mod operator;
pub mod sink;
pub mod snapshot;
pub mod viewfinder;
pub mod vision_worker;

pub use self::core::{CoreConfig, Detector, FlightCore};

pub use events::{Event, EventKind};
pub use intent::Intent;
pub use mode::{Mode, Phase};
pub use snapshot::Snapshot;
