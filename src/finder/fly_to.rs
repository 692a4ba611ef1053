//! Flying to a pose: proportional control on the pose error, all axes together or one
//! at a time (the paper: "navigate our drone in one dimension each time"), and a
//! settle check (errors and speeds small for a while) before the pose counts as reached.

use super::{wrap_deg, View};
use crate::drone::{body_axes, Pose, Stick};

/// Within these of the target an axis counts as there: z m, lateral m, yaw deg, forward m.
pub const TOLERANCE: [f64; 4] = [0.05, 0.08, 1.5, 0.08];
/// Seconds the drone must stay within tolerance and slow before the pose is reached.
pub const SETTLE_S: f64 = 0.25;
/// Slower than this (m/s) counts as stopped.
pub const STOPPED: f64 = 0.08;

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
pub fn stick_for(e: [f64; 4], view: &View, active: [bool; 4]) -> Stick {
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

/// A flight to one target pose.
#[derive(Debug, Clone)]
pub struct FlyTo {
    /// Where to.
    pub target: Pose,
    one_axis: bool,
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
            axis: 0,
            settled_for: 0.0,
        }
    }

    /// One tick: the stick, and whether the target is reached and the drone settled.
    pub fn step(&mut self, view: &View) -> (Stick, bool) {
        self.target = view.inside(self.target);
        let e = errors(self.target, view.pose);
        let within = |i: usize| e[i].abs() <= TOLERANCE[i];
        let mut active = [true; 4];
        if self.one_axis {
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
        if (0..4).all(within) && speed < STOPPED {
            self.settled_for += view.dt;
        } else {
            self.settled_for = 0.0;
        }
        (stick_for(e, view, active), self.settled_for >= SETTLE_S)
    }
}
