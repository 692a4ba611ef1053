//! The Snapshot, built in one place and published once on the watch channel, behind an
//! `Arc`: its readers share it. Events are not in it: they go on the event log's stream.

use super::*;

impl FlightCore {
    /// Publishes a snapshot now (the tick does this; call it after intents so that the
    /// screen shows their effect without waiting for the next tick).
    pub fn publish(&mut self) {
        let now = self.link.now();
        let prev = self.snapshot.borrow();
        let phase = self.finder.phase();
        let mode = self.status.mode();
        if (prev.mode, prev.phase) != (mode, phase) {
            tracing::info!(t = now, mode = ?mode, ?phase, "mode");
        }
        if prev.stick != self.stick {
            tracing::debug!(t = now, stick = ?self.stick, "stick");
        }
        drop(prev);
        if let Some(h) = self.telemetry.map(|t| t.health) {
            // Logged when loss moves 5 points or the frame rate halves or doubles since
            // it was last logged.
            let moved = self.logged_health.is_none_or(|p| {
                let fps = (h.fps + 1.0) / (p.fps + 1.0);
                (h.loss - p.loss).abs() >= 0.05 || !(0.5..=2.0).contains(&fps)
            });
            if moved {
                tracing::info!(t = now, loss = h.loss, fps = h.fps, rtt_ms = ?h.rtt_ms, "link health");
                self.logged_health = Some(h);
            }
        }
        let snap = Snapshot {
            t: now,
            ticks: self.ticks,
            link: self.link_name.clone(),
            profile: self.cfg.profile.clone(),
            mode,
            phase,
            telemetry: self.telemetry,
            layout: self.sight.layout().cloned(),
            score: self.sight.score(),
            style: self.style.name.clone(),
            strategy: self.finder.kind(),
            detector: Some(self.vision.detector()),
            display: self.finder.display(),
            stick: self.stick,
            last_photo: self.photos.last_saved().map(|p| p.to_path_buf()),
            first_photo: self.photos.first_saved().cloned(),
            photos: self.photos.saved_count(),
            shots: self.photos.shots(),
            captured: self.photos.captured_view().cloned(),
            best: self.finder.best().cloned(),
            auto_started: self.status.auto_started(),
            path_m: self.path_m,
            events: Vec::new(),
            events_total: self.events.len(),
            recording: self.recording.clone(),
            frame: self
                .sight
                .latest_frame()
                .map(|f| (f.index, f.image.clone())),
            pose: self.pose,
            home: self.status.home(),
            tau: self.cfg.search.tau,
            flight_time_s: self.status.flight_time(now),
            operator_lost_landing_in: self.failsafes.landing_in(now),
            battery_thresholds: [
                self.cfg.failsafe.battery_warn_pct,
                self.cfg.failsafe.battery_land_pct,
            ],
            battery_left_s: self.drain.seconds_left(self.cfg.failsafe.battery_land_pct),
            auto_queued: self.status.auto_queued(),
            target: self.style.target,
            fence: Some(self.status.fence()),
            placed: self.guide.placed(),
            coaching: self.guide.coaching(),
            advice: self.guide.advice(),
            tilt: self.gimbal.shown(),
        };
        self.snapshot.send_replace(Arc::new(snap));
    }
}
