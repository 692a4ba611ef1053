//! What the drivers feed besides the screen: every intent and every tick's Snapshot go to
//! the flight's sinks (the recorder is one). A sink may tell the core of a failure, or of
//! a recording started or stopped, through the core's reporting calls; it never flies.

use super::{FlightCore, Intent, Snapshot};

/// Fed by a driver with a flight's intents and Snapshots.
pub trait FlightSink: Send {
    /// An intent, just before the core takes it.
    fn intent(&mut self, core: &mut FlightCore, intent: &Intent);
    /// The Snapshot published after a tick.
    fn tick(&mut self, core: &mut FlightCore, snapshot: &Snapshot);
    /// The flight is over (the drone is down, or the driver gave up waiting).
    fn finish(&mut self, _core: &mut FlightCore) {}
}
