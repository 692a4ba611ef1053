//! Applying what the failsafes ask, and the geofence's cut of every stick.

use super::*;

impl FlightCore {
    /// Carries out what the failsafes asked.
    pub(super) fn apply(&mut self, actions: Vec<FailsafeAction>) {
        for action in actions {
            match action {
                FailsafeAction::Say(kind, detail) => self.event(kind, detail),
                FailsafeAction::HoverIfAuto(why) => {
                    if self.status.mode() == Mode::Auto {
                        self.leave_auto(why);
                        self.hover_now();
                    }
                }
                FailsafeAction::Land(why) => {
                    self.manual = None;
                    self.failsafes.operator_back();
                    if self.status.can_land() {
                        self.leave_auto(why);
                        self.handle(Intent::Land);
                    }
                }
                FailsafeAction::RestartVision(why) => {
                    let was_auto = self.status.mode() == Mode::Auto;
                    self.leave_auto("vision stalled: hovering");
                    if was_auto {
                        self.hover_now();
                    }
                    self.event(
                        EventKind::VisionStalled,
                        format!("vision stalled ({why}): hovering; restarting vision, f resumes"),
                    );
                    if let Err(e) = self.vision.restart() {
                        self.event(EventKind::Error, format!("vision did not restart: {e}"));
                    }
                }
                FailsafeAction::GraceOver => self.handle(Intent::Land),
            }
        }
    }

    /// Sends `stick`, clamped to the profile's limits and cut at the geofence, when the
    /// drone is in the air; it becomes the stick the Snapshot shows.
    pub(super) fn fly(&mut self, stick: Stick) {
        let stick = self.fenced(self.cfg.limits.clamp(stick));
        self.stick = stick;
        if self.status.mode().airborne() {
            if let Err(e) = self.link.send(stick) {
                self.event(EventKind::Error, format!("command not sent: {e}"));
            }
        }
    }

    /// The stick with what would carry the drone out of the geofence cut.
    pub(super) fn fenced(&mut self, stick: Stick) -> Stick {
        if !matches!(self.status.mode(), Mode::Manual | Mode::Auto) {
            return stick;
        }
        let rates = StickRates {
            speed: self.cfg.top_speed,
            climb: self.cfg.max_climb,
        };
        let velocity = self.telemetry.map_or([0.0; 3], |t| t.velocity);
        let fence = self.status.fence();
        let cut = fence.cut(stick, self.pose, velocity, rates);
        if let Some(by) = cut.by {
            let now = self.link.now();
            if self.status.fence_report_due(now) {
                let p = self.pose.xyz();
                self.event(
                    EventKind::Geofence,
                    format!(
                        "stick cut at {by} (altitude {:.1} m of {:.1}, {:.1} m of {:.1} from take-off)",
                        p[2],
                        fence.hi[2],
                        fence.distance_from_home(p),
                        fence.max_distance
                    ),
                );
            }
        }
        self.cfg.limits.clamp(cut.stick)
    }
}
