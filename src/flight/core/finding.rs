//! The view finder's side of the core: starting a search, feeding the view finder each
//! tick in auto and flying its stick, and the captures (handed to the photo sink).

use super::*;

impl FlightCore {
    pub(super) fn start_search(&mut self) {
        self.finder.start(self.subject_count);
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
            strategy: self.finder.kind().name(),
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
        let view = View {
            t: self.link.now(),
            dt,
            layout: if fresh { self.layout.as_ref() } else { None },
            score: self.score,
            style: &self.style,
            pose: self.pose,
            velocity: self.telemetry.map_or([0.0; 3], |t| t.velocity),
            camera: self.cfg.camera,
            top_speed: self.cfg.top_speed,
            max_climb: self.cfg.max_climb,
            max_yaw_rate: self.cfg.max_yaw_rate,
            fence: self.fence,
        };
        let seen = Seen {
            subjects: self.subject_count,
            changed,
            no_subject_for: self.no_subject_for,
            frame: self.frame.as_ref(),
        };
        let step = self.finder.step(&view, seen);
        for (kind, detail) in step.events {
            self.event(kind, detail);
        }
        if let Some(shot) = step.shot {
            match shot {
                Shot::Best(score, layout, frame) => {
                    self.capture_view(&frame, layout, score, "converged")
                }
                Shot::Current => self.capture("converged"),
            }
            let e = self.captured_view.as_ref().map_or(self.score.e, |c| c.0.e);
            self.finder.held_at(e);
        }
        step.stick
    }
}
