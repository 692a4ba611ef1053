//! The setting types a profile holds, which the rooms that use them import from here:
//! the strategy and search, the failsafes, the geofence, the stick limits and the
//! simulated airframe.

use crate::drone::{Stick, G};
use clap::builder::PossibleValue;
use serde::{Deserialize, Serialize};

/// The strategies, by the names the CLI and UI use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum StrategyKind {
    /// Ours: image-space control toward the style's ideal, then a short refinement.
    #[default]
    Servo,
    /// Nelder-Mead over pose offsets, flown one axis at a time.
    Simplex,
    /// Xiong et al. 2017 as described: Algorithm 1 with the text's step rules (a move
    /// goes on while E rises, its step shrinking; when E falls, back to the better view
    /// and the other way with a smaller step), one axis at a time.
    Paper,
    /// Algorithm 1 of Xiong et al. 2017 alone, as printed.
    #[serde(rename = "paper-alg1")]
    #[value(name = "paper-alg1")]
    PaperAlg1,
    /// Algorithm 1 as skyframe first read it: compounding pitch, overwriting balance.
    #[serde(rename = "paper-tuned")]
    #[value(name = "paper-tuned")]
    PaperTuned,
}

impl StrategyKind {
    /// Every strategy, in the order the UI cycles them.
    pub const ALL: [StrategyKind; 5] = [
        StrategyKind::Servo,
        StrategyKind::Simplex,
        StrategyKind::Paper,
        StrategyKind::PaperAlg1,
        StrategyKind::PaperTuned,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::Servo => "servo",
            StrategyKind::Simplex => "simplex",
            StrategyKind::Paper => "paper",
            StrategyKind::PaperAlg1 => "paper-alg1",
            StrategyKind::PaperTuned => "paper-tuned",
        }
    }

    /// The strategy of a CLI name.
    pub fn from_name(name: &str) -> Option<StrategyKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The next strategy in the UI's cycle.
    pub fn next(self) -> StrategyKind {
        let i = Self::ALL.iter().position(|k| *k == self).unwrap_or(0);
        Self::ALL[(i + 1) % Self::ALL.len()]
    }
}

/// The search's settings (a profile's `[search]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchParams {
    /// Converged only above this E (the paper's tau).
    pub tau: f64,
    /// The paper's delta: every lambda below it to converge.
    pub delta: f64,
    /// Yaw stick while scanning for a subject (the paper's chi_y).
    pub chi_y: f64,
    /// Simplex search intervals (the paper's epsilon): dz m, lateral m, yaw deg, forward m.
    pub intervals: [f64; 4],
    /// Simplex: converged when the vertices' E differ by less than this...
    pub e_tol: f64,
    /// ...and the simplex is smaller than this fraction of the intervals.
    pub pose_tol: f64,
    /// Frames averaged when a strategy evaluates E at a pose.
    pub average_frames: u32,
    /// Most simplex evaluations before flying to the best vertex.
    pub max_evaluations: u32,
    /// A body-mounted camera's observations are moved to where a level camera would
    /// have seen them (from the attitude in telemetry) before the search scores them.
    pub detilt: bool,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            tau: 0.95,
            delta: 0.1,
            chi_y: 0.25,
            intervals: [0.6, 0.8, 20.0, 1.0],
            e_tol: 0.01,
            pose_tol: 0.1,
            average_frames: 5,
            max_evaluations: 14,
            detilt: true,
        }
    }
}

/// The profile's failsafe thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeSettings {
    /// Telemetry or video silent this long, s: the link counts as lost.
    pub link_lost_s: f64,
    /// At or below this battery percentage: a warning.
    pub battery_warn_pct: f64,
    /// At or below this battery percentage: the search stops and the drone lands.
    pub battery_land_pct: f64,
    /// A low battery reading must hold this long, s, before it warns or lands (one
    /// reading of a bad cell or a bad packet is not a low battery; ArduPilot's
    /// BATT_LOW_TIMER does the same).
    pub battery_confirm_s: f64,
    /// No observation from vision this long during auto, s: vision counts as stalled.
    pub vision_stall_s: f64,
    /// No heartbeat from the terminal UI this long, s: the operator counts as lost.
    pub operator_heartbeat_s: f64,
    /// After the operator is lost: seconds of hover before landing.
    pub operator_lost_grace_s: f64,
    /// Ending (quit, SIGTERM, operator lost) with the drone in the air: how long a silent
    /// link is waited for before skyframe stops waiting for the landing, s.
    pub landing_give_up_s: f64,
}

impl Default for FailsafeSettings {
    fn default() -> Self {
        FailsafeSettings {
            link_lost_s: 1.0,
            battery_warn_pct: 30.0,
            battery_land_pct: 15.0,
            battery_confirm_s: 3.0,
            vision_stall_s: 1.0,
            operator_heartbeat_s: 1.0,
            operator_lost_grace_s: 10.0,
            landing_give_up_s: 30.0,
        }
    }
}

/// What the station does when a photo cannot be saved (the profile's
/// `capture.on_save_failure`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SaveFailure {
    /// Keep the photo in memory and save it again every few seconds until it is saved
    /// (free space, a card put back); the flight goes on.
    #[default]
    Retry,
    /// Land: a flight whose photos cannot be kept is not worth going on with.
    Land,
}

impl SaveFailure {
    /// The names a profile uses, with their meaning.
    pub const NAMES: [(&'static str, SaveFailure); 2] =
        [("retry", SaveFailure::Retry), ("land", SaveFailure::Land)];

    /// The setting of a profile's name.
    pub fn from_name(name: &str) -> Option<SaveFailure> {
        Self::NAMES.iter().find(|(n, _)| *n == name).map(|p| p.1)
    }

    /// The profile's name of it.
    pub fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, v)| *v == self)
            .map_or("", |p| p.0)
    }
}

/// The profile's `[gimbal]`: the camera's pitch gimbal, where the station points one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GimbalSettings {
    /// How fast the gimbal turns, degrees/s: the simulator's gimbal and the emulators'.
    pub rate_deg_s: f64,
    /// Whether the built-in simulator flies a pitch gimbal the station points (off: the
    /// camera keeps the scene's fixed tilt).
    pub simulated: bool,
}

impl Default for GimbalSettings {
    fn default() -> Self {
        GimbalSettings {
            rate_deg_s: crate::drone::GIMBAL_RATE_DEG_S,
            simulated: false,
        }
    }
}

impl GimbalSettings {
    /// The simulator's gimbal rate, where it flies one.
    pub fn sim_rate(&self) -> Option<f64> {
        self.simulated.then_some(self.rate_deg_s)
    }
}

/// The profile's geofence limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceLimits {
    /// Highest altitude above the take-off ground, m.
    pub max_altitude_m: f64,
    /// Largest horizontal distance from the take-off point, m.
    pub max_distance_m: f64,
}

impl Default for FenceLimits {
    fn default() -> Self {
        FenceLimits {
            max_altitude_m: 10.0,
            max_distance_m: 30.0,
        }
    }
}

/// The largest stick allowed on each axis (the profile's `limits`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// throttle, roll, yaw, pitch, each in (0, 1].
    pub max_stick: [f64; 4],
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_stick: [1.0; 4],
        }
    }
}

impl Limits {
    /// Clamps every axis to its limit (NaN becomes 0).
    pub fn clamp(&self, s: Stick) -> Stick {
        s.clamped_each(self.max_stick)
    }
}

/// The airframe's limits and lags.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Airframe {
    /// Largest tilt the stick commands, degrees (AR.Drone default: 12).
    pub max_tilt_deg: f64,
    /// Time constant of the tilt, s.
    pub tilt_tau: f64,
    /// Horizontal drag per unit speed, 1/s: top speed = g tan(max tilt) / drag.
    pub drag: f64,
    /// Largest climb or descent rate, m/s (AR.Drone: 0.7).
    pub max_climb: f64,
    /// Time constant of the climb rate, s.
    pub climb_tau: f64,
    /// Largest yaw rate, degrees/s.
    pub max_yaw_rate_deg: f64,
    /// Time constant of the yaw rate, s.
    pub yaw_tau: f64,
    /// Climb rate during take-off, m/s.
    pub takeoff_climb: f64,
    /// Descent rate while landing, m/s.
    pub landing_descent: f64,
    /// Battery used per second in the air, percent.
    pub drain_flying: f64,
    /// Battery used per second on the ground, percent.
    pub drain_idle: f64,
}

impl Default for Airframe {
    fn default() -> Self {
        Airframe {
            max_tilt_deg: 12.0,
            tilt_tau: 0.15,
            drag: 1.0,
            max_climb: 0.7,
            climb_tau: 0.25,
            max_yaw_rate_deg: 90.0,
            yaw_tau: 0.15,
            takeoff_climb: 0.7,
            landing_descent: 0.4,
            drain_flying: 0.12,
            drain_idle: 0.005,
        }
    }
}

impl Airframe {
    /// Top horizontal speed in still air, m/s.
    pub fn top_speed(&self) -> f64 {
        G * self.max_tilt_deg.to_radians().tan() / self.drag
    }
}

/// How the preview is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PreviewMode {
    /// Sixel graphics.
    Sixel,
    /// The kitty graphics protocol.
    Kitty,
    /// iTerm2 inline images.
    Iterm2,
    /// Unicode half blocks in colour.
    Halfblocks,
    /// Characters only.
    Ascii,
    /// No preview.
    Off,
}

impl PreviewMode {
    /// The CLI and profile name.
    pub fn name(self) -> &'static str {
        match self {
            PreviewMode::Sixel => "sixel",
            PreviewMode::Kitty => "kitty",
            PreviewMode::Iterm2 => "iterm2",
            PreviewMode::Halfblocks => "halfblocks",
            PreviewMode::Ascii => "ascii",
            PreviewMode::Off => "off",
        }
    }

    /// Whether this mode draws terminal graphics (pixels, not cells).
    pub fn graphics(self) -> bool {
        matches!(
            self,
            PreviewMode::Sixel | PreviewMode::Kitty | PreviewMode::Iterm2
        )
    }
}

/// What the operator asks the preview to be: `auto` (ask the terminal what it can show)
/// or one mode. `--preview` (through clap) and a profile's `preview.mode` both read it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PreviewChoice {
    /// The best the terminal answers for.
    Auto,
    /// This mode, whatever the terminal says.
    Mode(PreviewMode),
}

impl PreviewChoice {
    /// Every choice, `auto` first.
    pub const ALL: [PreviewChoice; 7] = [
        PreviewChoice::Auto,
        PreviewChoice::Mode(PreviewMode::Sixel),
        PreviewChoice::Mode(PreviewMode::Kitty),
        PreviewChoice::Mode(PreviewMode::Iterm2),
        PreviewChoice::Mode(PreviewMode::Halfblocks),
        PreviewChoice::Mode(PreviewMode::Ascii),
        PreviewChoice::Mode(PreviewMode::Off),
    ];

    /// The CLI and profile name.
    pub fn name(self) -> &'static str {
        match self {
            PreviewChoice::Auto => "auto",
            PreviewChoice::Mode(m) => m.name(),
        }
    }

    /// The choice of a name.
    pub fn from_name(name: &str) -> Option<PreviewChoice> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Every name, for help and errors.
    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|c| c.name()).collect()
    }
}

impl clap::ValueEnum for PreviewChoice {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn every_preview_choice_round_trips_by_name_and_clap_knows_them_all() {
        for c in PreviewChoice::ALL {
            assert_eq!(PreviewChoice::from_name(c.name()), Some(c));
            assert_eq!(PreviewChoice::from_str(c.name(), false), Ok(c));
        }
        assert_eq!(PreviewChoice::from_name("png"), None);
        assert_eq!(
            PreviewChoice::names(),
            [
                "auto",
                "sixel",
                "kitty",
                "iterm2",
                "halfblocks",
                "ascii",
                "off"
            ]
        );
    }
}

/// The operator's choice of face detector (`--detector`, a profile's `[vision] detector`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum DetectorChoice {
    /// YuNet when its model is installed, else Haar (said in the event log).
    #[default]
    Auto,
    /// The learned face detector, YuNet on OpenCV DNN (needs its model: `scripts/setup`
    /// installs it, or `--model FILE`).
    Yunet,
    /// The paper's Haar cascade.
    Haar,
    /// The simulator's geometry (simulator only).
    Truth,
}

impl DetectorChoice {
    const ALL: [DetectorChoice; 4] = [
        DetectorChoice::Auto,
        DetectorChoice::Yunet,
        DetectorChoice::Haar,
        DetectorChoice::Truth,
    ];

    /// The name a profile and the command line use.
    pub fn name(self) -> &'static str {
        match self {
            DetectorChoice::Auto => "auto",
            DetectorChoice::Yunet => "yunet",
            DetectorChoice::Haar => "haar",
            DetectorChoice::Truth => "truth",
        }
    }

    /// The choice a profile's name stands for.
    pub fn from_name(name: &str) -> Option<DetectorChoice> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Every name, for errors.
    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|c| c.name()).collect()
    }
}
