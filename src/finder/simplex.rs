//! `simplex`: downhill simplex over pose offsets from the start pose.
//!
//! The 4-D space is (dz, dlateral, dyaw, dforward) in the start pose's frame, each
//! bounded by its search interval (the paper's epsilon) and searched in units of it.
//! Evaluating a vertex flies there one axis at a time, settles, and averages E over a
//! few frames. When the vertices agree (E spread and simplex size under the profile's
//! tolerances) or the evaluation budget is spent, it flies to the best vertex and
//! converges there.

use super::fly_to::FlyTo;
use super::nelder_mead::NelderMead;
use super::{Decision, Strategy, StrategyDisplay, View};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::Pose;

#[derive(Debug, Clone)]
enum Stage {
    /// Waiting for the first tick to take the start pose.
    Start,
    /// Flying to a vertex.
    Flying(FlyTo),
    /// Averaging E at a vertex.
    Averaging { sum: f64, n: u32 },
    /// Flying to the best vertex at the end.
    Finishing(FlyTo),
    /// At the best vertex.
    Done,
}

/// The simplex strategy (and, with small intervals, the servo's refinement).
pub struct Simplex {
    params: SearchParams,
    start: Pose,
    nm: Option<NelderMead<4>>,
    stage: Stage,
    best: Option<(f64, Pose)>,
}

impl Simplex {
    /// A simplex search with the profile's intervals and tolerances.
    pub fn new(params: SearchParams) -> Simplex {
        Simplex {
            params,
            start: Pose::default(),
            nm: None,
            stage: Stage::Start,
            best: None,
        }
    }

    /// The world pose of a point in interval units.
    fn pose_of(&self, u: [f64; 4]) -> Pose {
        let iv = self.params.intervals;
        self.start
            .moved(u[0] * iv[0], u[1] * iv[1], u[2] * iv[2], u[3] * iv[3])
    }

    fn next_vertex(&mut self) -> Stage {
        let budget = self.params.max_evaluations;
        let nm = self.nm.as_mut().expect("started");
        let next = if nm.evaluations >= budget {
            None
        } else {
            nm.ask()
        };
        match next {
            Some(u) => Stage::Flying(FlyTo::new(self.pose_of(u), true)),
            None => {
                let (u, _) = nm.best().unwrap_or(([0.0; 4], 0.0));
                Stage::Finishing(FlyTo::new(self.pose_of(u), true))
            }
        }
    }
}

impl Strategy for Simplex {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Simplex
    }

    fn reset(&mut self) {
        self.nm = None;
        self.stage = Stage::Start;
        self.best = None;
    }

    fn step(&mut self, view: &View) -> Decision {
        match &mut self.stage {
            Stage::Start => {
                self.start = view.pose;
                let p = &self.params;
                self.nm = Some(NelderMead::new(
                    [0.0; 4], [0.5; 4], [-1.0; 4], [1.0; 4], p.e_tol, p.pose_tol,
                ));
                self.stage = self.next_vertex();
                Decision::HOVER
            }
            Stage::Flying(f) => {
                let (stick, arrived) = f.step(view);
                if arrived {
                    self.stage = Stage::Averaging { sum: 0.0, n: 0 };
                    return Decision::HOVER;
                }
                Decision::fly(stick)
            }
            Stage::Averaging { sum, n } => {
                if view.layout.is_some() {
                    *sum += view.score.e;
                    *n += 1;
                }
                if *n >= self.params.average_frames.max(1) {
                    let e = *sum / *n as f64;
                    if self.best.is_none_or(|(b, _)| e > b) {
                        self.best = Some((e, view.pose));
                    }
                    if let Some(nm) = self.nm.as_mut() {
                        nm.tell(-e);
                    }
                    self.stage = self.next_vertex();
                }
                Decision::HOVER
            }
            Stage::Finishing(f) => {
                let (stick, arrived) = f.step(view);
                if arrived {
                    self.stage = Stage::Done;
                    return Decision::DONE;
                }
                Decision::fly(stick)
            }
            Stage::Done => Decision::DONE,
        }
    }

    fn display(&self) -> StrategyDisplay {
        let iv = self.params.intervals;
        let (operation, iteration, vertices) = match &self.nm {
            Some(nm) => (
                match self.stage {
                    Stage::Flying(_) => format!("{}: flying to vertex", nm.operation().name()),
                    Stage::Averaging { .. } => format!("{}: measuring E", nm.operation().name()),
                    Stage::Finishing(_) => "flying to best vertex".to_string(),
                    Stage::Done => "converged".to_string(),
                    Stage::Start => "start".to_string(),
                },
                nm.iterations,
                nm.vertices()
                    .iter()
                    .map(|(u, f)| {
                        (
                            [u[0] * iv[0], u[1] * iv[1], u[2] * iv[2], u[3] * iv[3]],
                            f.map(|f| -f),
                        )
                    })
                    .collect(),
            ),
            None => ("start".to_string(), 0, Vec::new()),
        };
        StrategyDisplay {
            operation,
            iteration,
            vertices,
            best: self.best,
            ..StrategyDisplay::default()
        }
    }
}
