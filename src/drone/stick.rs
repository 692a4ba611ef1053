//! The operator's and the finder's one command: four sticks, each a fraction of the
//! drone's largest rate.

use serde::{Deserialize, Serialize};

/// One control command: each axis a fraction of the drone's largest rate, in [-1, 1].
/// throttle + climbs, roll + moves right, yaw + turns clockwise, pitch + moves forward.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stick {
    /// Climb (+) or descend.
    pub throttle: f64,
    /// Right (+) or left.
    pub roll: f64,
    /// Clockwise (+) or anticlockwise, seen from above.
    pub yaw: f64,
    /// Forward (+) or back.
    pub pitch: f64,
}

/// One of a stick's four axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Climb or descend.
    Throttle,
    /// Right or left.
    Roll,
    /// Clockwise or anticlockwise.
    Yaw,
    /// Forward or back.
    Pitch,
}

/// Which way along an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Climb, right, clockwise, forward.
    Plus,
    /// Descend, left, anticlockwise, back.
    Minus,
}

impl Sign {
    /// +1 or -1.
    pub fn value(self) -> f64 {
        match self {
            Sign::Plus => 1.0,
            Sign::Minus => -1.0,
        }
    }
}

impl Stick {
    /// This stick with `axis` set to `value`.
    pub fn with(mut self, axis: Axis, value: f64) -> Stick {
        match axis {
            Axis::Throttle => self.throttle = value,
            Axis::Roll => self.roll = value,
            Axis::Yaw => self.yaw = value,
            Axis::Pitch => self.pitch = value,
        }
        self
    }

    /// All zeros: hover.
    pub const HOVER: Stick = Stick {
        throttle: 0.0,
        roll: 0.0,
        yaw: 0.0,
        pitch: 0.0,
    };

    /// Each axis clamped to [-limit, limit]; NaN becomes 0.
    pub fn clamped(self, limit: f64) -> Stick {
        self.clamped_each([limit; 4])
    }

    /// Each axis clamped to its own limit (throttle, roll, yaw, pitch), and to [-1, 1]
    /// whatever the limit says; NaN becomes 0. The one clamp every stick goes through.
    pub fn clamped_each(self, limits: [f64; 4]) -> Stick {
        let c = |v: f64, limit: f64| {
            let m = if limit.is_nan() {
                0.0
            } else {
                limit.clamp(0.0, 1.0)
            };
            if v.is_nan() {
                0.0
            } else {
                v.clamp(-m, m)
            }
        };
        Stick {
            throttle: c(self.throttle, limits[0]),
            roll: c(self.roll, limits[1]),
            yaw: c(self.yaw, limits[2]),
            pitch: c(self.pitch, limits[3]),
        }
    }

    /// Whether every axis is zero.
    pub fn is_hover(&self) -> bool {
        *self == Stick::HOVER
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_axis_is_clamped_to_its_limit_and_to_full_stick() {
        let s = Stick {
            throttle: 2.0,
            roll: -0.9,
            yaw: f64::NAN,
            pitch: 0.3,
        };
        let c = s.clamped_each([0.5, 0.6, 1.0, 5.0]);
        assert_eq!(
            c,
            Stick {
                throttle: 0.5,
                roll: -0.6,
                yaw: 0.0,
                pitch: 0.3
            }
        );
        assert_eq!(s.clamped(1.0).throttle, 1.0);
        // A limit past full stick still ends at full stick; a NaN limit holds the axis.
        assert_eq!(s.clamped_each([9.0, f64::NAN, 1.0, 1.0]).throttle, 1.0);
        assert_eq!(s.clamped_each([9.0, f64::NAN, 1.0, 1.0]).roll, 0.0);
    }
}
