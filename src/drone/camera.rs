//! The camera a drone carries: image size, field of view and tilt.

use serde::{Deserialize, Serialize};

/// The camera: image size, field of view and a fixed downward tilt.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Image width, pixels.
    #[serde(default = "default_width")]
    pub width: u32,
    /// Image height, pixels.
    #[serde(default = "default_height")]
    pub height: u32,
    /// Horizontal field of view, degrees.
    #[serde(default = "default_hfov")]
    pub hfov_deg: f64,
    /// How far the camera looks down from level, degrees (fixed; the camera is
    /// stabilised, so body tilt does not move the image).
    #[serde(default = "default_tilt")]
    pub tilt_deg: f64,
}

fn default_width() -> u32 {
    1280
}
fn default_height() -> u32 {
    720
}
fn default_hfov() -> f64 {
    80.0
}
fn default_tilt() -> f64 {
    8.0
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec {
            width: default_width(),
            height: default_height(),
            hfov_deg: default_hfov(),
            tilt_deg: default_tilt(),
        }
    }
}
