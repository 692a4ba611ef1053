//! The camera a drone carries: image size, field of view, tilt, and how it is mounted.

use serde::{Deserialize, Serialize};

/// How a camera is fixed to the drone.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mount {
    /// Stabilised: the body's roll and pitch do not move the image (MAVLink vehicles with
    /// a gimbal, the plain simulator).
    #[default]
    Gimbal,
    /// Fixed to the airframe, as on the AR.Drone 2.0 and the Tello: pitching forward to
    /// fly tilts the image by the pitch, rolling rotates it.
    Body,
}

impl Mount {
    /// Both mounts, in the order files name them.
    pub const ALL: [Mount; 2] = [Mount::Body, Mount::Gimbal];

    /// The name profiles and scenes use.
    pub fn name(self) -> &'static str {
        match self {
            Mount::Gimbal => "gimbal",
            Mount::Body => "body",
        }
    }

    /// The mount a file names.
    pub fn from_name(name: &str) -> Option<Mount> {
        Mount::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The camera: image size, field of view, a fixed downward tilt and its mount.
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
    /// How far the camera looks down from a level body, degrees.
    #[serde(default = "default_tilt")]
    pub tilt_deg: f64,
    /// Stabilised, or fixed to the airframe.
    #[serde(default)]
    pub mount: Mount,
    /// The width of the camera's own stills, pixels, where the vehicle has a MAVLink
    /// camera (the video above is its preview).
    #[serde(default = "default_still_width")]
    pub still_width: u32,
    /// The height of its stills, pixels.
    #[serde(default = "default_still_height")]
    pub still_height: u32,
}

fn default_still_width() -> u32 {
    4000
}
fn default_still_height() -> u32 {
    2250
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
            mount: Mount::Gimbal,
            still_width: default_still_width(),
            still_height: default_still_height(),
        }
    }
}
