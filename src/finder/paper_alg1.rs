//! `paper-alg1`: Algorithm 1 of Xiong et al. 2017 alone, line by line, without the step
//! rules of the paper's text (those are `paper`'s); kept so that both can be measured.
//!
//! Each frame (one iteration of the algorithm's loop):
//! - line 7: x_t = x_r = x_y = x_p = 0.25;
//! - (u, v) from the subjects' centre of mass to the nearest third point, (s, t) from it
//!   to the image centre, d from the subjects' area ratio to the nearest ideal ratio r;
//!   lambda_1 = v/H, lambda_2 = u/W, lambda_3 = (u^2+v^2)/(W^2+H^2), lambda_4 = s/W,
//!   lambda_5 = (s^2+t^2)/(W^2+H^2), lambda_6 = d/r;
//! - lines 9-11, when E_RT changed: x_t = lambda_1 x_t, x_r = lambda_2 x_r,
//!   x_y = lambda_3 x_y;
//! - lines 15-16, when E_VB changed: x_r = x_r + lambda_4 x_r, x_y = x_y + lambda_5 x_y;
//! - line 19, when E_RS changed: x_p = lambda_6 x_p;
//! - the loop ends when E > tau and every |lambda_1..5| < delta.
//!
//! And from the paper's text: when the score drops to 0 (the subject is lost), the drone
//! stops its movement and goes back. The interpretations that flying needs are listed,
//! with their line numbers, in docs/viewfinding.md; each is marked `(I<n>)` below.

use super::{Decision, Strategy, StrategyDisplay, View};
use crate::compose::{Layout, Score, Style};
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::Stick;

/// A term counts as changed when it moved by more than this since the last frame.
pub(crate) const CHANGED: f64 = 1e-4;
/// Line 7's starting stick magnitude.
pub(crate) const START: f64 = 0.25;

/// What Algorithm 1 measures on one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measure {
    /// From the nearest third point to the subjects' centre of mass, px (x right, y down).
    pub u: f64,
    /// See `u`.
    pub v: f64,
    /// From the image centre to the centre of mass, px.
    pub s: f64,
    /// See `s`.
    pub t: f64,
    /// The nearest ideal area ratio.
    pub r: f64,
    /// `r` less the subjects' area ratio: positive when the subjects are too small.
    pub d: f64,
    /// lambda_1..lambda_5.
    pub lambdas: [f64; 5],
    /// lambda_6 = d / r.
    pub lambda_6: f64,
}

/// Which point lines 9-11 bring to the nearest third point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThirdsPoint {
    /// The subjects' boxes' centre of mass, weighted by area (I1): as printed.
    Boxes,
    /// The subjects' anchors (the faces), weighted by box area: the point E_point scores.
    Anchors,
}

impl Measure {
    /// The measures of `layout` under `style`; `None` without a subject in the frame.
    /// (I1) The centre of mass is of the subjects' boxes, weighted by area: the printed
    /// algorithm steers that point, while E_point scores each subject's anchor (the face).
    pub fn of(layout: &Layout, style: &Style) -> Option<Measure> {
        Measure::steering(layout, style, ThirdsPoint::Boxes)
    }

    /// The measures with (u, v) taken from `point`; (s, t) and d are always of the boxes,
    /// as E_VB and E_RS score them.
    pub fn steering(layout: &Layout, style: &Style, point: ThirdsPoint) -> Option<Measure> {
        let (w, h) = (layout.width, layout.height);
        let (mut mx, mut my, mut mass, mut area) = (0.0, 0.0, 0.0, 0.0);
        let (mut ax, mut ay) = (0.0, 0.0);
        for s in &layout.subjects {
            if let Some(c) = s.bbox.clip(w, h) {
                let m = c.area() * s.weight;
                mx += m * c.center().x;
                my += m * c.center().y;
                let anchor = s.anchor.unwrap_or_else(|| c.center());
                ax += m * anchor.x;
                ay += m * anchor.y;
                mass += m;
                area += c.area() / (w * h);
            }
        }
        if mass <= 0.0 {
            return None;
        }
        let (cx, cy) = (mx / mass, my / mass);
        let (px, py) = match point {
            ThirdsPoint::Boxes => (cx, cy),
            ThirdsPoint::Anchors => (ax / mass, ay / mass),
        };
        let third = [1.0, 2.0]
            .into_iter()
            .flat_map(|i| [1.0, 2.0].map(|j| (i * w / 3.0, j * h / 3.0)))
            .min_by(|a, b| {
                (a.0 - px)
                    .hypot(a.1 - py)
                    .total_cmp(&(b.0 - px).hypot(b.1 - py))
            })
            .expect("four third points");
        let (u, v) = (px - third.0, py - third.1);
        let (s, t) = (cx - w / 2.0, cy - h / 2.0);
        let area = area.min(1.0);
        let r = style
            .size_peaks
            .iter()
            .cloned()
            .min_by(|a, b| (a - area).abs().total_cmp(&(b - area).abs()))
            .unwrap_or(0.1);
        let d = r - area;
        let diag2 = w * w + h * h;
        Some(Measure {
            u,
            v,
            s,
            t,
            r,
            d,
            lambdas: [
                v / h,
                u / w,
                (u * u + v * v) / diag2,
                s / w,
                (s * s + t * t) / diag2,
            ],
            lambda_6: if r > 0.0 { d / r } else { 0.0 },
        })
    }
}

/// Which of the three terms the style scores: (E_RT, E_VB, E_RS).
pub(crate) fn scored_terms(style: &Style, score: &Score) -> [bool; 3] {
    [
        style.weights.rt > 0.0 && score.e_rt.is_some(),
        style.weights.vb > 0.0 && score.e_vb.is_some(),
        style.weights.rs > 0.0 && score.e_rs.is_some(),
    ]
}

fn changed(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() > CHANGED,
        (None, None) => false,
        _ => true,
    }
}

/// Algorithm 1's state between frames: only what the "changed" tests and the move back
/// need. The sticks themselves start again from line 7 every frame.
pub struct PaperAlg1 {
    params: SearchParams,
    previous: Option<Score>,
    /// The command of the last frame with a subject, and how many ticks it has flown.
    last: Option<(Stick, u32)>,
    /// Going back: the reversed command and the ticks left.
    back: Option<(Stick, u32)>,
    lambdas: [f64; 5],
    frames: u32,
}

impl PaperAlg1 {
    /// Algorithm 1 with tau and delta from the profile.
    pub fn new(params: SearchParams) -> PaperAlg1 {
        PaperAlg1 {
            params,
            previous: None,
            last: None,
            back: None,
            lambdas: [0.0; 5],
            frames: 0,
        }
    }

    /// Lines 7 to 19 for one frame with a subject: the command, and whether the loop ends.
    fn iterate(&self, m: &Measure, score: &Score, style: &Style) -> (Stick, bool) {
        let [rt, vb, rs] = scored_terms(style, score);
        let prev = self.previous;
        let moved = |now: Option<f64>, before: fn(&Score) -> Option<f64>| {
            prev.is_none_or(|p| changed(now, before(&p)))
        };
        // (I2) A term the style does not score asks for nothing: its lambdas count as 0,
        // so its lines leave an axis at 0 (or, for the additive balance, unchanged) and
        // never hold up convergence.
        let l = m.lambdas;
        let lam = [
            if rt { l[0] } else { 0.0 },
            if rt { l[1] } else { 0.0 },
            if rt { l[2] } else { 0.0 },
            if vb { l[3] } else { 0.0 },
            if vb { l[4] } else { 0.0 },
        ];
        // Line 7.
        let (mut x_t, mut x_r, mut x_y, mut x_p) = (START, START, START, START);
        // Lines 9-11. (I3) Image y runs down, so a subject below its third point
        // (v > 0) needs the drone lower: the throttle takes -lambda_1. (I4) lambda_3
        // carries no sign as printed: it takes u's, turning toward the subject.
        if !rt || moved(score.e_rt, |s| s.e_rt) {
            x_t *= -lam[0];
            x_r *= lam[1];
            x_y *= lam[2] * m.u.signum();
        }
        // Lines 15-16. (I4) lambda_5 takes s's sign.
        if !vb || moved(score.e_vb, |s| s.e_vb) {
            x_r += lam[3] * x_r;
            x_y += lam[4] * m.s.signum() * x_y;
        }
        // Line 19.
        if !rs {
            x_p = 0.0;
        } else if moved(score.e_rs, |s| s.e_rs) {
            x_p *= m.lambda_6;
        }
        // (I5) An axis whose term did not change keeps line 7's constant, as printed.
        let done = score.e > self.params.tau && lam.iter().all(|x| x.abs() < self.params.delta);
        let stick = Stick {
            throttle: x_t,
            roll: x_r,
            yaw: x_y,
            pitch: x_p,
        };
        (stick, done)
    }
}

impl Strategy for PaperAlg1 {
    fn kind(&self) -> StrategyKind {
        StrategyKind::PaperAlg1
    }

    fn reset(&mut self) {
        *self = PaperAlg1::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        let Some(layout) = view.layout else {
            // No new frame: the command of the last iteration stands.
            let stick = match (&mut self.back, &mut self.last) {
                (Some((s, _)), _) => *s,
                (None, Some((s, ticks))) => {
                    *ticks += 1;
                    *s
                }
                (None, None) => Stick::HOVER,
            };
            return Decision::fly(stick);
        };
        let measure = Measure::of(layout, view.style).filter(|_| view.score.e > 0.0);
        let Some(m) = measure else {
            // The score dropped to 0: "stop current movement and go back to find a
            // higher score". (I6) Back means the last command reversed, for as many
            // ticks as it was flown; then hover, and the view finder's lost-subject
            // handling starts a new search.
            if self.back.is_none() {
                self.back = self.last.take().map(|(s, ticks)| {
                    let back = Stick {
                        throttle: -s.throttle,
                        roll: -s.roll,
                        yaw: -s.yaw,
                        pitch: -s.pitch,
                    };
                    (back, ticks)
                });
            }
            let stick = match &mut self.back {
                Some((s, left)) if *left > 0 => {
                    *left -= 1;
                    *s
                }
                _ => Stick::HOVER,
            };
            return Decision::fly(stick);
        };
        self.back = None;
        let (stick, done) = self.iterate(&m, &view.score, view.style);
        self.lambdas = m.lambdas;
        self.previous = Some(view.score);
        self.frames += 1;
        if done {
            self.last = None;
            return Decision::DONE;
        }
        self.last = Some((stick, 1));
        Decision::fly(stick)
    }

    fn display(&self) -> StrategyDisplay {
        let operation = match (&self.back, &self.last) {
            (Some(_), _) => "going back (E fell to 0)".to_string(),
            (None, Some((s, _))) => format!(
                "adjusting (x_t {:+.3} x_r {:+.3} x_y {:+.3} x_p {:+.3})",
                s.throttle, s.roll, s.yaw, s.pitch
            ),
            (None, None) => "adjusting".to_string(),
        };
        StrategyDisplay {
            operation,
            iteration: self.frames,
            lambdas: Some(self.lambdas),
            ..StrategyDisplay::default()
        }
    }
}

#[cfg(test)]
pub(super) mod tests;
