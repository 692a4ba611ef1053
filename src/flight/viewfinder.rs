//! The view finder: the search's phases (scanning, searching, converged, holding, lost),
//! the best view of the search, the burst at the converged pose, the return to where a
//! lost subject was best seen (the gimbal pointed as it was there), and the strategy.
//! The flight core feeds it each tick's observation, flies the stick it returns (after
//! the fence and the clamp), logs its events and carries out the captures it asks for.

use super::events::EventKind;
use super::mode::Phase;
use crate::compose::{Layout, Score};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::{Frame, Pose, Stick};
use crate::finder::fly_to::FlyTo;
use crate::finder::{self, Strategy, StrategyDisplay, View};

/// Seconds of frames at the converged pose from which the best is saved.
const BURST_S: f64 = 0.3;
/// Seconds without a subject before a search counts it lost.
const LOST_AFTER_S: f64 = 1.5;
/// After this long converged with no subject seen, what there is is saved.
const BURST_GIVE_UP_S: f64 = 1.0;
/// How far under the threshold (or the captured E) the score may fall while holding.
const HOLD_MARGIN: f64 = 0.05;

/// The best view seen in the current search.
#[derive(Debug, Clone)]
pub struct BestView {
    /// Its score.
    pub score: Score,
    /// Its layout.
    pub layout: Layout,
    /// Where the drone was.
    pub pose: Pose,
    /// Where the gimbal pointed, degrees, positive up (`None`: no gimbal in use).
    pub tilt_deg: Option<f64>,
}

/// What the core saw this tick, beside the strategy's `View`.
#[derive(Debug, Clone, Copy)]
pub struct Seen<'a> {
    /// Subjects in the newest observation.
    pub subjects: usize,
    /// The subject count changed between two non-empty observations.
    pub changed: bool,
    /// Seconds since a subject was last seen.
    pub no_subject_for: f64,
    /// The frame the newest observation was made on.
    pub frame: Option<&'a Frame>,
    /// A fresh observation's layout and score as its frame shows them (the view's may be
    /// de-tilted): what a photo of that frame records.
    pub shown: Option<(&'a Layout, Score)>,
    /// That frame is level (a gimbal's always is; a body-mounted camera's when the body
    /// is): only a level frame becomes the photo.
    pub level: bool,
}

/// A photo the view finder wants taken.
#[derive(Debug, Clone)]
pub enum Shot {
    /// The burst's best frame, with its layout and score.
    Best(Score, Layout, Frame),
    /// Whatever the core has now (the burst saw no subject).
    Current,
}

/// The view finder's answer for one tick.
#[derive(Debug, Default)]
pub struct Step {
    /// The stick to fly (before the fence and the clamp).
    pub stick: Stick,
    /// Events for the log, in order.
    pub events: Vec<(EventKind, String)>,
    /// A photo to take, after the events.
    pub shot: Option<Shot>,
    /// Where the strategy wants the gimbal pointed, degrees, positive up (`None`: where
    /// it was last asked to).
    pub gimbal_pitch_deg: Option<f64>,
}

impl Step {
    fn hover() -> Step {
        Step::default()
    }

    fn fly(stick: Stick) -> Step {
        Step {
            stick,
            ..Step::default()
        }
    }

    fn say(mut self, kind: EventKind, detail: impl Into<String>) -> Step {
        self.events.push((kind, detail.into()));
        self
    }
}

/// The phases, the best view, the burst and the strategy of auto view finding.
pub(crate) struct ViewFinder {
    kind: StrategyKind,
    search: SearchParams,
    strategy: Box<dyn Strategy>,
    phase: Phase,
    best: Option<BestView>,
    burst: Option<(Score, Layout, Frame)>,
    lost: Option<FlyTo>,
    converged_for: f64,
    hold_reference: f64,
}

impl ViewFinder {
    /// A view finder with strategy `kind` and the profile's search settings.
    pub fn new(kind: StrategyKind, search: SearchParams) -> ViewFinder {
        ViewFinder {
            kind,
            search,
            strategy: finder::make(kind, search),
            phase: Phase::Idle,
            best: None,
            burst: None,
            lost: None,
            converged_for: 0.0,
            hold_reference: 0.0,
        }
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The strategy in use.
    pub fn kind(&self) -> StrategyKind {
        self.kind
    }

    /// The search settings.
    pub fn search(&self) -> SearchParams {
        self.search
    }

    /// The strategy's state, for the screen.
    pub fn display(&self) -> StrategyDisplay {
        self.strategy.display()
    }

    /// The best view of the current search.
    pub fn best(&self) -> Option<&BestView> {
        self.best.as_ref()
    }

    /// Starts (or restarts) a search: scanning when no subject is in view.
    pub fn start(&mut self, subjects: usize) {
        self.strategy.reset();
        self.best = None;
        self.phase = if subjects > 0 {
            Phase::Searching
        } else {
            Phase::Scanning
        };
    }

    /// Changes the strategy; the search starts again if one was running.
    pub fn set_strategy(&mut self, kind: StrategyKind) {
        self.kind = kind;
        self.strategy = finder::make(kind, self.search);
    }

    /// Auto view finding is over for now: `phase` is `Manual` or `Idle`.
    pub fn stand_down(&mut self, phase: Phase) {
        self.phase = phase;
        self.lost = None;
    }

    /// A photo was taken at E `e` (or none could be, and `e` is the live E): hold there
    /// until the view changes.
    pub fn held_at(&mut self, e: f64) {
        self.hold_reference = e;
    }

    /// One tick of auto view finding.
    pub fn step(&mut self, view: &View, seen: Seen) -> Step {
        let has_subject = seen.subjects > 0;
        let fresh = view.layout.is_some();
        if let Some(layout) = view.layout.filter(|_| has_subject) {
            if self.best.as_ref().is_none_or(|b| view.score.e > b.score.e) {
                self.best = Some(BestView {
                    score: view.score,
                    layout: layout.clone(),
                    pose: view.pose,
                    tilt_deg: view.gimbal.map(|g| g.pitch_deg),
                });
            }
        }
        match self.phase {
            Phase::Scanning if has_subject => {
                self.start(seen.subjects);
                Step::hover()
            }
            Phase::Scanning => Step::fly(Stick {
                yaw: self.search.chi_y,
                ..Stick::HOVER
            }),
            Phase::Searching if seen.no_subject_for > LOST_AFTER_S => {
                self.phase = Phase::Lost;
                self.lost = self.best.as_ref().map(|b| FlyTo::new(b.pose, false));
                Step {
                    gimbal_pitch_deg: self.best_tilt(),
                    ..Step::hover()
                }
                .say(EventKind::SubjectLost, "the subject left the view")
            }
            Phase::Searching => {
                let d = self.strategy.step(view);
                if d.converged {
                    self.phase = Phase::Converged;
                    self.converged_for = 0.0;
                    self.burst = None;
                    return Step::hover()
                        .say(EventKind::Converged, format!("E {:.3}", view.score.e));
                }
                Step {
                    gimbal_pitch_deg: d.gimbal_pitch_deg,
                    ..Step::fly(d.stick)
                }
            }
            Phase::Converged => self.burst_step(view, seen),
            Phase::Holding => {
                let dropped = fresh
                    && view.score.e < (self.search.tau.min(self.hold_reference) - HOLD_MARGIN);
                let gone = fresh && !has_subject && seen.no_subject_for > LOST_AFTER_S;
                if !(seen.changed || dropped || gone) {
                    return Step::hover();
                }
                let why = if seen.changed {
                    "the subjects changed"
                } else if has_subject {
                    "E fell below tau"
                } else {
                    "the subject left the view"
                };
                self.start(seen.subjects);
                Step::hover().say(EventKind::SearchRestarted, why)
            }
            Phase::Lost if has_subject => {
                self.start(seen.subjects);
                Step::hover()
            }
            Phase::Lost => self.lost_step(view),
            Phase::Idle | Phase::Manual => Step::hover(),
        }
    }

    /// A step of the flight back to where the lost subject was best seen; there, the
    /// scan begins.
    fn lost_step(&mut self, view: &View) -> Step {
        let Some(f) = self.lost.as_mut() else {
            self.phase = Phase::Scanning;
            return Step::hover();
        };
        let (stick, arrived) = f.step(view);
        if arrived {
            self.lost = None;
            self.phase = Phase::Scanning;
        }
        // A camera the search turned to the sky or the ground finds nobody on the way
        // back: it points where the subject was seen.
        Step {
            gimbal_pitch_deg: self.best_tilt(),
            ..Step::fly(stick)
        }
    }

    /// Where the gimbal pointed at the best view of the search.
    fn best_tilt(&self) -> Option<f64> {
        self.best.as_ref().and_then(|b| b.tilt_deg)
    }

    /// A short burst at the converged pose: keep the best-scoring level frame of the next
    /// `BURST_S` seconds (a detector can miss a frame; lines jitter; a body-mounted
    /// camera tilts while the drone brakes), and save it. After a second with no such
    /// frame, save what there is. Frames are compared, and kept, as they show.
    fn burst_step(&mut self, view: &View, seen: Seen) -> Step {
        self.converged_for += view.dt;
        let usable = seen.shown.filter(|_| seen.subjects > 0 && seen.level);
        if let (Some((layout, score)), Some(frame)) = (usable, seen.frame) {
            if self.burst.as_ref().is_none_or(|b| score.e > b.0.e) {
                self.burst = Some((score, layout.clone(), frame.clone()));
            }
        }
        let done = (self.burst.is_some() && self.converged_for >= BURST_S)
            || self.converged_for > BURST_GIVE_UP_S;
        if !done {
            return Step::hover();
        }
        self.phase = Phase::Holding;
        Step {
            shot: Some(match self.burst.take() {
                Some((score, layout, frame)) => Shot::Best(score, layout, frame),
                None => Shot::Current,
            }),
            ..Step::hover()
        }
    }
}

#[cfg(test)]
mod tests;
