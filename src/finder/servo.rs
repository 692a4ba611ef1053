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
//! chattering. When the plan is still and the drone is stopped, it flies back to the
//! best view seen if that was better by more than 0.01 (and above tau), converges if
//! the averaged E is above tau, and otherwise runs a short simplex with small intervals.

use super::fly_to::{stick_for, FlyTo, STOPPED};
use super::predict::{self, Move, MoveLimits};
use super::simplex::Simplex;
use super::{Decision, Strategy, StrategyDisplay, View};
use crate::config::settings::{SearchParams, StrategyKind};

/// Planned moves smaller than these are not flown: dz m, dlateral m, dyaw deg, dforward m.
pub const DEADBAND: [f64; 4] = [0.05, 0.08, 1.2, 0.10];
/// Seconds the plan must stay inside the dead band with the drone stopped.
pub const SETTLE_S: f64 = 0.4;
/// Most seconds of servoing before it moves on to the refinement regardless.
pub const MAX_SERVO_S: f64 = 12.0;
/// A full grid plan every this many plans (pattern search from the last plan between).
const COARSE_EVERY: u32 = 10;
/// A plan that gains less predicted E than this over staying put is not flown (0.008
/// chattered on landscape with the cascade: 6 sign changes; 0.012 cost E elsewhere).
pub const MIN_GAIN: f64 = 0.010;
/// Frames over which the usual number of subjects is remembered.
const COUNT_MEMORY: usize = 15;
/// Frames of E kept to judge the view by.
const RECENT: usize = 5;
/// Servoing this long without settling: take a run of frames above tau as converged.
pub const BUFFETED_AFTER_S: f64 = 5.0;

enum Stage {
    Servoing,
    Returning(FlyTo, f64),
    Refining(Box<Simplex>),
    Done,
}

/// Settled this much below the best E seen, the servo flies back to where that was.
pub const RETURN_MARGIN: f64 = 0.01;
/// Most seconds the refinement may take.
pub const MAX_REFINE_S: f64 = 10.0;
/// Most seconds spent flying back to the best view.
pub const MAX_RETURN_S: f64 = 4.0;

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
    best: Option<(f64, crate::drone::Pose)>,
    returned: bool,
    refine_time: f64,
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
            refine_time: 0.0,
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

impl Strategy for Servo {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Servo
    }

    fn reset(&mut self) {
        *self = Servo::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        if let Some(layout) = view.layout {
            if !layout.subjects.is_empty() {
                self.recent.push(view.score.e);
                if self.recent.len() > RECENT {
                    self.recent.remove(0);
                }
                if self.best.is_none_or(|(b, _)| view.score.e > b) {
                    self.best = Some((view.score.e, view.pose));
                }
            }
        }
        match &mut self.stage {
            Stage::Servoing => {
                self.servo_time += view.dt;
                if let Some(layout) = view.layout {
                    let n = layout.subjects.len();
                    let usual = self.counts.iter().copied().max().unwrap_or(n);
                    self.counts.push(n);
                    if self.counts.len() > COUNT_MEMORY {
                        self.counts.remove(0);
                    }
                    if n < usual {
                        // A subject missed for a frame (a detector flicker): do not plan
                        // a big move on a view that is not really there; hold still.
                        self.plan = None;
                    } else {
                        let m = crate::drone::TARGET_MARGIN_M;
                        let z_range = (view.fence.lo[2] + m, view.fence.hi[2] - m);
                        let limits = MoveLimits::at(view, z_range);
                        let coarse = self.plans.is_multiple_of(COARSE_EVERY);
                        let warm = self.plan.map(|p| p.0);
                        let (mv, value) =
                            predict::plan(layout, view.style, &view.camera, limits, warm, coarse);
                        let stay = predict::value(layout, view.style, &view.camera, [0.0; 4]);
                        // A flat optimum under noisy detections: not worth flying.
                        let mv = if value - stay < MIN_GAIN {
                            [0.0; 4]
                        } else {
                            view.move_inside(mv)
                        };
                        self.plan = Some((mv, value));
                        self.plans += 1;
                    }
                }
                let mv = self.plan.map(|p| p.0).unwrap_or([0.0; 4]);
                let active = [0, 1, 2, 3].map(|i| mv[i].abs() > DEADBAND[i]);
                let speed = view.velocity[0]
                    .hypot(view.velocity[1])
                    .hypot(view.velocity[2]);
                if !active.iter().any(|a| *a) && speed < STOPPED {
                    self.settled_for += view.dt;
                } else {
                    self.settled_for = 0.0;
                }
                // Buffeted by wind the drone may never hold still, yet pass through views
                // above tau again and again: a run of such frames is good enough.
                let steady_above = self.recent.len() == RECENT
                    && self.servo_time >= BUFFETED_AFTER_S
                    && self.recent.iter().all(|e| *e >= self.params.tau);
                if steady_above {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                let settled = self.settled_for >= SETTLE_S || self.servo_time >= MAX_SERVO_S;
                if settled && !self.recent.is_empty() {
                    let e = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
                    let better = self
                        .best
                        .filter(|(b, _)| *b > e + RETURN_MARGIN && *b >= self.params.tau);
                    if let Some((_, pose)) = better.filter(|_| !self.returned) {
                        // The view was better on the way: go back there and take it.
                        self.stage = Stage::Returning(FlyTo::new(pose, false), 0.0);
                        return Decision::HOVER;
                    }
                    if e >= self.params.tau {
                        self.stage = Stage::Done;
                        return Decision::DONE;
                    }
                    self.stage = Stage::Refining(Box::new(self.refinement()));
                    return Decision::HOVER;
                }
                Decision {
                    stick: stick_for(mv, view, active),
                    converged: false,
                }
            }
            Stage::Returning(f, spent) => {
                let (stick, arrived) = f.step(view);
                *spent += view.dt;
                if arrived {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                if *spent > MAX_RETURN_S {
                    // In gusts the drone may never settle there: servo on from here, and
                    // do not try to return again.
                    self.returned = true;
                    self.settled_for = 0.0;
                    self.servo_time = 0.0;
                    self.stage = Stage::Servoing;
                    return Decision::HOVER;
                }
                Decision::fly(stick)
            }
            Stage::Refining(simplex) => {
                self.refine_time += view.dt;
                let d = simplex.step(view);
                // A short refinement: in gusts a vertex may never settle, so it has a budget.
                if d.converged || self.refine_time > MAX_REFINE_S {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                d
            }
            Stage::Done => Decision::DONE,
        }
    }

    fn display(&self) -> StrategyDisplay {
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
