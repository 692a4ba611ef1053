//! The words every room shares, and nothing else: a camera frame and its image, the
//! stick, telemetry and flight state, a pose, the camera, and the frame math between
//! the world and the body, on nalgebra types.
//!
//! Imports: none.

mod camera;
pub mod clock;
mod fence;
mod frame_math;
mod image;
mod link_kind;
pub mod plausible;
mod pose;
mod signing_key;
mod stick;
mod still;
mod telemetry;
mod vehicle_report;

pub use camera::{CameraSpec, Mount};
pub use fence::{Cut, Fence, StickRates, FLOOR_M, TARGET_MARGIN_M};
pub use frame_math::{body_axes, body_velocity, heading_deg, world_velocity, G};
pub use image::{Draw, Frame, Image, Pixels};
pub use link_kind::LinkKind;
pub use pose::Pose;
pub use signing_key::{SigningKey, SigningKeyError};
pub use stick::{Axis, Sign, Stick};
pub use still::{Still, StillFailure, StillResult};
pub use telemetry::{FlightState, GeoFix, LinkHealth, Telemetry};
pub use vehicle_report::{
    GimbalReport, GpsFix, ModeName, VehicleReport, GIMBAL_PITCH_RANGE_DEG, GIMBAL_RATE_DEG_S,
    GIMBAL_SILENT_AFTER_S,
};
