//! What the operator (or a failsafe, or a script) asks of the flight core.

use crate::compose::Style;
use crate::config::settings::StrategyKind;
use crate::drone::Stick;

/// A request to the flight core. Only the flight core turns these into commands.
#[derive(Clone, PartialEq)]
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
    /// Use this style from now on (resolved from its files before it comes here: the
    /// core reads no file).
    SetStyle(Style),
    /// Use this strategy from now on (restarts a running search).
    SetStrategy(StrategyKind),
    /// A manual stick (held for a short while, then hover).
    Manual(Stick),
    /// Tilt the camera's gimbal by hand by this many degrees (positive up) and hold it
    /// there: manual input, as a stick is.
    Tilt(f64),
    /// Abort to manual: hover now, leave auto.
    Abort,
    /// Save a photo of the current frame now.
    Capture,
    /// Coaching on or off: while flying by hand, the view finder's advice is published
    /// (it never moves the drone).
    Coach(bool),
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

/// As the log and recordings write intents: a style by its name, not its every number.
impl std::fmt::Debug for Intent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Intent::Arm => f.write_str("Arm"),
            Intent::Disarm => f.write_str("Disarm"),
            Intent::TakeOff => f.write_str("TakeOff"),
            Intent::Land => f.write_str("Land"),
            Intent::StartAuto => f.write_str("StartAuto"),
            Intent::StopAuto => f.write_str("StopAuto"),
            Intent::SetStyle(s) => write!(f, "SetStyle({:?})", s.name),
            Intent::SetStrategy(k) => write!(f, "SetStrategy({k:?})"),
            Intent::Manual(s) => write!(f, "Manual({s:?})"),
            Intent::Tilt(d) => write!(f, "Tilt({d:+.1})"),
            Intent::Abort => f.write_str("Abort"),
            Intent::Capture => f.write_str("Capture"),
            Intent::Coach(on) => write!(f, "Coach({on})"),
            Intent::Emergency => f.write_str("Emergency"),
            Intent::StartRecording => f.write_str("StartRecording"),
            Intent::StopRecording => f.write_str("StopRecording"),
            Intent::OperatorLost => f.write_str("OperatorLost"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_style_is_written_by_its_name() {
        let i = Intent::SetStyle(Style::builtin("group").unwrap());
        assert_eq!(format!("{i:?}"), r#"SetStyle("group")"#);
        assert_eq!(format!("{:?}", Intent::TakeOff), "TakeOff");
    }
}
