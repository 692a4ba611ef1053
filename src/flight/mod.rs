//! The flight core: the mode machine, command arbitration, capture, and the one writer
//! of Stick commands. The UI and the headless runner only send it Intents and read its
//! Snapshots. Abort and manual input win over everything. `core/` is in parts, each
//! owning its fields: the flight status (mode, home, fence, control lost, auto queued),
//! the sight (what vision saw, the subject count), the photos (outbox, saved, shots);
//! and the core's sides in files of their own (config, intents and their typed
//! refusals, the view finder's side, failsafe actions and the fence, the vehicle's
//! reports, the Snapshot, published once a tick behind an `Arc`; events go on their
//! own stream, `events::EventLog`, which every reader reads whole); `viewfinder.rs` owns the search's phases, best view, burst, lost-subject
//! return and strategy; `failsafes.rs` watches the link, battery, vision and operator
//! and returns actions; `capture.rs` and `sink.rs` are its outputs; `drive.rs` is the
//! one loop body that `live.rs` (wall clock, intents as they come) and `headless.rs`
//! (a scripted mission deciding from Snapshots) both run.
//!
//! Imports: drone, compose, config, vision, finder, link.
//! Never record, sim or ui: photos and recordings are sinks, and cores are put together
//! at the edge (`setup`).

pub mod battery_drain;
pub mod capture;
pub mod core;
pub mod detilt;
pub mod drive;
pub mod events;
pub mod failsafes;
pub mod headless;
pub mod headless_error;
pub mod intent;
pub mod live;
pub mod mode;
pub mod operator;
pub mod sink;
pub mod snapshot;
pub mod trace;
pub mod viewfinder;

pub use self::core::{CoreConfig, FlightCore};

pub use crate::finder::coach::Advice;
pub use events::{Event, EventKind};
pub use intent::Intent;
pub use mode::{Mode, Phase};
pub use snapshot::{Snapshot, TiltShown};
