//! The geofence: a box (the scene's or the profile's flight volume, capped at the
//! maximum altitude) and a circle around the take-off point (the maximum distance).
//! Sticks that would carry the drone out are cut; targets are moved inside.

use super::{body_axes, Pose, Stick};

/// Lowest altitude the fence allows when no volume sets one, m.
pub const FLOOR_M: f64 = 0.5;
/// Targets are kept this far inside the fence, m, so a flight to one is never cut.
pub const TARGET_MARGIN_M: f64 = 0.3;
/// Outward speed allowed per metre left to the fence, 1/s: the drone slows to a stop
/// on the fence instead of hitting it.
const BRAKE_GAIN: f64 = 0.8;
/// How hard an outward speed above the allowed one is braked (stick per m/s of excess,
/// in units of full-stick speed): the drone carries momentum, and a cut stick alone
/// would coast it over the fence.
const BRAKE_FEEDBACK: f64 = 2.0;
/// A cut smaller than this (a fraction of full stick) is not reported.
const REPORTABLE_CUT: f64 = 0.02;

/// Where the drone may fly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fence {
    /// Lowest corner: x, y, z, m.
    pub lo: [f64; 3],
    /// Highest corner: x, y, z, m.
    pub hi: [f64; 3],
    /// The take-off point (x, y), once airborne.
    pub home: Option<[f64; 2]>,
    /// Largest horizontal distance from `home`, m.
    pub max_distance: f64,
}

/// The speeds a full stick gives, for turning sticks into velocities and back.
#[derive(Debug, Clone, Copy)]
pub struct StickRates {
    /// Horizontal m/s at full pitch or roll.
    pub speed: f64,
    /// Climb m/s at full throttle.
    pub climb: f64,
}

/// What the fence did to one stick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// The stick to fly.
    pub stick: Stick,
    /// Which limit cut it, when it cut enough to matter.
    pub by: Option<&'static str>,
}

impl Fence {
    /// The fence of a flight volume (if known), a maximum altitude above the take-off
    /// ground and a maximum distance from the take-off point (m).
    pub fn new(
        volume: Option<([f64; 3], [f64; 3])>,
        max_altitude_m: f64,
        max_distance_m: f64,
    ) -> Fence {
        let (mut lo, mut hi) = volume.unwrap_or((
            [f64::NEG_INFINITY, f64::NEG_INFINITY, FLOOR_M],
            [f64::INFINITY, f64::INFINITY, max_altitude_m],
        ));
        hi[2] = hi[2].min(max_altitude_m);
        lo[2] = lo[2].min(hi[2]);
        Fence {
            lo,
            hi,
            home: None,
            max_distance: max_distance_m,
        }
    }

    /// The same fence, centred on a take-off point.
    pub fn homed(mut self, home: [f64; 2]) -> Fence {
        self.home = Some(home);
        self
    }

    /// Horizontal distance from home, m (0 before take-off).
    pub fn distance_from_home(&self, p: [f64; 3]) -> f64 {
        self.home.map_or(0.0, |h| (p[0] - h[0]).hypot(p[1] - h[1]))
    }

    /// A pose moved `TARGET_MARGIN_M` inside the fence (heading unchanged).
    pub fn inside(&self, pose: Pose) -> Pose {
        let m = TARGET_MARGIN_M;
        let p = pose.xyz();
        let axis = |i: usize| {
            let (lo, hi) = (self.lo[i] + m, self.hi[i] - m);
            if lo <= hi {
                p[i].clamp(lo, hi)
            } else {
                (self.lo[i] + self.hi[i]) / 2.0
            }
        };
        let (mut x, mut y, z) = (axis(0), axis(1), axis(2));
        if let Some(h) = self.home {
            let r = (self.max_distance - m).max(0.0);
            let d = (x - h[0]).hypot(y - h[1]);
            if d > r {
                x = h[0] + (x - h[0]) * r / d;
                y = h[1] + (y - h[1]) * r / d;
            }
        }
        Pose::new(x, y, z, pose.yaw_deg)
    }

    /// Whether a position is inside (within `slack` m).
    pub fn contains(&self, p: [f64; 3], slack: f64) -> bool {
        (0..3).all(|i| p[i] >= self.lo[i] - slack && p[i] <= self.hi[i] + slack)
            && self.distance_from_home(p) <= self.max_distance + slack
    }

    /// The walls near `p`: (outward unit normal in x, y; metres left to the wall; name).
    /// At home every way is outward from the circle: `heading` (the way asked) is taken.
    fn walls(&self, p: [f64; 3], heading: [f64; 2]) -> Vec<([f64; 2], f64, &'static str)> {
        let mut w = vec![
            (
                [1.0, 0.0],
                self.hi[0] - p[0],
                "the flight volume's east edge",
            ),
            (
                [-1.0, 0.0],
                p[0] - self.lo[0],
                "the flight volume's west edge",
            ),
            (
                [0.0, 1.0],
                self.hi[1] - p[1],
                "the flight volume's north edge",
            ),
            (
                [0.0, -1.0],
                p[1] - self.lo[1],
                "the flight volume's south edge",
            ),
        ];
        if let Some(h) = self.home {
            let (dx, dy) = (p[0] - h[0], p[1] - h[1]);
            let d = dx.hypot(dy);
            let hd = heading[0].hypot(heading[1]);
            let normal = if d > 0.05 {
                Some([dx / d, dy / d])
            } else if hd > 1e-9 {
                Some([heading[0] / hd, heading[1] / hd])
            } else {
                None
            };
            if let Some(n) = normal {
                w.push((
                    n,
                    self.max_distance - d,
                    "the maximum distance from take-off",
                ));
            }
        }
        w
    }

    /// Cuts the parts of `stick` that would carry the drone at `pose`, moving at
    /// `velocity` (east, north, up m/s), out of the fence: an outward push is turned into
    /// the push (or the brake) that stops the drone on the fence. Inward and sideways
    /// motion is left alone, and a stick that does not push outward is never changed: a
    /// hover stays a hover even outside the fence.
    pub fn cut(&self, stick: Stick, pose: Pose, velocity: [f64; 3], rates: StickRates) -> Cut {
        let p = pose.xyz();
        let (fwd, right) = body_axes(pose.yaw_deg);
        let speed = rates.speed.max(0.1);
        let mut v = [
            speed * (stick.pitch * fwd[0] + stick.roll * right[0]),
            speed * (stick.pitch * fwd[1] + stick.roll * right[1]),
        ];
        let mut by = None;
        let mut worst = 0.0;
        let mut horizontal_cut = false;
        let asked = v;
        for (n, left, name) in self.walls(p, asked) {
            let moving = velocity[0] * n[0] + velocity[1] * n[1];
            let allowed = brake(left, moving);
            // The wall that cuts the operator's push the most is the one reported.
            let pushed = asked[0] * n[0] + asked[1] * n[1] - allowed;
            if pushed / speed > worst && pushed > 0.0 {
                worst = pushed / speed;
                by = Some(name);
            }
            let out = v[0] * n[0] + v[1] * n[1];
            if out > allowed.max(0.0) {
                horizontal_cut = true;
                let excess = out - allowed;
                v[0] -= excess * n[0];
                v[1] -= excess * n[1];
            }
        }
        let climb = rates.climb.max(0.1);
        let mut throttle = stick.throttle;
        let up_allowed = brake(self.hi[2] - p[2], velocity[2]) / climb;
        let down_allowed = brake(p[2] - self.lo[2], -velocity[2]) / climb;
        if throttle > up_allowed.max(0.0) {
            if throttle - up_allowed > worst {
                worst = throttle - up_allowed;
                by = Some("the maximum altitude");
            }
            throttle = up_allowed;
        } else if -throttle > down_allowed.max(0.0) {
            if -throttle - down_allowed > worst {
                worst = -throttle - down_allowed;
                by = Some("the flight volume's floor");
            }
            throttle = -down_allowed;
        }
        let (roll, pitch) = if horizontal_cut {
            (
                (v[0] * right[0] + v[1] * right[1]) / speed,
                (v[0] * fwd[0] + v[1] * fwd[1]) / speed,
            )
        } else {
            (stick.roll, stick.pitch)
        };
        let out = Stick {
            throttle,
            roll,
            yaw: stick.yaw,
            pitch,
        };
        Cut {
            stick: out,
            by: by.filter(|_| worst > REPORTABLE_CUT),
        }
    }
}

/// The outward command (m/s) that brings a drone `left` metres from a wall, moving
/// toward it at `moving` m/s, to a stop on it: negative to brake.
fn brake(left: f64, moving: f64) -> f64 {
    let wanted = left.max(0.0) * BRAKE_GAIN;
    wanted + BRAKE_FEEDBACK * (wanted - moving).min(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATES: StickRates = StickRates {
        speed: 2.0,
        climb: 0.7,
    };

    fn fence() -> Fence {
        Fence::new(Some(([-10.0, -10.0, 0.5], [10.0, 10.0, 4.0])), 3.0, 5.0).homed([0.0, 0.0])
    }

    #[test]
    fn the_lower_of_volume_and_maximum_altitude_is_the_ceiling() {
        assert_eq!(fence().hi[2], 3.0);
        let open = Fence::new(None, 10.0, 30.0);
        assert_eq!(open.lo[2], FLOOR_M);
        assert_eq!(open.hi[2], 10.0);
    }

    #[test]
    fn forward_at_the_distance_limit_is_cut_but_sideways_and_back_are_not() {
        let f = fence();
        // At 5 m north of home, facing north: forward is outward.
        let pose = Pose::new(0.0, 5.0, 2.0, 0.0);
        let push = Stick {
            pitch: 1.0,
            ..Stick::HOVER
        };
        let c = f.cut(push, pose, [0.0; 3], RATES);
        assert!(c.stick.pitch.abs() < 1e-9, "{:?}", c.stick);
        assert_eq!(c.by, Some("the maximum distance from take-off"));
        let back = Stick {
            pitch: -1.0,
            ..Stick::HOVER
        };
        assert_eq!(f.cut(back, pose, [0.0; 3], RATES).stick, back);
        let side = Stick {
            roll: 0.5,
            ..Stick::HOVER
        };
        let c = f.cut(side, pose, [0.0; 3], RATES);
        assert!((c.stick.roll - 0.5).abs() < 1e-9);
        assert_eq!(c.by, None);
    }

    #[test]
    fn the_drone_slows_toward_the_fence_and_turned_around_the_cut_follows() {
        let f = fence();
        // 1 m short of the limit, 4 m south and facing south (yaw 180): forward is outward.
        let pose = Pose::new(0.0, -4.0, 2.0, 180.0);
        let c = f.cut(
            Stick {
                pitch: 1.0,
                ..Stick::HOVER
            },
            pose,
            [0.0; 3],
            RATES,
        );
        // 1 m left at 0.8 /s: 0.8 m/s of the 2 m/s a full stick gives.
        assert!((c.stick.pitch - 0.4).abs() < 1e-6, "{:?}", c.stick);
        // Already faster than that toward the fence: the push becomes a brake.
        let fast = f.cut(
            Stick {
                pitch: 1.0,
                ..Stick::HOVER
            },
            pose,
            [0.0, -1.5, 0.0],
            RATES,
        );
        assert!(fast.stick.pitch < 0.0, "{:?}", fast.stick);
    }

    #[test]
    fn climbing_at_the_ceiling_and_descending_at_the_floor_are_cut() {
        let f = fence();
        let up = Stick {
            throttle: 1.0,
            ..Stick::HOVER
        };
        let c = f.cut(up, Pose::new(0.0, 0.0, 3.0, 0.0), [0.0; 3], RATES);
        assert_eq!(c.stick.throttle, 0.0);
        assert_eq!(c.by, Some("the maximum altitude"));
        let down = Stick {
            throttle: -1.0,
            ..Stick::HOVER
        };
        let c = f.cut(down, Pose::new(0.0, 0.0, 0.5, 0.0), [0.0; 3], RATES);
        assert_eq!(c.stick.throttle, 0.0);
        assert_eq!(c.by, Some("the flight volume's floor"));
    }

    #[test]
    fn a_hover_outside_stays_a_hover() {
        let f = fence();
        let c = f.cut(
            Stick::HOVER,
            Pose::new(0.0, 7.0, 3.5, 30.0),
            [0.0; 3],
            RATES,
        );
        assert!(c.stick.is_hover(), "{:?}", c.stick);
        assert_eq!(c.by, None);
    }

    #[test]
    fn targets_are_moved_inside_with_a_margin() {
        let f = fence();
        for p in [
            Pose::new(20.0, 0.0, 9.0, 10.0),
            Pose::new(3.0, 4.0, 0.0, 0.0),
            Pose::new(-30.0, -30.0, 2.0, 90.0),
        ] {
            let q = f.inside(p);
            assert!(f.contains(q.xyz(), 0.0), "{q:?}");
            assert!(f.distance_from_home(q.xyz()) <= 5.0 - TARGET_MARGIN_M + 1e-9);
            assert_eq!(q.yaw_deg, p.yaw_deg);
        }
        let inner = Pose::new(1.0, 1.0, 2.0, 5.0);
        assert_eq!(f.inside(inner), inner);
    }
}
