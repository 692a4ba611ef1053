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
        let c = |v: f64| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(-limit, limit)
            }
        };
        Stick {
            throttle: c(self.throttle),
            roll: c(self.roll),
            yaw: c(self.yaw),
            pitch: c(self.pitch),
        }
    }

    /// Whether every axis is zero.
    pub fn is_hover(&self) -> bool {
        *self == Stick::HOVER
    }
}
