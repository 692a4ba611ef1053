//! `paper-tuned`: Algorithm 1 of Xiong et al. 2017 as skyframe first flew it, before
//! `paper` followed the printed lines; kept because it flies better. Where it departs
//! from the print (docs/viewfinding.md): x_p compounds frame to frame; the balance step
//! overwrites roll and yaw; an axis whose term did not change keeps its last command;
//! the rule-of-thirds moves need lambda_point > 0; with the point term off, throttle
//! follows t / H.
//!
//! Each frame: (u, v) runs from the subjects' centre of mass to the nearest third
//! point, (s, t) from it to the image centre, d from the subjects' area ratio to the
//! nearest ideal ratio r. lambda_1 = v/H, lambda_2 = u/W, lambda_3 = (u^2+v^2)/(W^2+H^2),
//! lambda_4 = s/W, lambda_5 = (s^2+t^2)/(W^2+H^2). The sticks start at
//! x_t = x_r = x_y = x_p = 0.25. An adjustment is applied only when its score term
//! changed since the previous frame (otherwise the axis keeps its last command):
//! E_RT drives throttle (lambda_1), roll (lambda_2) and yaw (lambda_3); E_VB drives roll
//! (lambda_4) and yaw (lambda_5); E_RS updates x_p = (d / r) x_p. Converged when E > tau
//! and every lambda of an active term is below delta.

use super::{Decision, Strategy, StrategyDisplay, View};
use crate::compose::Score;
use crate::config::settings::{SearchParams, StrategyKind};
use crate::drone::Stick;

use super::paper_alg1::{Measure, CHANGED, START};

/// The tuned variant's state.
pub struct PaperTuned {
    params: SearchParams,
    previous: Option<Score>,
    x_p: f64,
    stick: Stick,
    lambdas: [f64; 5],
    frames: u32,
}

impl PaperTuned {
    /// The tuned variant with tau and delta from the profile.
    pub fn new(params: SearchParams) -> PaperTuned {
        PaperTuned {
            params,
            previous: None,
            x_p: START,
            stick: Stick::HOVER,
            lambdas: [0.0; 5],
            frames: 0,
        }
    }
}

fn changed(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() > CHANGED,
        (None, None) => false,
        _ => true,
    }
}

impl Strategy for PaperTuned {
    fn kind(&self) -> StrategyKind {
        StrategyKind::PaperTuned
    }

    fn reset(&mut self) {
        *self = PaperTuned::new(self.params);
    }

    fn step(&mut self, view: &View) -> Decision {
        let Some(layout) = view.layout else {
            return Decision {
                stick: self.stick,
                converged: false,
                gimbal_pitch_deg: None,
            };
        };
        let Some(m) = Measure::of(layout, view.style) else {
            return Decision::HOVER;
        };
        let (h, l, u, s, t, r, d) = (layout.height, m.lambdas, m.u, m.s, m.t, m.r, m.d);
        self.lambdas = l;
        let score = view.score;
        let prev = self.previous.unwrap_or_default();
        let style = view.style;
        let rt_on = style.weights.rt > 0.0 && style.thirds.point > 0.0;
        let vb_on = style.weights.vb > 0.0;
        let rs_on = style.weights.rs > 0.0;
        if rt_on && (self.previous.is_none() || changed(score.e_rt, prev.e_rt)) {
            // Subject below its third point (v > 0): descend so that it rises in the image.
            self.stick.throttle = -START * l[0];
            self.stick.roll = START * l[1];
            // lambda_3 carries no sign as printed: the sign is taken from u.
            self.stick.yaw = START * l[2] * u.signum();
        }
        if vb_on && (self.previous.is_none() || changed(score.e_vb, prev.e_vb)) {
            self.stick.roll = START * l[3];
            // lambda_5 carries no sign as printed: the sign is taken from s.
            self.stick.yaw = START * l[4] * s.signum();
            if !rt_on {
                // With the point term off (the centred styles) the algorithm's vertical
                // target is the image centre, not a third point: throttle follows t / H.
                // Without it the validation target could never be brought to the centre.
                self.stick.throttle = -START * t / h;
            }
        }
        if rs_on && (self.previous.is_none() || changed(score.e_rs, prev.e_rs)) {
            self.x_p = if r > 0.0 { (d / r) * self.x_p } else { 0.0 };
            self.stick.pitch = self.x_p;
        }
        self.previous = Some(score);
        self.frames += 1;
        let active: Vec<f64> = [
            (rt_on, l[0]),
            (rt_on, l[1]),
            (rt_on, l[2]),
            (vb_on, l[3]),
            (vb_on, l[4]),
        ]
        .into_iter()
        .filter(|(on, _)| *on)
        .map(|(_, x)| x)
        .collect();
        let converged =
            score.e > self.params.tau && active.iter().all(|x| x.abs() < self.params.delta);
        if converged {
            self.stick = Stick::HOVER;
        }
        Decision {
            stick: self.stick,
            converged,
            gimbal_pitch_deg: None,
        }
    }

    fn display(&self) -> StrategyDisplay {
        StrategyDisplay {
            operation: format!("adjusting (x_p {:.3})", self.x_p),
            iteration: self.frames,
            lambdas: Some(self.lambdas),
            ..StrategyDisplay::default()
        }
    }
}
