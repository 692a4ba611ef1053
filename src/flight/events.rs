//! The event log: everything the operator should know about, in flight time order. The
//! core appends to one shared `EventLog`; every reader (the screen, the recorder, the
//! headless summary) reads it whole from its own cursor, so none misses an event
//! however far it falls behind.

use parking_lot::RwLock;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The kinds of `cli.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Motors armed.
    Armed,
    /// Take-off started.
    Takeoff,
    /// A subject came into view.
    SubjectFound,
    /// The subject left the view during a search.
    SubjectLost,
    /// The search converged.
    Converged,
    /// A photo was saved.
    Captured,
    /// The vehicle's camera's still was kept beside its photo.
    Still,
    /// The view changed after capture: searching again.
    SearchRestarted,
    /// The operator took the sticks.
    Manual,
    /// Landing started.
    Landing,
    /// On the ground.
    Landed,
    /// Telemetry or video went silent.
    LinkLost,
    /// Telemetry and video are back.
    LinkRestored,
    /// Battery low: warning.
    BatteryLow,
    /// Battery critical: landing.
    BatteryCritical,
    /// A stick pushing out of the flight volume was cut.
    Geofence,
    /// The operator's terminal went away.
    OperatorLost,
    /// No observation from the vision worker.
    VisionStalled,
    /// Motors cut.
    Emergency,
    /// Something the operator should know that is not a failure (an unsigned MAVLink
    /// link, strangers on the network, readings not believed).
    Warning,
    /// Which detector finds the subjects, and why (at set-up).
    Detector,
    /// The operator changed a setting in flight: the style or the strategy.
    Setting,
    /// A recording started: its name and folder.
    Recording,
    /// Something failed.
    Error,
}

/// One entry of the log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Flight seconds.
    pub t: f64,
    /// What happened.
    pub kind: EventKind,
    /// In words.
    pub detail: String,
}

/// The flight's events, shared between the core (which appends) and its readers.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    events: Arc<RwLock<Vec<Event>>>,
}

impl EventLog {
    /// Appends an event (the core does, and only the core).
    pub(super) fn push(&self, event: Event) {
        self.events.write().push(event);
    }

    /// Events logged so far.
    pub fn len(&self) -> usize {
        self.events.read().len()
    }

    /// Whether nothing has been logged yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A reader of every event, from the first.
    pub fn reader(&self) -> EventReader {
        EventReader {
            log: self.clone(),
            next: 0,
        }
    }

    /// A reader of the events logged from now on.
    pub fn reader_from_now(&self) -> EventReader {
        EventReader {
            next: self.len(),
            log: self.clone(),
        }
    }
}

/// One reader's cursor on the event log.
#[derive(Debug, Clone)]
pub struct EventReader {
    log: EventLog,
    next: usize,
}

impl EventReader {
    /// The events logged since the last read, in order.
    pub fn read(&mut self) -> Vec<Event> {
        let events = self.log.events.read();
        let new = events[self.next.min(events.len())..].to_vec();
        self.next = events.len();
        new
    }
}
