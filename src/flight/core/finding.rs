//! The view finder's side of the core: starting a search, feeding the view finder each
//! tick in auto and flying its stick, and the captures (handed to the photo sink, whose
//! outcomes come back here: saved, held for another try, or lost).

use super::*;
use crate::config::settings::SaveFailure;
use crate::flight::capture::{Kept, Outcome};

impl FlightCore {
    pub(super) fn start_search(&mut self) {
        self.finder.start(self.sight.subjects());
    }

    /// Takes a photo of the newest observation's frame (`why`: for the event log).
    pub(super) fn capture(&mut self, why: &'static str) -> Result<(), Refusal> {
        let Some(frame) = self.sight.frame().cloned() else {
            return Err(Refusal::NoFrame);
        };
        let layout = self.sight.layout().cloned().unwrap_or(Layout {
            width: frame.image.width() as f64,
            height: frame.image.height() as f64,
            subjects: vec![],
            lines: vec![],
        });
        self.capture_view(frame, layout, self.sight.score(), why);
        Ok(())
    }

    /// Puts a photo of `frame` in the outbox, for the driver to hand to the photo sink.
    pub(super) fn capture_view(
        &mut self,
        frame: Frame,
        layout: Layout,
        score: Score,
        why: &'static str,
    ) {
        let still = self.trigger_still();
        self.photos.took(Capture {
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
            flight_time_s: self.status.since_take_off(self.link.now()),
            link_time_s: self.link.now(),
            taken_ms: crate::drone::clock::now_ms(),
            still,
        });
    }

    /// The photos taken since the last call, for the photo sink.
    pub fn take_captures(&mut self) -> Vec<Capture> {
        self.photos.take_outbox()
    }

    /// What became of a photo the sink was given.
    pub fn photo_outcome(&mut self, kept: Kept) {
        let c = kept.capture;
        match kept.outcome {
            Outcome::Saved { path, tries } => {
                let again = if tries > 1 {
                    format!(", saved at try {tries}")
                } else {
                    String::new()
                };
                // The count and the folder first, the folder ending in a slash: a line
                // too long for the panel shortens the photo's path to its name and keeps
                // the folder whole.
                let folder = path
                    .parent()
                    .map_or(String::new(), |d| format!("{}/", d.display()));
                self.event(
                    EventKind::Captured,
                    format!(
                        "photo {} in {folder}: {} ({}, E {:.3}{again})",
                        self.photos.saved_count() + 1,
                        path.display(),
                        c.why,
                        c.score.e,
                    ),
                );
                self.photos.saved(c.link_time_s, path);
            }
            Outcome::Held { why } => self.photo_failed(&format!(
                "photo not saved: {why}; it is held in memory and saved again every 2 s"
            )),
            Outcome::Lost { why, tries } => self.event(
                EventKind::Error,
                format!("photo lost after {tries} tries: {why}"),
            ),
        }
    }

    /// The sink refused a photo (`why`): it was not taken.
    pub fn photo_refused(&mut self, why: &str) {
        self.photo_failed(why);
    }

    /// The photo folder's disk has been inside one write for `secs`: said once a stall.
    pub fn photo_disk_stalled(&mut self, folder: &std::path::Path, secs: Option<f64>) {
        match self.photos.disk_busy(secs) {
            Some(Stall::Began(s)) => {
                self.photo_failed(&format!(
                    "disk not answering: the photo folder {} has not finished a write for {s:.1} s; photos wait in memory",
                    folder.display()
                ));
            }
            Some(Stall::Ended) => {
                self.event(
                    EventKind::Error,
                    format!("the disk of {} answers again", folder.display()),
                );
            }
            None => {}
        }
    }

    /// A photo could not be kept: said, and the profile's `capture.on_save_failure` done.
    fn photo_failed(&mut self, why: &str) {
        match self.cfg.on_save_failure {
            SaveFailure::Retry => self.event(EventKind::Error, why.to_string()),
            SaveFailure::Land => {
                self.event(
                    EventKind::Error,
                    format!("{why}; landing (capture.on_save_failure = \"land\")"),
                );
                if self.status.can_land() {
                    self.handle(Intent::Land);
                }
            }
        }
    }

    /// What a strategy (or the coach) sees of this tick: `layout` and its `score`, in
    /// `style` (the core's own: passed in, so that the view borrows only it and the
    /// layout).
    pub(super) fn view<'a>(
        &self,
        style: &'a Style,
        dt: f64,
        layout: Option<&'a Layout>,
        score: Score,
    ) -> View<'a> {
        View {
            t: self.link.now(),
            dt,
            layout,
            score,
            style,
            pose: self.pose,
            velocity: self.telemetry.map_or([0.0; 3], |t| t.velocity),
            camera: self.cfg.camera,
            top_speed: self.cfg.top_speed,
            max_climb: self.cfg.max_climb,
            max_yaw_rate: self.cfg.max_yaw_rate,
            fence: self.status.fence(),
            gimbal: self.gimbal.view(self.sight.frame().map(|f| f.t)),
        }
    }

    pub(super) fn auto_stick(&mut self, dt: f64, fresh: bool, changed: bool) -> Stick {
        let (search_layout, search_score) = self.sight.search_view();
        let view = self.view(
            &self.style,
            dt,
            search_layout.filter(|_| fresh),
            search_score,
        );
        let seen = Seen {
            subjects: self.sight.subjects(),
            changed,
            no_subject_for: self.sight.no_subject_for(),
            frame: self.sight.frame(),
            shown: self
                .sight
                .layout()
                .filter(|_| fresh)
                .map(|l| (l, self.sight.score())),
            level: self.sight.level(),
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
                    if let Err(refusal) = self.capture("converged") {
                        self.refuse(refusal);
                    }
                    self.sight.score().e
                }
            };
            self.finder.held_at(e);
        }
        if let Some(pitch) = step.gimbal_pitch_deg {
            self.gimbal.ask(pitch);
        }
        step.stick
    }
}
