//! What a flight core is set up with: the profile's settings, the scene's volume, and
//! where subjects come from.

use crate::compose::Style;
use crate::config::settings::{
    FailsafeSettings, FenceLimits, Limits, SaveFailure, SearchParams, StrategyKind,
};
use crate::drone::Mount;
use crate::finder::CameraModel;
use crate::vision::Detector;

/// What the flight core is set up with.
#[derive(Debug, Clone)]
pub struct CoreConfig {
    /// The starting style.
    pub style: Style,
    /// The starting strategy.
    pub strategy: StrategyKind,
    /// The search's settings.
    pub search: SearchParams,
    /// Stick limits.
    pub limits: Limits,
    /// The camera.
    pub camera: CameraModel,
    /// How the camera is fixed: a body-mounted camera's tilted frames are kept from the
    /// view finder.
    pub mount: Mount,
    /// The flight volume (min, max corners), if known: the scene's.
    pub volume: Option<([f64; 3], [f64; 3])>,
    /// The profile's geofence: maximum altitude and distance from take-off.
    pub fence: FenceLimits,
    /// The profile's failsafe thresholds.
    pub failsafe: FailsafeSettings,
    /// Where subjects come from.
    pub detector: Detector,
    /// Top horizontal speed at full stick, m/s.
    pub top_speed: f64,
    /// Top climb rate at full throttle, m/s.
    pub max_climb: f64,
    /// Top yaw rate, degrees/s.
    pub max_yaw_rate: f64,
    /// How long one manual stick press holds before returning to hover, s.
    pub manual_hold_s: f64,
    /// What happens when a photo cannot be saved.
    pub on_save_failure: SaveFailure,
    /// The profile's name, for the status bar.
    pub profile: String,
}
