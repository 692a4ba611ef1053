//! `servo`, the default: plan where the subjects should sit and how big, fly there on
//! the image error, and finish with a short simplex on E itself.
//!
//! On every new frame the servo plans afresh from what it sees (`predict::plan`: the
//! move with the best predicted E for the active style, so the targets are the style's
//! own: a power point for single-thirds, the centre for the balanced styles, the
//! nearest region-size peak) and flies that move with proportional control: yaw on the
//! heading error, throttle on height, roll and pitch (with velocity feedback) on the
//! lateral and forward distances, which come from the face size. As the view improves
//! the planned move shrinks, so the loop closes through the camera and needs no position
//! sensor. Small planned moves are dead-banded, so the sticks settle instead of
//! chattering; the end of a fast move is braked. When the plan is still and the drone
//! holds the view (slower than `HOLDING_SPEED`), it flies back to the best view seen if
//! that was better by more than 0.01 (and above tau), and is back once the frames score
//! within `BACK_MARGIN` of it, at the pose or not; else, at a view short of excellent,
//! it looks once at the mirrored view (the subject on the other third), which the plan
//! cannot score since the turn brings in what is now beyond the frame; then it
//! converges if the averaged E is above tau, and otherwise runs a short simplex with
//! small intervals.
//!
//! Where the camera is on a pitch gimbal that answers (`View::gimbal`), the tilt is a
//! fifth axis: the plan places the subjects vertically by tilt first (`plan_tilted`),
//! the servo points the gimbal once it has arrived where it was last asked to, and the
//! view counts as held only once the gimbal has. While the plan's climb or descent is
//! still to come, the gimbal is pointed for the best view from where the drone is
//! (`tilt_from_here`), not the plan's turn for the height it goes to, which would take
//! the subjects out of the frame before the drone got there. Without a gimbal it is the
//! four-axis servo.

use super::fly_to::{Brake, FlyTo};
use super::predict::{Move, MoveLimits};
use super::simplex::Simplex;
use super::{Decision, Strategy, StrategyDisplay, View};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::Pose;

/// Planned moves smaller than these are not flown: dz m, dlateral m, dyaw deg, dforward m.
pub(crate) const DEADBAND: [f64; 4] = [0.05, 0.08, 1.2, 0.10];
/// An axis being flown stops once its move is under this share of its dead band: a
/// move that hovers about the dead band does not start and stop (and brake) frame by
/// frame.
pub(crate) const RELEASE: f64 = 0.6;
/// A planned gimbal turn smaller than this, degrees, is not made.
pub(crate) const TILT_DEADBAND_DEG: f64 = 0.5;
/// A gimbal this close to the pitch asked of it, degrees, has arrived: only then is the
/// next turn planned from what it sees (a frame taken on the way would plan the turn
/// again).
pub(crate) const TILT_ARRIVED_DEG: f64 = 1.0;
/// Seconds the gimbal must have held still where it was asked to point before the next
/// turn is planned. The pitch the servo sees is the one its frame was taken at (the core
/// keeps the reports; vision answers a few frames late), sampled once a tick: the wait
/// keeps a frame taken mid-turn from planning the turn again (it ping-ponged).
pub(crate) const TILT_SETTLE_S: f64 = 0.05;
/// A planned turn this small (degrees) still counts as holding the view.
pub(crate) const FOLLOW_TURN_DEG: f64 = 4.0;
/// Slower than this (m/s), with nothing planned, the drone holds the view: drag stops
/// such a drift within a tenth of a metre.
pub(crate) const HOLDING_SPEED: f64 = 0.15;
/// Seconds the plan must stay inside the dead band with the drone holding the view.
pub(crate) const SETTLE_S: f64 = 0.3;
/// Most seconds of servoing before it moves on to the refinement regardless.
pub(crate) const MAX_SERVO_S: f64 = 12.0;
/// A full grid plan every this many plans (pattern search from the last plan between).
const COARSE_EVERY: u32 = 10;
/// A plan that gains less predicted E than this over staying put is not flown (0.008
/// chattered on landscape with the cascade: 6 sign changes; 0.012 cost E elsewhere).
pub(crate) const MIN_GAIN: f64 = 0.010;
/// Frames over which the usual number of subjects is remembered.
const COUNT_MEMORY: usize = 15;
/// Frames of E kept to judge the view by.
const RECENT: usize = 5;
/// Servoing this long without settling: take a run of frames above tau as converged.
pub(crate) const BUFFETED_AFTER_S: f64 = 5.0;

enum Stage {
    Servoing,
    Probing(Box<Probe>),
    /// Flying back to a view: the flight, seconds spent, and (after a look at the
    /// mirrored view) the E it was settled at, to capture or refine on arrival.
    Returning(FlyTo, f64, Option<f64>),
    Refining(Box<Simplex>),
    Done,
}

/// A look at the mirrored view: turned there, the E seen once settled, and where to go
/// back to.
struct Probe {
    fly: FlyTo,
    back: Pose,
    e_here: f64,
    seen: Vec<f64>,
    planned: f64,
    spent: f64,
}

/// Settled above tau but under this, the servo looks at the mirrored view once before it
/// captures (see `predict::mirror_turn`).
pub(crate) const PROBE_BELOW: f64 = 0.98;
/// The mirrored view is taken when it looks (or is planned) this much better than the
/// view settled on: smaller than `RETURN_MARGIN`, since the look sees the other side
/// before the servo has worked on it (0.01 turned the landscape's better side down with
/// the cascade, 0.980 seen there against 0.973 here).
pub(crate) const LOOK_MARGIN: f64 = 0.005;
/// Most seconds the look at the mirrored view may take.
pub(crate) const MAX_PROBE_S: f64 = 4.0;

/// Settled this much below the best E seen, the servo flies back to where that was.
pub(crate) const RETURN_MARGIN: f64 = 0.01;
/// Flying back to the best view seen, the view is back once the last few frames score
/// within this of it.
pub(crate) const BACK_MARGIN: f64 = 0.003;
/// Most seconds the refinement may take.
pub(crate) const MAX_REFINE_S: f64 = 10.0;
/// Most seconds spent flying back to the best view.
pub(crate) const MAX_RETURN_S: f64 = 4.0;

/// The servo strategy.
pub struct Servo {
    params: SearchParams,
    stage: Stage,
    plan: Option<(Move, f64)>,
    plans: u32,
    settled_for: f64,
    servo_time: f64,
    recent: Vec<f64>,
    counts: Vec<usize>,
    best: Option<(f64, Pose)>,
    returned: bool,
    probed: bool,
    mirror: Option<f64>,
    brake: Brake,
    /// The axes flown on the last step: each goes on until its move falls under
    /// `RELEASE` of its dead band.
    active: [bool; 4],
    refine_time: f64,
    /// The gimbal's planned turn, degrees (0 without a gimbal).
    tilt_plan: f64,
    /// The pitch the servo asked of the gimbal, degrees.
    tilt_target: Option<f64>,
    /// The gimbal's pitch at the best view seen.
    best_tilt: Option<f64>,
    /// Seconds the gimbal has held still where it was asked to point.
    tilt_still_for: f64,
}

impl Servo {
    /// A servo search with the profile's tau and simplex settings.
    pub fn new(params: SearchParams) -> Servo {
        Servo {
            params,
            stage: Stage::Servoing,
            plan: None,
            plans: 0,
            settled_for: 0.0,
            servo_time: 0.0,
            recent: Vec::new(),
            counts: Vec::new(),
            best: None,
            returned: false,
            probed: false,
            mirror: None,
            brake: Brake::default(),
            active: [false; 4],
            refine_time: 0.0,
            tilt_plan: 0.0,
            tilt_target: None,
            best_tilt: None,
            tilt_still_for: 0.0,
        }
    }

    /// Settled at a view with E `e`: first look at the mirrored view once if this one is
    /// not excellent, since what lies beyond the frame's edge may make the other side
    /// better and only a look can tell; then capture or refine.
    fn finish(&mut self, view: &View, e: f64) -> Decision {
        match self.mirror.filter(|_| !self.probed && e < PROBE_BELOW) {
            Some(turn) => {
                self.probed = true;
                self.stage = Stage::Probing(Box::new(Probe {
                    fly: FlyTo::turn(view.pose, view.pose.yaw_deg + turn),
                    back: view.pose,
                    e_here: e,
                    seen: Vec::new(),
                    planned: f64::NEG_INFINITY,
                    spent: 0.0,
                }));
                Decision::HOVER
            }
            None => self.conclude(e),
        }
    }

    /// Settled at a view with E `e` and nothing more to look at: capture if it is above
    /// tau, else refine on E itself.
    fn conclude(&mut self, e: f64) -> Decision {
        if e >= self.params.tau {
            self.stage = Stage::Done;
            Decision::DONE
        } else {
            self.stage = Stage::Refining(Box::new(self.refinement()));
            Decision::HOVER
        }
    }

    fn refinement(&self) -> Simplex {
        let mut p = self.params;
        p.intervals = [0.25, 0.3, 5.0, 0.3];
        p.max_evaluations = 8;
        p.average_frames = 4;
        Simplex::new(p)
    }
}

/// How far one plan may move from `view`'s pose: altitude kept inside the geofence, with
/// its margin.
pub(crate) fn plan_limits(view: &View) -> MoveLimits {
    let m = crate::drone::TARGET_MARGIN_M;
    MoveLimits::at(view, (view.fence.lo[2] + m, view.fence.hi[2] - m))
}

impl Strategy for Servo {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Servo
    }

    fn reset(&mut self) {
        *self = Servo::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        self.remember(view);
        self.watch_tilt(view);
        let before = self.tilt_target;
        let d = self.stage_step(view);
        // The gimbal is pointed when the servo changes its mind, and only where there is
        // one that answers.
        let changed = self.tilt_target != before && view.gimbal.is_some();
        d.pointing(self.tilt_target.filter(|_| changed))
    }

    fn display(&self) -> StrategyDisplay {
        self.show()
    }
}

impl Servo {
    fn stage_step(&mut self, view: &View) -> Decision {
        match &mut self.stage {
            Stage::Servoing => self.servo(view),
            Stage::Probing(probe) => {
                let look = probe.look(view);
                self.after_look(look, view)
            }
            Stage::Returning(fly, spent, then) => {
                let then = *then;
                let (stick, at_pose) = fly.step(view);
                *spent += view.dt;
                let over = *spent > MAX_RETURN_S;
                // Back at the best view is back where its E is: in gusts and with a
                // noisy position the pose itself may never hold within tolerance.
                let arrived = at_pose || (then.is_none() && self.view_back(view));
                self.return_step(stick, arrived, over, then)
            }
            Stage::Refining(simplex) => {
                let d = simplex.step(view);
                self.refine_step(d, view)
            }
            Stage::Done => Decision::DONE,
        }
    }

    fn show(&self) -> StrategyDisplay {
        match &self.stage {
            Stage::Refining(s) => {
                let mut d = s.display();
                d.operation = format!("refining: {}", d.operation);
                d.best = self.best;
                d
            }
            other => StrategyDisplay {
                operation: match other {
                    Stage::Done => "converged".into(),
                    Stage::Returning(..) => "returning to the best view".into(),
                    Stage::Probing(..) => "looking at the mirrored view".into(),
                    _ => "servoing".into(),
                },
                iteration: self.plans,
                best: self.best,
                plan: self.plan,
                ..StrategyDisplay::default()
            },
        }
    }
}

mod stages;
#[cfg(test)]
mod tests;
