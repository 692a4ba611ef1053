//! What the operator (or a failsafe, or a script) asks of the flight core.

use crate::finder::StrategyKind;
use crate::link::Stick;

/// A request to the flight core. Only the flight core turns these into commands.
#[derive(Debug, Clone, PartialEq)]
pub enum Intent {
    /// Arm the motors (on the ground).
    Arm,
    /// Disarm (on the ground).
    Disarm,
    /// Take off to hover height.
    TakeOff,
    /// Land where it is.
    Land,
    /// Start automatic view finding.
    StartAuto,
    /// Stop automatic view finding: hover, manual.
    StopAuto,
    /// Use this style from now on.
    SetStyle(String),
    /// Use this strategy from now on (restarts a running search).
    SetStrategy(StrategyKind),
    /// A manual stick (held for a short while, then hover).
    Manual(Stick),
    /// Abort to manual: hover now, leave auto.
    Abort,
    /// Save a photo of the current frame now.
    Capture,
    /// Cut the motors (the UI has already asked the operator to confirm).
    Emergency,
    /// Start recording (the live flight's recorder takes it; the core ignores it).
    StartRecording,
    /// Stop recording.
    StopRecording,
    /// The operator's terminal went away (SIGHUP, SSH dropped): hover, then land after
    /// the grace period unless another intent comes first.
    OperatorLost,
}
