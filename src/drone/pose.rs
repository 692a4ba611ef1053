//! Where a drone is and which way it faces.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A pose: position and heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Up, m.
    pub z: f64,
    /// Heading, degrees clockwise from north.
    pub yaw_deg: f64,
}

impl Pose {
    /// `[x, y, z, yaw_deg]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.yaw_deg]
    }

    /// The position (east, north, up), m.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}
