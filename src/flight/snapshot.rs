//! Everything the screen shows, published by the flight core after every tick.

use super::{Event, Mode, Phase};
use crate::compose::{Layout, Score};
use crate::finder::{StrategyDisplay, StrategyKind};
use crate::link::{Stick, Telemetry};
use std::path::PathBuf;

/// The flight core's state after one tick.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Flight seconds.
    pub t: f64,
    /// Control ticks so far.
    pub ticks: u64,
    /// The link, as the status bar names it.
    pub link: String,
    /// The mode.
    pub mode: Mode,
    /// The view finder's phase.
    pub phase: Phase,
    /// The newest telemetry.
    pub telemetry: Option<Telemetry>,
    /// The newest observation's geometry.
    pub layout: Option<Layout>,
    /// Its score.
    pub score: Score,
    /// The active style's name.
    pub style: String,
    /// The active strategy.
    pub strategy: StrategyKind,
    /// The strategy's state.
    pub display: StrategyDisplay,
    /// The stick sent this tick.
    pub stick: Stick,
    /// The last photo saved.
    pub last_photo: Option<PathBuf>,
    /// The newest events (at most 50).
    pub events: Vec<Event>,
}
