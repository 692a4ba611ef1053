//! What the drivers feed besides the screen: every intent and every tick's Snapshot go to
//! the flight's sinks (the recorder is one). A sink is given a `SinkContext`, not the
//! core: it may tell of a failure, or of a recording started or stopped, and read the
//! event log; it can never fly.

use super::events::EventReader;
use super::{FlightCore, Intent, Snapshot};

/// Fed by a driver with a flight's intents and Snapshots.
pub trait FlightSink: Send {
    /// An intent, just before the core takes it.
    fn intent(&mut self, ctx: &mut SinkContext<'_>, intent: &Intent);
    /// The Snapshot published after a tick.
    fn tick(&mut self, ctx: &mut SinkContext<'_>, snapshot: &Snapshot);
    /// The flight is over (the drone is down, or the driver gave up waiting).
    fn finish(&mut self, _ctx: &mut SinkContext<'_>) {}
}

/// The reporting calls a sink may make on the flight core, and nothing else.
pub struct SinkContext<'a> {
    core: &'a mut FlightCore,
}

impl<'a> SinkContext<'a> {
    /// The context of `core`'s sinks.
    pub fn of(core: &'a mut FlightCore) -> SinkContext<'a> {
        SinkContext { core }
    }

    /// The link's clock.
    pub fn now(&self) -> f64 {
        self.core.now()
    }

    /// Logs an error event.
    pub fn report_error(&mut self, message: &str) {
        self.core.report_error(message);
    }

    /// Logs a warning event.
    pub fn report_warning(&mut self, message: &str) {
        self.core.report_warning(message);
    }

    /// Logs where a recording goes, once its folder is made.
    pub fn note_recording(&mut self, note: &str) {
        self.core.note_recording(note);
    }

    /// Says where the flight is being recorded (None: not recorded), for the screen.
    pub fn set_recording(&mut self, to: Option<String>) {
        self.core.set_recording(to);
    }

    /// A reader of the events logged from now on.
    pub fn events_from_now(&self) -> EventReader {
        self.core.event_log().reader_from_now()
    }
}
