//! The camera's gimbal as the core uses it: whether it answers (its attitude heard in
//! the last `GIMBAL_SILENT_AFTER_S`, and nobody else holding its control), what the
//! strategy may see of it, and the pitch the core last asked for, which it keeps
//! pointing every tick. A gimbal that stops answering is left alone, with an event:
//! the servo places the view by throttle only until it answers again.

use super::Refusal;
use crate::drone::{GimbalReport, GIMBAL_SILENT_AFTER_S};
use crate::finder::GimbalView;
use crate::flight::events::EventKind;
use crate::flight::snapshot::TiltShown;

/// Why a gimbal the vehicle has is not used.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Out {
    /// Its attitude has not been heard for this long, s (infinite: never).
    Silent(f64),
    /// Another station holds its control (system, component unknown to the report).
    HeldByAnother,
}

/// The core's view of the gimbal.
#[derive(Debug, Default)]
pub(super) struct GimbalWatch {
    /// The gimbal as last reported, when it answers.
    usable: Option<GimbalReport>,
    /// Why it is not used, while the vehicle reports one that does not answer.
    out: Option<Out>,
    /// Whether it answered at some time in this flight.
    answered: bool,
    /// The pitch asked of it, degrees.
    commanded: Option<f64>,
    /// The reported pitch over the last `HISTORY_S`: (link time, degrees).
    history: std::collections::VecDeque<(f64, f64)>,
}

/// Seconds of reported pitch kept, to tell where the gimbal pointed when a frame was
/// taken (vision answers a few frames late).
const HISTORY_S: f64 = 2.0;

impl GimbalWatch {
    /// Takes this tick's report of the gimbal (the telemetry's) at link time `now`; a
    /// line for the event log when the gimbal stops or starts answering.
    pub fn update(&mut self, report: Option<GimbalReport>, now: f64) -> Option<String> {
        if let Some(p) = report.and_then(|g| g.pitch_deg) {
            self.history.push_back((now, p));
            while self
                .history
                .front()
                .is_some_and(|(t, _)| *t < now - HISTORY_S)
            {
                self.history.pop_front();
            }
        }
        let Some(g) = report else {
            // No gimbal (or none found yet): nothing to say unless one was in use.
            let was = self.usable.take();
            return was.map(|_| {
                "the gimbal is no longer reported: the servo places the view by throttle only"
                    .to_string()
            });
        };
        let out = if g.controlled && !g.ours {
            Some(Out::HeldByAnother)
        } else {
            match (g.pitch_deg, g.attitude_age_s) {
                (Some(_), Some(age)) if age <= GIMBAL_SILENT_AFTER_S => None,
                (_, age) => Some(Out::Silent(age.unwrap_or(f64::INFINITY))),
            }
        };
        let before = (self.usable.is_some(), self.out);
        match out {
            None => {
                self.usable = Some(g);
                self.out = None;
            }
            Some(o) => {
                self.usable = None;
                self.out = Some(o);
            }
        }
        let said = match (before, out) {
            ((true, _), Some(Out::Silent(age))) => Some(format!(
                "the gimbal stopped answering (no attitude for {age:.1} s): no more tilt commands; the servo places the view by throttle only"
            )),
            ((_, prev), Some(Out::HeldByAnother)) if prev != Some(Out::HeldByAnother) => {
                Some("gimbal control is held by another station: no tilt commands; the servo places the view by throttle only".to_string())
            }
            ((false, Some(_)), None) => Some(format!(
                "the gimbal answers again (pitch {:+.0} degrees): the servo tilts it",
                g.pitch_deg.unwrap_or(0.0)
            )),
            _ => None,
        };
        if out.is_none() {
            self.answered = true;
        }
        said
    }

    /// The gimbal as a strategy sees it, while it answers: its pitch when the frame of
    /// link time `frame_t` was taken (the newest report without one).
    pub fn view(&self, frame_t: Option<f64>) -> Option<GimbalView> {
        let g = self.usable?;
        let now = g.pitch_deg?;
        let then = frame_t.and_then(|t| {
            self.history
                .iter()
                .rev()
                .find(|(at, _)| *at <= t + 1e-9)
                .map(|(_, p)| *p)
        });
        Some(GimbalView {
            pitch_deg: then.unwrap_or(now),
            range_deg: (g.pitch_min_deg, g.pitch_max_deg),
            commanded_deg: self.commanded,
        })
    }

    /// Asks for `pitch_deg`, clamped to the reported range; `None` (nothing asked) while
    /// the gimbal does not answer.
    pub fn ask(&mut self, pitch_deg: f64) -> Option<f64> {
        let pitch = self.usable?.clamp(pitch_deg)?;
        self.commanded = Some(pitch);
        Some(pitch)
    }

    /// The pitch to keep pointing this tick, while the gimbal answers.
    pub fn holding(&self) -> Option<f64> {
        self.usable.and(self.commanded)
    }

    /// Asks nothing more until asked again.
    pub fn forget(&mut self) {
        self.commanded = None;
    }

    /// The tilt for the screen, where the vehicle reports a gimbal.
    pub fn shown(&self) -> Option<TiltShown> {
        let present = self.usable.is_some() || self.out.is_some();
        present.then(|| TiltShown {
            asked_deg: self.commanded,
            pitch_deg: self.usable.and_then(|g| g.pitch_deg),
            answering: self.usable.is_some(),
        })
    }
}

impl super::FlightCore {
    /// Reads the gimbal's report from this tick's telemetry, and logs it when the gimbal
    /// stops or starts answering.
    pub(super) fn watch_gimbal(&mut self) {
        let report = self
            .telemetry
            .and_then(|t| t.vehicle)
            .and_then(|v| v.gimbal);
        if let Some(said) = self.gimbal.update(report, self.link.now()) {
            self.event(EventKind::Warning, said);
        }
    }

    /// Keeps the gimbal pointed where it was last asked to, while it answers (a link
    /// that streams the angle stops once this stops).
    pub(super) fn point_gimbal(&mut self) {
        if let Some(pitch) = self.gimbal.holding() {
            if let Err(e) = self.link.point_gimbal(pitch) {
                self.gimbal_refused(&e.to_string());
            }
        }
    }

    /// Tilts the gimbal by hand by `step_deg` (positive up) from where it was asked to
    /// point (or where it points), clamped to its range: manual input, so auto is left
    /// as for a stick.
    pub(super) fn tilt_by_hand(&mut self, step_deg: f64) -> Result<(), Refusal> {
        let Some(view) = self.gimbal.view(None) else {
            return Err(Refusal::NoGimbal);
        };
        if !step_deg.is_finite() {
            return Err(Refusal::NoGimbal);
        }
        self.leave_auto("manual tilt");
        let from = view.commanded_deg.unwrap_or(view.pitch_deg);
        // One press moves the tilt at most a tenth of the range.
        let most = (view.range_deg.1 - view.range_deg.0) / 10.0;
        self.gimbal.ask(from + step_deg.clamp(-most, most));
        Ok(())
    }

    /// The link would not point the gimbal: said once, and nothing more is asked.
    fn gimbal_refused(&mut self, why: &str) {
        self.gimbal.forget();
        self.event(EventKind::Error, format!("gimbal not pointed: {why}"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gimbal(age: f64) -> GimbalReport {
        GimbalReport {
            pitch_deg: Some(-10.0),
            yaw_deg: Some(0.0),
            pitch_min_deg: -90.0,
            pitch_max_deg: 30.0,
            ours: true,
            controlled: true,
            attitude_age_s: Some(age),
        }
    }

    #[test]
    fn a_silent_gimbal_is_left_alone_with_one_event_and_taken_back_when_it_answers() {
        let mut w = GimbalWatch::default();
        assert_eq!(w.update(Some(gimbal(0.1)), 0.0), None);
        assert_eq!(w.view(None).unwrap().pitch_deg, -10.0);
        // Where it pointed when a frame was taken, not where it points now.
        let moved = GimbalReport {
            pitch_deg: Some(-14.0),
            ..gimbal(0.1)
        };
        w.update(Some(moved), 0.5);
        assert_eq!(w.view(Some(0.2)).unwrap().pitch_deg, -10.0);
        assert_eq!(w.view(Some(0.5)).unwrap().pitch_deg, -14.0);
        assert_eq!(w.view(None).unwrap().pitch_deg, -14.0);
        assert_eq!(w.ask(-120.0), Some(-90.0), "clamped to the range");
        assert_eq!(w.ask(f64::NAN), None, "not a number: nothing asked");
        assert_eq!(w.holding(), Some(-90.0));
        let said = w.update(Some(gimbal(1.5)), 0.0).unwrap();
        assert!(said.contains("stopped answering") && said.contains("throttle only"));
        assert_eq!(w.view(None), None);
        assert_eq!((w.holding(), w.ask(0.0)), (None, None), "no more commands");
        assert_eq!(w.update(Some(gimbal(2.5)), 0.0), None, "said once");
        let back = w.update(Some(gimbal(0.0)), 0.0).unwrap();
        assert!(back.contains("answers again"), "{back}");
        assert_eq!(w.holding(), Some(-90.0));
    }

    #[test]
    fn a_gimbal_held_by_another_station_is_never_pointed() {
        let mut w = GimbalWatch::default();
        let theirs = GimbalReport {
            ours: false,
            ..gimbal(0.1)
        };
        let said = w.update(Some(theirs), 0.0).unwrap();
        assert!(said.contains("another station"), "{said}");
        assert_eq!((w.view(None), w.ask(-20.0)), (None, None));
        // Nobody's: anyone may point it (the link then takes control).
        let free = GimbalReport {
            ours: false,
            controlled: false,
            ..gimbal(0.1)
        };
        assert!(w.update(Some(free), 0.0).is_some());
        assert_eq!(w.ask(-20.0), Some(-20.0));
        // No gimbal reported at all (a body-mounted camera): nothing said, nothing asked.
        let mut none = GimbalWatch::default();
        assert_eq!(none.update(None, 0.0), None);
        assert_eq!(none.update(None, 0.0), None);
        assert_eq!(none.ask(0.0), None);
    }
}
