//! The view finder's side of the core: starting a search, feeding the view finder each
//! tick in auto and flying its stick, and the captures (handed to the photo sink).

use super::*;

impl FlightCore {
    pub(super) fn start_search(&mut self) {
        self.finder.start(self.subject_count);
    }

    pub(super) fn capture(&mut self, why: &'static str) {
        let Some(frame) = self.frame.clone() else {
            self.event(EventKind::Error, "no frame yet: nothing captured");
            return;
        };
        let layout = self.layout.clone().unwrap_or(Layout {
            width: frame.image.width() as f64,
            height: frame.image.height() as f64,
            subjects: vec![],
            lines: vec![],
        });
        self.capture_view(frame, layout, self.score, why);
    }

    /// Puts a photo of `frame` in the outbox, for the driver to hand to the photo sink.
    pub(super) fn capture_view(
        &mut self,
        frame: Frame,
        layout: Layout,
        score: Score,
        why: &'static str,
    ) {
        self.outbox.push(Capture {
            report: ScoreReport::new(&layout, &self.style.name, score),
            frame,
            score,
            layout,
            why,
            style: self.style.name.clone(),
            strategy: self.finder.kind().name(),
            detector: self.vision.detector(),
            pose: self.pose,
            telemetry: self.telemetry,
            link: self.link_name.clone(),
            flight_time_s: self.took_off_at.map_or(0.0, |at| self.link.now() - at),
            link_time_s: self.link.now(),
            taken_ms: crate::drone::clock::now_ms(),
        });
    }

    /// The photos taken since the last call, for the photo sink.
    pub fn take_captures(&mut self) -> Vec<Capture> {
        std::mem::take(&mut self.outbox)
    }

    /// Where the photo sink kept `capture` (or why it could not).
    pub fn photo_kept(&mut self, capture: Capture, kept: Result<PathBuf, String>) {
        match kept {
            Ok(path) => {
                self.event(
                    EventKind::Captured,
                    format!(
                        "{} ({}, E {:.3})",
                        path.display(),
                        capture.why,
                        capture.score.e
                    ),
                );
                self.photos_taken.push((capture.link_time_s, path));
                self.captured_view = Some((capture.score, capture.layout));
            }
            Err(e) => self.event(EventKind::Error, e),
        }
    }

    pub(super) fn auto_stick(&mut self, dt: f64, fresh: bool, changed: bool) -> Stick {
        let (search_layout, search_score) = match &self.search_view {
            Some((layout, score)) => (Some(layout), *score),
            None => (self.layout.as_ref(), self.score),
        };
        let view = View {
            t: self.link.now(),
            dt,
            layout: search_layout.filter(|_| fresh),
            score: search_score,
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
            shown: self
                .layout
                .as_ref()
                .filter(|_| fresh)
                .map(|l| (l, self.score)),
            level: self.level,
        };
        let step = self.finder.step(&view, seen);
        for (kind, detail) in step.events {
            self.event(kind, detail);
        }
        if let Some(shot) = step.shot {
            // Hold at the E of the photo (the burst's best, or the live E).
            let e = match shot {
                Shot::Best(score, layout, frame) => {
                    self.capture_view(frame, layout, score, "converged");
                    score.e
                }
                Shot::Current => {
                    self.capture("converged");
                    self.score.e
                }
            };
            self.finder.held_at(e);
        }
        step.stick
    }
}
