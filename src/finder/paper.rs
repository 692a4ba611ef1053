//! `paper`: Xiong et al. 2017 as the paper describes its search: Algorithm 1's
//! measures and loop test, flown with the step rules of its text.
//!
//! - §3.3.2: "navigate our drone in one dimension each time"; "if the aesthetic score
//!   increases, the movement in this direction continues, or else the drone should fly
//!   to the opposite direction with a smaller step length".
//! - §4: "if the score increases, current movement continues and the step length
//!   decreases. Or else the drone stops and moves back to the previously better view."
//! - Fig. 5: the step decays as the view nears the optimum.
//!
//! So a step is one axis's stick (line 7's 0.25 at first), held for `STEP_S`; then the
//! drone stops and E is measured at rest. Risen: the move goes on the same way, its step
//! times `SHRINK_ON_RISE`. Not risen: the drone flies back to the better view, and the
//! next step goes the other way, times `SHRINK_ON_FALL`. An axis whose step has shrunk
//! under `SMALLEST_STEP` is done, and the next in `ORDER` begins. Algorithm 1's loop test
//! (E > tau, every lambda < delta) is asked at every better view. The choices the text
//! leaves open are listed in docs/viewfinding.md, each marked `(D<n>)` below.

use super::fly_to::{Brake, FlyTo, STOPPED};
use super::paper_alg1::{scored_terms, Measure, ThirdsPoint, START};
use super::{Decision, Strategy, StrategyDisplay, View};
use crate::compose::{Score, Style, Target};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::{Axis, Pose, Stick};

/// Seconds one step's stick is held (D2).
pub(crate) const STEP_S: f64 = 0.5;
/// While E rises the next step is this fraction of the last (D3).
pub(crate) const SHRINK_ON_RISE: f64 = 0.7;
/// When E does not rise the next step goes the other way, this fraction of the last (D3).
pub(crate) const SHRINK_ON_FALL: f64 = 0.5;
/// An axis is done once its step is smaller than this (D4).
pub(crate) const SMALLEST_STEP: f64 = 0.03;
/// E counts as risen when it gained more than this (D5).
pub(crate) const RISE: f64 = 0.002;
/// Most seconds to wait for the drone to stop after a step (D2).
pub(crate) const SETTLE_MAX_S: f64 = 1.5;
/// The axes in the order they are searched, one at a time (D1).
pub(crate) const ORDER: [Axis; 4] = [Axis::Yaw, Axis::Throttle, Axis::Pitch, Axis::Roll];

/// What the drone is doing.
#[derive(Debug, Clone)]
enum Stage {
    /// Stopping after a move (braking, then waiting for the drift to die), before E is
    /// measured.
    Stopping { waited: f64 },
    /// Averaging E over the profile's frames at rest.
    Measuring { sum: f64, n: u32 },
    /// Holding one axis's stick for the rest of the step.
    Moving { left: f64 },
    /// Back to the better view after E did not rise.
    Returning(FlyTo),
    /// The loop test passed, or a whole round found nothing better above tau.
    Done,
}

/// The search as described.
pub struct Paper {
    params: SearchParams,
    stage: Stage,
    /// The better view: its E (measured at rest) and pose.
    best: Option<(f64, Pose)>,
    /// Which of `ORDER` is being searched.
    axis: usize,
    /// The next step on that axis: a signed stick, `None` before the axis has begun.
    step: Option<f64>,
    /// Whether E rose in this round of the axes.
    rose_this_round: bool,
    /// Axes begun in this round.
    axes_this_round: usize,
    brake: Brake,
    /// The newest measures of Algorithm 1 (and the score they came with).
    measure: Option<(Measure, Score)>,
    steps: u32,
}

impl Paper {
    /// The described search with tau, delta and the frames to average from the profile.
    pub fn new(params: SearchParams) -> Paper {
        Paper {
            params,
            stage: Stage::Stopping { waited: 0.0 },
            best: None,
            axis: 0,
            step: None,
            rose_this_round: false,
            axes_this_round: 0,
            brake: Brake::default(),
            measure: None,
            steps: 0,
        }
    }

    /// The axis being searched.
    fn current_axis(&self) -> Axis {
        ORDER[self.axis % ORDER.len()]
    }

    /// Algorithm 1's loop test on the newest frame: E above tau and every lambda of a
    /// scored term under delta (as `paper-alg1`'s I2). (D9) lambda_1..3 measure the
    /// anchors against the third points, so they count only where E_point is scored.
    fn loop_test(&self, e: f64, style: &Style) -> bool {
        let Some((m, score)) = &self.measure else {
            return false;
        };
        let [rt, vb, _] = scored_terms(style, score);
        let point = rt && style.thirds.point > 0.0;
        let l = m.lambdas;
        let active = [point, point, point, vb, vb];
        e > self.params.tau
            && l.iter()
                .zip(active)
                .all(|(x, on)| !on || x.abs() < self.params.delta)
    }

    /// The way the first step on `axis` goes (D6): toward the style's target, from
    /// Algorithm 1's offsets: (u, v) to the third point for a thirds style, (s, t) to the
    /// centre for a centred one, d for the distance; `None` when no scored term asks
    /// anything of the axis, which is then not searched.
    fn first_sign(&self, axis: Axis, style: &Style) -> Option<f64> {
        let (m, score) = self.measure.as_ref()?;
        let [rt, vb, rs] = scored_terms(style, score);
        let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
        let (ox, oy) = match style.target {
            Target::Thirds if rt => (m.u, m.v),
            Target::Centre if vb || rt => (m.s, m.t),
            Target::Thirds if vb => (m.s, m.t),
            _ => return (axis == Axis::Pitch && rs).then(|| sign(m.d)),
        };
        match axis {
            // Image y runs down: a subject below its target needs the drone lower.
            Axis::Throttle => Some(-sign(oy)),
            Axis::Yaw | Axis::Roll => Some(sign(ox)),
            Axis::Pitch => rs.then(|| sign(m.d)),
        }
    }

    /// Begins the next axis that a scored term asks for, with line 7's 0.25 toward the
    /// target; after a whole round of axes, ends the search or starts another round (D7).
    fn next_axis(&mut self, view: &View) -> Decision {
        loop {
            if self.axes_this_round >= ORDER.len() {
                let best_e = self.best.map_or(0.0, |b| b.0);
                if !self.rose_this_round && best_e > self.params.tau {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                self.axes_this_round = 0;
                self.rose_this_round = false;
                if !ORDER
                    .iter()
                    .any(|&a| self.first_sign(a, view.style).is_some())
                {
                    // Nothing scored in view asks for a move: hover and measure again.
                    self.stage = Stage::Stopping { waited: 0.0 };
                    return Decision::HOVER;
                }
            }
            if self.step.is_some() {
                self.axis = (self.axis + 1) % ORDER.len();
            }
            self.axes_this_round += 1;
            if let Some(sign) = self.first_sign(self.current_axis(), view.style) {
                self.step = Some(sign * START);
                return self.begin_step(view);
            }
            self.step = Some(0.0);
        }
    }

    /// Starts flying the next step.
    fn begin_step(&mut self, view: &View) -> Decision {
        self.steps += 1;
        self.stage = Stage::Moving { left: STEP_S };
        self.step_tick(view)
    }

    /// One tick of a step: the axis's stick alone.
    fn step_tick(&mut self, view: &View) -> Decision {
        let axis = self.current_axis();
        let Stage::Moving { left } = &mut self.stage else {
            return Decision::HOVER;
        };
        *left -= view.dt;
        let flown = *left <= 0.0;
        let lost = view.layout.is_some() && view.score.e <= 0.0;
        let mut active = [false; 4];
        active[axis_index(axis)] = true;
        if flown || lost {
            // The step is flown (or the subject is gone: "stop current movement").
            self.stage = Stage::Stopping { waited: 0.0 };
            return Decision::fly(self.brake.apply(Stick::HOVER, view, [false; 4]));
        }
        let stick = Stick::HOVER.with(axis, self.step.unwrap_or(0.0));
        Decision::fly(self.brake.apply(stick, view, active))
    }

    /// E measured at rest after a step (or at the start): the step rules.
    fn judge(&mut self, e: f64, view: &View) -> Decision {
        let Some((best_e, best_pose)) = self.best else {
            self.best = Some((e, view.pose));
            if self.loop_test(e, view.style) {
                self.stage = Stage::Done;
                return Decision::DONE;
            }
            return self.next_axis(view);
        };
        let step = self.step.unwrap_or(0.0);
        if e > best_e + RISE {
            // Risen: this is the better view; the move goes on, its step smaller.
            self.best = Some((e, view.pose));
            self.rose_this_round = true;
            if self.loop_test(e, view.style) {
                self.stage = Stage::Done;
                return Decision::DONE;
            }
            let next = step * SHRINK_ON_RISE;
            if next.abs() < SMALLEST_STEP {
                return self.next_axis(view);
            }
            self.step = Some(next);
            return self.begin_step(view);
        }
        // Not risen: back to the better view, then the other way with a smaller step.
        self.step = Some(-step * SHRINK_ON_FALL);
        self.stage = Stage::Returning(FlyTo::new(best_pose, true));
        self.tick(view)
    }

    /// One tick of whatever the stage is.
    fn tick(&mut self, view: &View) -> Decision {
        match &mut self.stage {
            Stage::Stopping { waited } => {
                *waited += view.dt;
                let speed = view.velocity[0]
                    .hypot(view.velocity[1])
                    .hypot(view.velocity[2]);
                if speed < STOPPED || *waited >= SETTLE_MAX_S {
                    self.stage = Stage::Measuring { sum: 0.0, n: 0 };
                }
                Decision::fly(self.brake.apply(Stick::HOVER, view, [false; 4]))
            }
            Stage::Measuring { sum, n } => {
                if view.layout.is_some() {
                    *sum += view.score.e;
                    *n += 1;
                }
                if *n >= self.params.average_frames.max(1) {
                    let e = *sum / *n as f64;
                    return self.judge(e, view);
                }
                Decision::HOVER
            }
            Stage::Moving { .. } => self.step_tick(view),
            Stage::Returning(f) => {
                let (stick, arrived) = f.step(view);
                if !arrived {
                    return Decision::fly(stick);
                }
                if self.step.unwrap_or(0.0).abs() < SMALLEST_STEP {
                    return self.next_axis(view);
                }
                self.begin_step(view)
            }
            Stage::Done => Decision::DONE,
        }
    }
}

/// The index of `axis` in a (throttle, roll, yaw, pitch) array.
fn axis_index(axis: Axis) -> usize {
    match axis {
        Axis::Throttle => 0,
        Axis::Roll => 1,
        Axis::Yaw => 2,
        Axis::Pitch => 3,
    }
}

fn axis_name(axis: Axis) -> &'static str {
    match axis {
        Axis::Throttle => "x_t",
        Axis::Roll => "x_r",
        Axis::Yaw => "x_y",
        Axis::Pitch => "x_p",
    }
}

impl Strategy for Paper {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Paper
    }

    fn reset(&mut self) {
        *self = Paper::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        if let Some(layout) = view.layout {
            // (D8) The thirds are measured from the anchors, the point E_point scores.
            self.measure = Measure::steering(layout, view.style, ThirdsPoint::Anchors)
                .map(|m| (m, view.score));
        }
        self.tick(view)
    }

    fn display(&self) -> StrategyDisplay {
        let axis = axis_name(self.current_axis());
        let step = self.step.unwrap_or(0.0);
        let operation = match &self.stage {
            Stage::Stopping { .. } => "stopping to measure E".to_string(),
            Stage::Measuring { .. } => "measuring E".to_string(),
            Stage::Moving { .. } => format!("step {}: {axis} {step:+.3}", self.steps),
            Stage::Returning(_) => format!(
                "back to the better view (E {:.3}), then {axis} {step:+.3}",
                self.best.map_or(0.0, |b| b.0)
            ),
            Stage::Done => "converged".to_string(),
        };
        StrategyDisplay {
            operation,
            iteration: self.steps,
            lambdas: self.measure.as_ref().map(|(m, _)| m.lambdas),
            best: self.best,
            ..StrategyDisplay::default()
        }
    }
}

#[cfg(test)]
mod tests;
