//! Why the core did not do what an intent asked: each refusal's words are written here
//! once, and the intent handlers return them; the core logs them as error events.

use crate::link::LinkError;

/// An intent the core refused, and why.
#[derive(Debug, thiserror::Error)]
pub enum Refusal {
    /// Arm with no drone answering on the link.
    #[error("no drone: nothing has answered on {link} ({}); check that it is on and on this network", silence(*.silent_s))]
    NoDrone {
        /// The link, as the status bar names it.
        link: String,
        /// Seconds without telemetry (infinite: never heard).
        silent_s: f64,
    },
    /// Arm when already armed (or flying).
    #[error("already armed")]
    AlreadyArmed,
    /// Disarm in the air.
    #[error("cannot disarm in the air: land first")]
    DisarmInTheAir,
    /// Take-off with the battery critical.
    #[error("take-off refused: the battery is at or below {land_pct:.0} % (failsafe.battery_land_pct); charge or swap it")]
    TakeOffBatteryCritical {
        /// The profile's landing threshold, percent.
        land_pct: f64,
    },
    /// The link refused the take-off.
    #[error("take-off refused: {0}")]
    TakeOffFailed(LinkError),
    /// Take-off before arming.
    #[error("arm first (A), then take off")]
    ArmFirst,
    /// Take-off while landing.
    #[error("landing: take off again once it is on the ground")]
    TakeOffWhileLanding,
    /// Take-off while falling after a motor cut.
    #[error("the motors were cut: take off again once it is on the ground")]
    TakeOffAfterCut,
    /// Take-off in the air.
    #[error("already in the air")]
    AlreadyInTheAir,
    /// The link refused the landing.
    #[error("land refused: {0}")]
    LandFailed(LinkError),
    /// Land while landing.
    #[error("already landing")]
    AlreadyLanding,
    /// Land on the ground.
    #[error("on the ground already: nothing to land")]
    NothingToLand,
    /// Auto with the link lost.
    #[error("the link is lost: auto view finding waits for it to come back")]
    AutoLinkLost,
    /// Auto while the vehicle's autopilot has control.
    #[error("the vehicle's autopilot has control, not the station: auto view finding is off until the next take-off")]
    AutoControlLost,
    /// Auto with the battery critical.
    #[error("the battery is critical: auto view finding is off until it is swapped")]
    AutoBatteryCritical,
    /// Auto while landing.
    #[error("landing: auto view finding starts in the air")]
    AutoWhileLanding,
    /// Auto on the ground.
    #[error("take off first: auto view finding starts in the air")]
    AutoOnTheGround,
    /// A stick during the take-off climb.
    #[error("taking off: the sticks work once it hovers")]
    SticksTakingOff,
    /// A stick on the ground.
    #[error("the sticks fly only in the air: arm (A) and take off (T) first")]
    SticksOnTheGround,
    /// An emergency stop with the motors off.
    #[error("the motors are not running: nothing to cut")]
    NothingToCut,
    /// A capture before any frame came.
    #[error("no frame yet: nothing captured")]
    NoFrame,
    /// A tilt by hand with no gimbal that answers.
    #[error("no gimbal to tilt: this camera is fixed, or its gimbal does not answer")]
    NoGimbal,
}

/// How long the drone has been silent, in words.
fn silence(silent_s: f64) -> String {
    if silent_s.is_finite() {
        format!("silent for {silent_s:.0} s")
    } else {
        "never heard".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_says_what_to_do() {
        let never = Refusal::NoDrone {
            link: "tello 127.0.0.1".into(),
            silent_s: f64::INFINITY,
        };
        assert_eq!(
            never.to_string(),
            "no drone: nothing has answered on tello 127.0.0.1 (never heard); check that it is on and on this network"
        );
        let silent = Refusal::NoDrone {
            link: "sim".into(),
            silent_s: 4.2,
        };
        assert!(silent.to_string().contains("(silent for 4 s)"));
        let low = Refusal::TakeOffBatteryCritical { land_pct: 10.0 };
        assert!(low.to_string().contains("at or below 10 %"), "{low}");
    }
}
