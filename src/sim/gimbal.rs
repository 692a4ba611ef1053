//! A pitch gimbal's motion, shared by the built-in simulator and the MAVLink emulators:
//! one axis that turns toward its target at a finite rate, within its range, and never
//! jumps. Positive pitch is up (MAVLink's sign); the camera's tilt is its negative.

/// The pitch range of the simulated gimbal, degrees (positive up).
pub const PITCH_RANGE_DEG: (f64, f64) = crate::drone::GIMBAL_PITCH_RANGE_DEG;
/// How fast the simulated gimbal turns unless the profile says otherwise, degrees/s
/// (the profile's `gimbal.rate_deg_s`).
pub const DEFAULT_RATE_DEG_S: f64 = crate::drone::GIMBAL_RATE_DEG_S;
/// The slowest rate a gimbal is given, degrees/s (a rate of zero would never arrive).
const MIN_RATE_DEG_S: f64 = 1.0;

/// One axis of a gimbal: where it points, where it is asked to point, how fast it turns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GimbalAxis {
    now: f64,
    target: f64,
    rate_deg_s: f64,
    range: (f64, f64),
}

impl GimbalAxis {
    /// An axis at `at_deg` (clamped to `range`), turning at most `rate_deg_s`.
    pub fn new(at_deg: f64, rate_deg_s: f64, range: (f64, f64)) -> GimbalAxis {
        let at = if at_deg.is_finite() {
            at_deg.clamp(range.0, range.1)
        } else {
            0.0f64.clamp(range.0, range.1)
        };
        GimbalAxis {
            now: at,
            target: at,
            rate_deg_s: if rate_deg_s.is_finite() {
                rate_deg_s.max(MIN_RATE_DEG_S)
            } else {
                DEFAULT_RATE_DEG_S
            },
            range,
        }
    }

    /// Where it points now, degrees.
    pub fn at(&self) -> f64 {
        self.now
    }

    /// Where it is turning to, degrees.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// Its range, degrees.
    pub fn range(&self) -> (f64, f64) {
        self.range
    }

    /// Asks it to point at `deg`, clamped to its range (a value that is not finite
    /// changes nothing).
    pub fn point(&mut self, deg: f64) {
        if deg.is_finite() {
            self.target = deg.clamp(self.range.0, self.range.1);
        }
    }

    /// Turns toward the target for `dt` seconds at its rate.
    pub fn step(&mut self, dt: f64) {
        let most = self.rate_deg_s * dt.max(0.0);
        self.now += (self.target - self.now).clamp(-most, most);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_turns_at_its_rate_toward_a_clamped_target_and_ignores_nan() {
        let mut g = GimbalAxis::new(-8.0, 60.0, PITCH_RANGE_DEG);
        g.point(-200.0);
        assert_eq!(g.target(), -90.0);
        g.step(0.5);
        assert!((g.at() - -38.0).abs() < 1e-9, "{}", g.at());
        g.step(10.0);
        assert_eq!(g.at(), -90.0, "arrives and stays");
        g.point(f64::NAN);
        assert_eq!(g.target(), -90.0);
        let slow = GimbalAxis::new(0.0, 0.0, PITCH_RANGE_DEG);
        let mut s = slow;
        s.point(10.0);
        s.step(1.0);
        assert_eq!(s.at(), 1.0, "never slower than 1 degree a second");
        assert_eq!(GimbalAxis::new(99.0, 60.0, PITCH_RANGE_DEG).at(), 30.0);
    }
}
