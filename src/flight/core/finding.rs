//! The view finder's side of the core: starting a search, the strategy's stick in
//! auto, the burst and the capture (handed to the photo sink).

use super::*;

/// The strategy's view of this tick, built from the core's fields one by one (so that
/// the strategy, another field, can be borrowed mutably beside it).
macro_rules! view {
    ($core:ident, $dt:expr, $fresh:expr) => {
        View {
            t: $core.link.now(),
            dt: $dt,
            layout: if $fresh { $core.layout.as_ref() } else { None },
            score: $core.score,
            style: &$core.style,
            pose: $core.pose,
            velocity: $core.telemetry.map_or([0.0; 3], |t| t.velocity),
            camera: $core.cfg.camera,
            top_speed: $core.cfg.top_speed,
            max_climb: $core.cfg.max_climb,
            max_yaw_rate: $core.cfg.max_yaw_rate,
            fence: $core.fence,
        }
    };
}

impl FlightCore {
    pub(super) fn start_search(&mut self) {
        self.strategy.reset();
        self.best = None;
        self.phase = if self.subject_count > 0 {
            Phase::Searching
        } else {
            Phase::Scanning
        };
    }

    pub(super) fn capture(&mut self, why: &str) {
        let Some(frame) = self.frame.clone() else {
            self.event(EventKind::Error, "no frame yet: nothing captured");
            return;
        };
        let layout = self.layout.clone().unwrap_or(Layout {
            width: frame.image.width as f64,
            height: frame.image.height as f64,
            subjects: vec![],
            lines: vec![],
        });
        self.capture_view(&frame, layout, self.score, why);
    }

    pub(super) fn capture_view(&mut self, frame: &Frame, layout: Layout, score: Score, why: &str) {
        let Some(sink) = self.photos.as_mut() else {
            self.event(EventKind::Error, "no photo folder: nothing captured");
            return;
        };
        let capture = Capture {
            frame: frame.clone(),
            report: ScoreReport::new(&layout, &self.style.name, score),
            style: self.style.name.clone(),
            strategy: self.cfg.strategy.name(),
            pose: self.pose,
            telemetry: self.telemetry,
            link: self.link_name.clone(),
            flight_time_s: self.took_off_at.map_or(0.0, |at| self.link.now() - at),
            link_time_s: self.link.now(),
            taken_ms: crate::drone::clock::now_ms(),
        };
        match sink.keep(&capture) {
            Ok(path) => {
                self.photos_taken.push((self.link.now(), path.clone()));
                self.captured_view = Some((score, layout));
                self.event(
                    EventKind::Captured,
                    format!("{} ({why}, E {:.3})", path.display(), score.e),
                );
            }
            Err(e) => self.event(EventKind::Error, e.to_string()),
        }
    }

    pub(super) fn auto_stick(&mut self, dt: f64, fresh: bool, changed: bool) -> Stick {
        let has_subject = self.subject_count > 0;
        if fresh && has_subject && self.best.as_ref().is_none_or(|b| self.score.e > b.score.e) {
            if let Some(layout) = &self.layout {
                self.best = Some(BestView {
                    score: self.score,
                    layout: layout.clone(),
                    pose: self.pose,
                });
            }
        }
        match self.phase {
            Phase::Scanning => {
                if has_subject {
                    self.start_search();
                    Stick::HOVER
                } else {
                    Stick {
                        yaw: self.cfg.search.chi_y,
                        ..Stick::HOVER
                    }
                }
            }
            Phase::Searching => {
                if self.no_subject_for > LOST_AFTER_S {
                    self.event(EventKind::SubjectLost, "the subject left the view");
                    self.phase = Phase::Lost;
                    self.lost = self.best.as_ref().map(|b| FlyTo::new(b.pose, false));
                    return Stick::HOVER;
                }
                let view = view!(self, dt, fresh);
                let d = self.strategy.step(&view);
                if d.converged {
                    self.phase = Phase::Converged;
                    self.converged_for = 0.0;
                    self.burst = None;
                    self.event(EventKind::Converged, format!("E {:.3}", self.score.e));
                    return Stick::HOVER;
                }
                d.stick
            }
            Phase::Converged => {
                // A short burst at the converged pose: keep the best-scoring frame of the
                // next BURST_S seconds (a detector can miss a frame; lines jitter), and
                // save it. After a second with no subject seen, save what there is.
                self.converged_for += dt;
                if fresh && has_subject && self.burst.as_ref().is_none_or(|b| self.score.e > b.0.e)
                {
                    if let (Some(frame), Some(layout)) = (&self.frame, &self.layout) {
                        self.burst = Some((self.score, layout.clone(), frame.clone()));
                    }
                }
                let done = (self.burst.is_some() && self.converged_for >= BURST_S)
                    || self.converged_for > 1.0;
                if done {
                    match self.burst.take() {
                        Some((score, layout, frame)) => {
                            self.capture_view(&frame, layout, score, "converged")
                        }
                        None => self.capture("converged"),
                    }
                    self.phase = Phase::Holding;
                    self.hold_reference =
                        self.captured_view.as_ref().map_or(self.score.e, |c| c.0.e);
                }
                Stick::HOVER
            }
            Phase::Holding => {
                let tau = self.cfg.search.tau;
                let dropped = fresh && self.score.e < (tau.min(self.hold_reference) - 0.05);
                if changed
                    || dropped
                    || (fresh && !has_subject && self.no_subject_for > LOST_AFTER_S)
                {
                    let why = if changed {
                        "the subjects changed"
                    } else if has_subject {
                        "E fell below tau"
                    } else {
                        "the subject left the view"
                    };
                    self.event(EventKind::SearchRestarted, why);
                    self.start_search();
                }
                Stick::HOVER
            }
            Phase::Lost => {
                if has_subject {
                    self.start_search();
                    return Stick::HOVER;
                }
                let view = view!(self, dt, fresh);
                match self.lost.as_mut() {
                    Some(f) => {
                        let (s, arrived) = f.step(&view);
                        if arrived {
                            self.lost = None;
                            self.phase = Phase::Scanning;
                        }
                        s
                    }
                    None => {
                        self.phase = Phase::Scanning;
                        Stick::HOVER
                    }
                }
            }
            Phase::Idle | Phase::Manual => Stick::HOVER,
        }
    }
}
