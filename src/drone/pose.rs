//! Where a drone is and which way it faces.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A pose: position and heading. The simulator's scenes place the drone with one, and
/// the flight core's estimate, the strategies' targets and the fence all speak it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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
    /// A pose at east `x`, north `y`, up `z` (m), facing `yaw_deg`.
    pub const fn new(x: f64, y: f64, z: f64, yaw_deg: f64) -> Pose {
        Pose { x, y, z, yaw_deg }
    }

    /// The pose after a move in the body frame: `dz` up, `lateral` to the right and
    /// `forward` along the heading (m), and `dyaw` degrees of turn.
    pub fn moved(self, dz: f64, lateral: f64, dyaw: f64, forward: f64) -> Pose {
        let (fwd, right) = super::body_axes(self.yaw_deg);
        Pose {
            x: self.x + lateral * right[0] + forward * fwd[0],
            y: self.y + lateral * right[1] + forward * fwd[1],
            z: self.z + dz,
            yaw_deg: self.yaw_deg + dyaw,
        }
    }

    /// East, north, up, m.
    pub fn xyz(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// `[x, y, z, yaw_deg]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.yaw_deg]
    }

    /// The position (east, north, up), m.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_body_move_goes_along_the_heading() {
        // Facing east (90 degrees): forward is +x, right is -y.
        let p = Pose::new(1.0, 2.0, 1.5, 90.0).moved(0.5, 1.0, 10.0, 2.0);
        assert!(
            (p.x - 3.0).abs() < 1e-9 && (p.y - 1.0).abs() < 1e-9,
            "{p:?}"
        );
        assert_eq!((p.z, p.yaw_deg), (2.0, 100.0));
        assert_eq!(p.to_array(), [p.x, p.y, p.z, p.yaw_deg]);
    }
}
