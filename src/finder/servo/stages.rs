//! The servo's stages, one method each: servoing on the plan, the look at the mirrored
//! view, the flight back to a view, and the refinement.

use super::{
    plan_limits, Probe, Servo, Stage, BACK_MARGIN, BUFFETED_AFTER_S, COARSE_EVERY, COUNT_MEMORY,
    DEADBAND, FOLLOW_TURN_DEG, HOLDING_SPEED, LOOK_MARGIN, MAX_PROBE_S, MAX_REFINE_S, MAX_SERVO_S,
    MIN_GAIN, RECENT, RELEASE, RETURN_MARGIN, SETTLE_S, TILT_ARRIVED_DEG, TILT_DEADBAND_DEG,
    TILT_SETTLE_S,
};
use crate::compose::Layout;
use crate::drone::{Pose, Stick};
use crate::finder::fly_to::{stick_for, FlyTo, TOLERANCE};
use crate::finder::predict::{self, Move, Tilt, TiltRange};
use crate::finder::{wrap_deg, Decision, View};

impl Servo {
    /// Keeps the newest E of a view with subjects, and the best view seen: judged on a
    /// few frames, not one (a single frame's E jumps with the detector's noise, and
    /// flying back to such a peak is flying back to nothing).
    pub(super) fn remember(&mut self, view: &View) {
        let Some(layout) = view.layout else {
            return;
        };
        if layout.subjects.is_empty() {
            return;
        }
        self.recent.push(view.score.e);
        if self.recent.len() > RECENT {
            self.recent.remove(0);
        }
        if let Some(e) = self.recent_mean() {
            if self.best.is_none_or(|(b, _)| e > b) {
                self.best = Some((e, view.pose));
                self.best_tilt = view.gimbal.map(|g| g.pitch_deg);
            }
        }
    }

    /// The servoing stage: plan on a new frame, fly the plan, and once settled (or
    /// steadily above tau in gusts) return to the best view or finish.
    pub(super) fn servo(&mut self, view: &View) -> Decision {
        self.servo_time += view.dt;
        if let Some(layout) = view.layout {
            self.replan(layout, view);
        }
        let mv = self.plan.map(|p| p.0).unwrap_or([0.0; 4]);
        let active = axes_flown(mv, self.active);
        self.active = active;
        self.track_settling(mv, active, view);
        if self.tilting(view) {
            self.settled_for = 0.0;
        }
        // Buffeted by wind the drone may never hold still, yet pass through views
        // above tau again and again: a run of such frames is good enough.
        let steady_above = self.recent.len() == RECENT
            && self.servo_time >= BUFFETED_AFTER_S
            && self.recent.iter().all(|e| *e >= self.params.tau);
        if steady_above {
            let e = self.recent.iter().sum::<f64>() / RECENT as f64;
            return self.finish(view, e);
        }
        let settled = self.settled_for >= SETTLE_S || self.servo_time >= MAX_SERVO_S;
        if settled && !self.recent.is_empty() {
            let e = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
            let better = self
                .best
                .filter(|(b, _)| *b > e + RETURN_MARGIN && *b >= self.params.tau);
            if let Some((_, pose)) = better.filter(|_| !self.returned) {
                // The view was better on the way: go back there and take it, the gimbal
                // pointed as it was.
                if view.gimbal.is_some() {
                    self.tilt_target = self.best_tilt.or(self.tilt_target);
                }
                self.stage = Stage::Returning(FlyTo::new(pose, false), 0.0, None);
                return Decision::HOVER;
            }
            return self.finish(view, e);
        }
        Decision::fly(self.brake.apply(stick_for(mv, view, active), view, active))
    }

    /// Plans afresh from a new frame's `layout` (or holds still when a subject is missed
    /// for a frame), and notes the mirrored view's turn.
    fn replan(&mut self, layout: &Layout, view: &View) {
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
            self.tilt_plan = 0.0;
        } else {
            let limits = plan_limits(view);
            let coarse = self.plans.is_multiple_of(COARSE_EVERY);
            let warm = self.plan.map(|p| (p.0, self.tilt_plan));
            let gimbal = view.gimbal.map(|g| TiltRange {
                at_deg: g.pitch_deg,
                range_deg: g.range_deg,
            });
            let (mv, by, value) = predict::plan_tilted(
                layout,
                view.style,
                &view.camera,
                limits,
                warm,
                coarse,
                gimbal,
            );
            let stay = predict::value_tilted(
                layout,
                view.style,
                &view.camera,
                [0.0; 4],
                gimbal.map(|g| Tilt {
                    from_deg: g.at_deg,
                    by_deg: 0.0,
                }),
            );
            // A flat optimum under noisy detections: not worth flying.
            let (mv, by) = if value - stay < MIN_GAIN {
                ([0.0; 4], 0.0)
            } else {
                (view.move_inside(mv), by)
            };
            // The plan's turn is for the height it climbs to: until the drone is
            // about there, the gimbal frames the view from where it is.
            let by = match gimbal {
                Some(g) if mv[0].abs() > CLIMB_AHEAD_M => {
                    predict::tilt_from_here(layout, view.style, &view.camera, g)
                }
                _ => by,
            };
            tracing::trace!(
                "plan from {n} subject(s), faces {:?} px: move {mv:.2?}, tilt {by:+.1}, E {value:.3} (here {stay:.3})",
                layout.subjects.iter().filter_map(|s| s.face.map(|f| f.h.round())).collect::<Vec<_>>()
            );
            self.plan = Some((mv, value));
            self.tilt_plan = by;
            self.plans += 1;
            self.point(view);
        }
        self.mirror = predict::mirror_turn(layout, view.style, &view.camera);
    }

    /// Turns the gimbal by the planned turn, once it has arrived where it was last asked
    /// to point (the frame it planned from was then taken where it points).
    fn point(&mut self, view: &View) {
        let Some(g) = view.gimbal else {
            return;
        };
        if self.tilt_still_for >= TILT_SETTLE_S && self.tilt_plan.abs() > TILT_DEADBAND_DEG {
            self.tilt_target = Some(g.clamp(g.pitch_deg + self.tilt_plan));
        }
    }

    /// Counts the time the gimbal has held still where it was asked to point.
    pub(super) fn watch_tilt(&mut self, view: &View) {
        let Some(g) = view.gimbal else {
            self.tilt_still_for = 0.0;
            return;
        };
        let arrived = self
            .tilt_target
            .is_none_or(|t| (t - g.pitch_deg).abs() <= TILT_ARRIVED_DEG);
        if arrived {
            self.tilt_still_for += view.dt;
        } else {
            self.tilt_still_for = 0.0;
        }
    }

    /// Whether the gimbal is turning, or a turn is planned: the view is not held yet.
    fn tilting(&self, view: &View) -> bool {
        let Some(g) = view.gimbal else {
            return false;
        };
        let on_the_way = self
            .tilt_target
            .is_some_and(|t| (t - g.pitch_deg).abs() > TILT_ARRIVED_DEG);
        on_the_way || self.tilt_plan.abs() > TILT_DEADBAND_DEG
    }

    /// Counts the time the drone has held the view: nothing planned beyond the dead band
    /// (a small following turn aside) and slower than `HOLDING_SPEED`.
    fn track_settling(&mut self, mv: Move, active: [bool; 4], view: &View) {
        let speed = view.velocity[0]
            .hypot(view.velocity[1])
            .hypot(view.velocity[2]);
        // A small turn (following a subject who strolls) keeps the view: it does
        // not count against holding still.
        let following = active[2] && mv[2].abs() <= FOLLOW_TURN_DEG;
        let moving = active[0] || active[1] || active[3] || (active[2] && !following);
        if !moving && speed < HOLDING_SPEED {
            self.settled_for += view.dt;
        } else {
            self.settled_for = 0.0;
        }
    }

    /// What a step of the look at the mirrored view leads to.
    pub(super) fn after_look(&mut self, look: Look, view: &View) -> Decision {
        match look {
            Look::Fly(stick) => Decision::fly(stick),
            Look::Better => {
                // Better on the other side, as seen or as planned from what is now in
                // view: servo on from here. Should it end worse, the return to the best
                // view seen brings the drone back.
                self.settled_for = 0.0;
                self.servo_time = 0.0;
                self.plan = None;
                self.stage = Stage::Servoing;
                Decision::HOVER
            }
            Look::Lost => {
                // The subject went out of view on the way: no photo from a look. The
                // servo (and the flight core's lost-subject search) takes over.
                self.settled_for = 0.0;
                self.plan = None;
                self.stage = Stage::Servoing;
                Decision::HOVER
            }
            Look::Back(back, e) => {
                let fly = FlyTo::turn(view.pose, back.yaw_deg);
                self.stage = Stage::Returning(fly, 0.0, Some(e));
                Decision::HOVER
            }
        }
    }

    /// A step of the flight back to a view: `arrived` there, or `over` its time.
    pub(super) fn return_step(
        &mut self,
        stick: Stick,
        arrived: bool,
        over: bool,
        then: Option<f64>,
    ) -> Decision {
        if arrived {
            return match then {
                Some(e) => self.conclude(e),
                None if self.view_gone() => {
                    // Back where the view was, and it is not there any more (the
                    // subject walked on): servo on from here, and do not return again.
                    self.returned = true;
                    self.settled_for = 0.0;
                    self.servo_time = 0.0;
                    self.plan = None;
                    self.stage = Stage::Servoing;
                    Decision::HOVER
                }
                None => {
                    self.stage = Stage::Done;
                    Decision::DONE
                }
            };
        }
        if over {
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

    /// Whether the best view seen is back in `view`: every usual subject in it, and the
    /// last few frames scoring within `BACK_MARGIN` of that view.
    pub(super) fn view_back(&self, view: &View) -> bool {
        let usual = self.counts.iter().copied().max().unwrap_or(0);
        let all_there = view
            .layout
            .is_some_and(|l| l.subjects.len() >= usual.max(1));
        let e = self.recent_mean();
        all_there && e.is_some_and(|e| self.best.is_some_and(|(b, _)| e >= b - BACK_MARGIN))
    }

    /// Whether the last few frames score under tau, where the view flown back to
    /// scored above it.
    fn view_gone(&self) -> bool {
        self.recent_mean().is_some_and(|e| e < self.params.tau)
    }

    /// The mean E of the last `RECENT` frames, once there are that many.
    fn recent_mean(&self) -> Option<f64> {
        (self.recent.len() == RECENT).then(|| self.recent.iter().sum::<f64>() / RECENT as f64)
    }

    /// A step of the refinement, which the simplex decided as `d`.
    pub(super) fn refine_step(&mut self, d: Decision, view: &View) -> Decision {
        self.refine_time += view.dt;
        // A short refinement: in gusts a vertex may never settle, so it has a budget.
        if d.converged || self.refine_time > MAX_REFINE_S {
            self.stage = Stage::Done;
            return Decision::DONE;
        }
        d
    }
}

/// The axes of `mv` to fly, given those flown on the last step (`was`): an axis starts
/// beyond its dead band and, once flown, stops only under `RELEASE` of it.
pub(super) fn axes_flown(mv: Move, was: [bool; 4]) -> [bool; 4] {
    [0, 1, 2, 3].map(|i| {
        let band = if was[i] { RELEASE } else { 1.0 } * DEADBAND[i];
        mv[i].abs() > band
    })
}

/// A planned climb (or descent) longer than this, m, is still to come: the gimbal is
/// pointed for the view from here, not for the plan's height.
const CLIMB_AHEAD_M: f64 = 0.1;

/// What a step of the look at the mirrored view found.
pub(super) enum Look {
    /// Still turning or looking: fly this.
    Fly(Stick),
    /// Better on this side: servo on from here.
    Better,
    /// The subject went out of view.
    Lost,
    /// Looked: turn back to this pose, settled at this E.
    Back(Pose, f64),
}

impl Probe {
    /// One step of the look: turn there, take in a few frames, plan from what is now in
    /// view, and judge.
    pub(super) fn look(&mut self, view: &View) -> Look {
        self.spent += view.dt;
        let lost = view.layout.is_some_and(|l| l.subjects.is_empty());
        let (stick, _) = self.fly.step(view);
        // Only the heading matters for a look: it need not wait for the drone to stop
        // drifting.
        let turned = wrap_deg(self.fly.target.yaw_deg - view.pose.yaw_deg).abs() <= TOLERANCE[2];
        if let Some(layout) = view.layout.filter(|_| turned || !self.seen.is_empty()) {
            self.seen.push(view.score.e);
            if self.seen.len() == RECENT && !layout.subjects.is_empty() {
                // What the servo could make of this side, now that it is in view.
                let (_, planned) = predict::plan(
                    layout,
                    view.style,
                    &view.camera,
                    plan_limits(view),
                    None,
                    true,
                );
                self.planned = planned;
            }
        }
        if self.seen.len() >= RECENT {
            let seen = self.seen.iter().sum::<f64>() / self.seen.len() as f64;
            tracing::debug!(
                "mirrored view: E seen {seen:.3}, planned {:.3}, against {:.3} here",
                self.planned,
                self.e_here
            );
            if seen.max(self.planned) > self.e_here + LOOK_MARGIN {
                return Look::Better;
            }
        }
        if lost {
            return Look::Lost;
        }
        if self.seen.len() >= RECENT || self.spent > MAX_PROBE_S {
            return Look::Back(self.back, self.e_here);
        }
        Look::Fly(stick)
    }
}
