//! The flight core's modes and the view finder's phases.

use serde::{Deserialize, Serialize};

/// The view finder's phase (viewfinding.md).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Not searching.
    #[default]
    Idle,
    /// No subject: turning to find one.
    Scanning,
    /// The strategy is flying toward a better view.
    Searching,
    /// The search converged (the photo is being taken).
    Converged,
    /// Captured; watching for the view to change.
    Holding,
    /// The subject vanished: going back toward the best pose seen.
    Lost,
    /// The operator has the sticks.
    Manual,
}

impl Phase {
    /// The lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Idle => "idle",
            Phase::Scanning => "scanning",
            Phase::Searching => "searching",
            Phase::Converged => "converged",
            Phase::Holding => "holding",
            Phase::Lost => "lost",
            Phase::Manual => "manual",
        }
    }
}

/// The flight core's mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// On the ground, motors off.
    #[default]
    Disarmed,
    /// On the ground, ready to take off.
    Armed,
    /// Climbing to hover height.
    TakingOff,
    /// In the air, under the operator's sticks (hover when none).
    Manual,
    /// In the air, view finding.
    Auto,
    /// Coming down.
    Landing,
    /// Motors cut.
    Emergency,
}

impl Mode {
    /// Whether the drone is (or may be) in the air.
    pub fn airborne(self) -> bool {
        matches!(
            self,
            Mode::TakingOff | Mode::Manual | Mode::Auto | Mode::Landing
        )
    }
}
