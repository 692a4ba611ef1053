//! Flying to a pose: proportional control on the pose error, all axes together or one
//! at a time (the paper: "navigate our drone in one dimension each time"), and a
//! settle check (errors and speeds small for a while) before the pose counts as reached.

use super::{wrap_deg, View};
use crate::drone::{body_axes, Pose, Stick};

/// Within these of the target an axis counts as there: z m, lateral m, yaw deg, forward m.
pub(crate) const TOLERANCE: [f64; 4] = [0.05, 0.08, 1.5, 0.08];
/// Seconds the drone must stay within tolerance and slow before the pose is reached.
pub(crate) const SETTLE_S: f64 = 0.25;
/// Slower than this (m/s) counts as stopped.
pub(crate) const STOPPED: f64 = 0.08;

/// Pose errors in the body frame: dz, dlateral, dyaw, dforward.
pub fn errors(target: Pose, pose: Pose) -> [f64; 4] {
    let (fwd, right) = body_axes(pose.yaw_deg);
    let e = [target.x - pose.x, target.y - pose.y];
    [
        target.z - pose.z,
        e[0] * right[0] + e[1] * right[1],
        wrap_deg(target.yaw_deg - pose.yaw_deg),
        e[0] * fwd[0] + e[1] * fwd[1],
    ]
}

/// The stick that closes the body-frame errors `e` (dz, dlat, dyaw, dfwd), with velocity
/// feedback on the horizontal axes; axes not in `active` are held at hover.
pub(crate) fn stick_for(e: [f64; 4], view: &View, active: [bool; 4]) -> Stick {
    let (fwd, right) = body_axes(view.pose.yaw_deg);
    let v_fwd = view.velocity[0] * fwd[0] + view.velocity[1] * fwd[1];
    let v_right = view.velocity[0] * right[0] + view.velocity[1] * right[1];
    let top = view.top_speed.max(0.1);
    let horizontal = |err: f64, v: f64| {
        let target = (1.4 * err).clamp(-0.6 * top, 0.6 * top);
        (target / top + 0.6 * (target - v) / top).clamp(-1.0, 1.0)
    };
    // Inside its tolerance an axis is left alone, so that noise does not make it chatter.
    let on = |i: usize, v: f64| {
        if active[i] && e[i].abs() > TOLERANCE[i] / 2.0 {
            v
        } else {
            0.0
        }
    };
    Stick {
        throttle: on(0, (2.5 * e[0] / view.max_climb.max(0.1)).clamp(-1.0, 1.0)),
        roll: on(1, horizontal(e[1], v_right)),
        yaw: on(
            2,
            (3.0 * e[2] / view.max_yaw_rate.max(1.0)).clamp(-1.0, 1.0),
        ),
        pitch: on(3, horizontal(e[3], v_fwd)),
    }
}

/// A move that ends faster than this along its axis, m/s, is braked.
pub(crate) const BRAKE_FROM: f64 = 0.15;
/// Horizontal speeds (m/s) under this end a brake.
pub(crate) const BRAKE_ABOVE: f64 = 0.04;
/// Stick per unit of speed (as a fraction of the top speed) when braking.
const BRAKE_GAIN: f64 = 2.0;

/// Braking at the end of a move: a stick-free drone only slows by drag (a second or
/// more), a braked one in a fraction of that, so a view that is reached is also held.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Brake {
    /// Lateral, forward: a move along the axis has ended and the drone still drifts.
    engaged: [bool; 2],
}

impl Brake {
    /// `stick` with each horizontal axis whose move has just ended (it is no longer
    /// `active`) at more than `BRAKE_FROM` braking the drift along it, until that drift is
    /// under `BRAKE_ABOVE`. An axis that was not moved is left alone, so that noise in the
    /// velocity never makes it chatter.
    pub fn apply(&mut self, mut stick: Stick, view: &View, active: [bool; 4]) -> Stick {
        let (fwd, right) = body_axes(view.pose.yaw_deg);
        let v = [
            view.velocity[0] * right[0] + view.velocity[1] * right[1],
            view.velocity[0] * fwd[0] + view.velocity[1] * fwd[1],
        ];
        let top = view.top_speed.max(0.1);
        for (k, axis) in [1, 3].into_iter().enumerate() {
            if active[axis] {
                // A fast move is braked at its end; a slow one (a small correction) is
                // left to drag, so that a brake never turns a nudge into a sign change.
                self.engaged[k] = v[k].abs() > BRAKE_FROM;
                continue;
            }
            if self.engaged[k] && v[k].abs() <= BRAKE_ABOVE {
                self.engaged[k] = false;
            }
            if self.engaged[k] {
                let brake = (-BRAKE_GAIN * v[k] / top).clamp(-1.0, 1.0);
                match axis {
                    1 => stick.roll = brake,
                    _ => stick.pitch = brake,
                }
            }
        }
        stick
    }
}

/// A flight to one target pose.
#[derive(Debug, Clone)]
pub struct FlyTo {
    /// Where to.
    pub target: Pose,
    one_axis: bool,
    heading_only: bool,
    axis: usize,
    settled_for: f64,
}

/// The order axes are flown in, one at a time: height, heading, lateral, forward.
const ORDER: [usize; 4] = [0, 2, 1, 3];

impl FlyTo {
    /// A flight to `target`, one axis at a time or all together.
    pub fn new(target: Pose, one_axis: bool) -> FlyTo {
        FlyTo {
            target,
            one_axis,
            heading_only: false,
            axis: 0,
            settled_for: 0.0,
        }
    }

    /// A turn to `heading_deg` where the drone is: only the heading is flown and judged,
    /// so that holding the position does not add corrections to a mere look.
    pub fn turn(from: Pose, heading_deg: f64) -> FlyTo {
        FlyTo {
            heading_only: true,
            ..FlyTo::new(
                Pose {
                    yaw_deg: heading_deg,
                    ..from
                },
                false,
            )
        }
    }

    /// One tick: the stick, and whether the target is reached and the drone settled.
    pub fn step(&mut self, view: &View) -> (Stick, bool) {
        self.target = view.inside(self.target);
        let e = errors(self.target, view.pose);
        let within = |i: usize| e[i].abs() <= TOLERANCE[i] || (self.heading_only && i != 2);
        let mut active = [true; 4];
        if self.heading_only {
            active = [false, false, true, false];
        } else if self.one_axis {
            // Move on to the next axis once this one is close; the final check below
            // waits for every axis to be within tolerance together.
            while self.axis < 4 && e[ORDER[self.axis]].abs() <= 2.0 * TOLERANCE[ORDER[self.axis]] {
                self.axis += 1;
            }
            if self.axis < 4 {
                active = [false; 4];
                active[ORDER[self.axis]] = true;
            }
        }
        let speed = view.velocity[0]
            .hypot(view.velocity[1])
            .hypot(view.velocity[2]);
        if (0..4).all(within) && (self.heading_only || speed < STOPPED) {
            self.settled_for += view.dt;
        } else {
            self.settled_for = 0.0;
        }
        (stick_for(e, view, active), self.settled_for >= SETTLE_S)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::Style;
    use crate::drone::Fence;
    use crate::finder::CameraModel;

    fn view(style: &Style, velocity: [f64; 3]) -> View<'_> {
        View {
            t: 0.0,
            dt: 1.0 / 30.0,
            layout: None,
            score: Default::default(),
            style,
            pose: Pose::default(),
            velocity,
            camera: CameraModel::new(1280.0, 720.0, 80.0),
            top_speed: 2.0,
            max_climb: 0.7,
            max_yaw_rate: 90.0,
            fence: Fence::new(None, 10.0, 30.0),
            gimbal: None,
        }
    }

    const MOVING: [bool; 4] = [false, true, false, true];
    const STILL: [bool; 4] = [false; 4];

    #[test]
    fn a_fast_move_is_braked_at_its_end_until_the_drift_is_gone() {
        let style = Style::builtin("single-thirds").unwrap();
        let mut brake = Brake::default();
        // Heading north: forward is north, right is east.
        let fast = view(&style, [0.3, 0.5, 0.0]);
        let s = brake.apply(Stick::HOVER, &fast, MOVING);
        assert_eq!(s, Stick::HOVER, "a moving axis is the plan's");
        let s = brake.apply(Stick::HOVER, &fast, STILL);
        assert!(s.pitch < -0.4 && s.roll < -0.2, "{s:?}");
        let slower = brake.apply(Stick::HOVER, &view(&style, [0.1, 0.2, 0.0]), STILL);
        assert!(slower.pitch > s.pitch && slower.pitch < 0.0, "{slower:?}");
        let stopped = brake.apply(Stick::HOVER, &view(&style, [0.01, 0.02, 0.0]), STILL);
        assert_eq!(stopped, Stick::HOVER);
        // Released: a later drift with no move before it is not braked.
        let drift = brake.apply(Stick::HOVER, &view(&style, [0.3, 0.3, 0.0]), STILL);
        assert_eq!(drift, Stick::HOVER);
    }

    #[test]
    fn a_turn_flies_and_judges_the_heading_alone() {
        let style = Style::builtin("single-thirds").unwrap();
        let mut v = view(&style, [0.3, 0.0, 0.0]);
        v.pose = Pose {
            x: 1.0,
            ..Pose::default()
        };
        let mut turn = FlyTo::turn(Pose::default(), 30.0);
        let (s, arrived) = turn.step(&v);
        assert!(s.yaw > 0.5 && s.roll == 0.0 && s.pitch == 0.0 && s.throttle == 0.0);
        assert!(!arrived);
        // At the heading, drifting and a metre off where it started: a turn is done
        // once the heading has held for the settle time.
        v.pose.yaw_deg = 30.0;
        let ticks = (SETTLE_S * 30.0).ceil() as usize + 1;
        let arrived = (0..ticks).map(|_| turn.step(&v).1).last().unwrap();
        assert!(arrived);
        // The same target as a full flight is not reached: the position is off.
        let mut full = FlyTo::new(turn.target, false);
        assert!(!(0..ticks).any(|_| full.step(&v).1));
    }

    #[test]
    fn a_slow_correction_is_left_to_drag() {
        let style = Style::builtin("single-thirds").unwrap();
        let mut brake = Brake::default();
        let slow = view(&style, [0.0, 0.1, 0.0]);
        brake.apply(Stick::HOVER, &slow, MOVING);
        assert_eq!(brake.apply(Stick::HOVER, &slow, STILL), Stick::HOVER);
    }
}
