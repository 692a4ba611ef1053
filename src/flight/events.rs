//! The event log: everything the operator should know about, in flight time order.

use serde::{Deserialize, Serialize};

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
