//! The core's intents: what each one does in each mode. Abort, manual input and
//! emergency act at once; refusals say why.

use super::*;

impl FlightCore {
    /// Seconds the drone has been silent, when it is not answering (never heard, or no
    /// telemetry for longer than `failsafe.link_lost_s`); None while it answers.
    fn drone_silent_s(&mut self) -> Option<f64> {
        if !self.link.ready() {
            return Some(f64::INFINITY);
        }
        let silent = self
            .link
            .telemetry()
            .map_or(f64::INFINITY, |t| t.health.since_telemetry_s);
        (silent > self.cfg.failsafe.link_lost_s).then_some(silent)
    }

    /// Takes one intent. Abort, manual input and emergency act at once.
    pub fn handle(&mut self, intent: Intent) {
        if !matches!(intent, Intent::OperatorLost) {
            // Any word from the operator: they are back, the landing countdown stops.
            self.failsafes.operator_back();
        }
        let cancels_queue = matches!(
            intent,
            Intent::Abort
                | Intent::StopAuto
                | Intent::Land
                | Intent::Manual(_)
                | Intent::Emergency
                | Intent::OperatorLost
        );
        if cancels_queue && self.auto_queued {
            self.auto_queued = false;
            self.event(EventKind::Manual, "queued auto view finding cancelled");
        }
        match intent {
            Intent::StartRecording | Intent::StopRecording => {}
            // The hangup comes twice (the signal and the screen): the countdown runs on.
            Intent::OperatorLost if self.failsafes.operator_countdown() => {}
            Intent::OperatorLost => {
                if self.mode.airborne() && self.mode != Mode::Landing {
                    self.manual = None;
                    self.leave_auto("operator lost");
                    self.hover_now();
                    let now = self.link.now();
                    self.failsafes.operator_lost(now);
                    self.event(
                        EventKind::OperatorLost,
                        format!(
                            "operator lost: hovering, landing in {:.0} s",
                            self.cfg.failsafe.operator_lost_grace_s
                        ),
                    );
                } else {
                    self.event(EventKind::OperatorLost, "operator lost on the ground");
                }
            }
            Intent::Arm => match self.mode {
                Mode::Disarmed => match self.drone_silent_s() {
                    Some(silent) => self.event(
                        EventKind::Error,
                        format!(
                            "no drone: nothing has answered on {} ({}); check that it is on and on this network",
                            self.link_name,
                            if silent.is_finite() {
                                format!("silent for {silent:.0} s")
                            } else {
                                "never heard".to_string()
                            }
                        ),
                    ),
                    None => {
                        self.mode = Mode::Armed;
                        self.event(EventKind::Armed, "motors armed");
                    }
                },
                _ => self.event(EventKind::Error, "already armed"),
            },
            Intent::Disarm => match self.mode {
                Mode::Armed => self.mode = Mode::Disarmed,
                m if m.airborne() => {
                    self.event(EventKind::Error, "cannot disarm in the air: land first")
                }
                _ => {}
            },
            Intent::TakeOff if self.failsafes.battery_level() == BatteryLevel::Critical => self.event(
                EventKind::Error,
                format!(
                    "take-off refused: the battery is at or below {:.0} % (failsafe.battery_land_pct); charge or swap it",
                    self.cfg.failsafe.battery_land_pct
                ),
            ),
            Intent::TakeOff => match self.mode {
                Mode::Armed => match self.link.takeoff() {
                    Ok(()) => {
                        self.mode = Mode::TakingOff;
                        self.control_lost = None;
                        // Home (and the fence's centre) is set from the next fresh
                        // telemetry: the pose may not have been read yet.
                        self.home = None;
                        self.took_off_at = Some(self.link.now());
                        self.event(EventKind::Takeoff, "taking off");
                    }
                    Err(e) => self.event(EventKind::Error, format!("take-off refused: {e}")),
                },
                Mode::Disarmed => self.event(EventKind::Error, "arm first (A), then take off"),
                Mode::Landing => self.event(
                    EventKind::Error,
                    "landing: take off again once it is on the ground",
                ),
                Mode::Emergency => self.event(
                    EventKind::Error,
                    "the motors were cut: take off again once it is on the ground",
                ),
                _ => self.event(EventKind::Error, "already in the air"),
            },
            Intent::Land => {
                if self.mode.airborne() && self.mode != Mode::Landing {
                    self.leave_auto("landing");
                    match self.link.land() {
                        Ok(()) => {
                            self.mode = Mode::Landing;
                            self.finder.stand_down(Phase::Idle);
                            self.event(EventKind::Landing, "landing");
                        }
                        Err(e) => self.event(EventKind::Error, format!("land refused: {e}")),
                    }
                } else if self.mode == Mode::Landing {
                    self.event(EventKind::Error, "already landing");
                } else {
                    self.event(EventKind::Error, "on the ground already: nothing to land");
                }
            }
            Intent::StartAuto if self.failsafes.link_lost() => self.event(
                EventKind::Error,
                "the link is lost: auto view finding waits for it to come back",
            ),
            Intent::StartAuto if self.control_lost.is_some() => self.event(
                EventKind::Error,
                "the vehicle's autopilot has control, not the station: auto view finding is off until the next take-off",
            ),
            Intent::StartAuto if self.failsafes.battery_level() == BatteryLevel::Critical => self.event(
                EventKind::Error,
                "the battery is critical: auto view finding is off until it is swapped",
            ),
            Intent::StartAuto => match self.mode {
                Mode::Manual => {
                    self.mode = Mode::Auto;
                    self.manual = None;
                    self.auto_started = Some(self.link.now());
                    self.start_search();
                }
                Mode::Auto => {}
                Mode::TakingOff if self.auto_queued => {
                    self.auto_queued = false;
                    self.event(EventKind::Manual, "queued auto view finding cancelled");
                }
                Mode::TakingOff => {
                    self.auto_queued = true;
                    self.event(
                        EventKind::Takeoff,
                        "auto view finding queued: it starts at the first steady hover",
                    );
                }
                Mode::Landing => self.event(
                    EventKind::Error,
                    "landing: auto view finding starts in the air",
                ),
                _ => self.event(
                    EventKind::Error,
                    "take off first: auto view finding starts in the air",
                ),
            },
            Intent::StopAuto | Intent::Abort => {
                self.manual = None;
                self.leave_auto(if intent == Intent::Abort {
                    "abort: hovering"
                } else {
                    "auto stopped"
                });
                self.hover_now();
            }
            Intent::Manual(stick) => {
                if matches!(self.mode, Mode::Auto | Mode::Manual) {
                    // Already flying by hand (or from a hover): the stick goes out now,
                    // not at the next tick.
                    let at_once = self.mode == Mode::Manual
                        && (self.manual.is_some() || self.stick == Stick::HOVER);
                    self.leave_auto("manual input");
                    let until = self.link.now() + self.cfg.manual_hold_s;
                    // The tick that takes the stick over hovers first (viewfinding.md).
                    if self.finder.phase() == Phase::Manual
                        && self.manual.is_none()
                        && self.stick != Stick::HOVER
                    {
                        self.hover_now();
                    }
                    self.manual = Some((self.cfg.limits.clamp(stick), until));
                    if at_once {
                        self.fly(stick);
                    }
                } else if self.mode == Mode::TakingOff {
                    self.event(
                        EventKind::Error,
                        "taking off: the sticks work once it hovers",
                    );
                } else {
                    self.event(
                        EventKind::Error,
                        "the sticks fly only in the air: arm (A) and take off (T) first",
                    );
                }
            }
            Intent::SetStyle(style) => {
                self.vision.set_circles(style.circles);
                self.setting_changed(format!("style {} (was {})", style.name, self.style.name));
                self.style = style;
                if self.mode == Mode::Auto {
                    self.start_search();
                }
            }
            Intent::SetStrategy(kind) => {
                self.setting_changed(format!(
                    "strategy {} (was {})",
                    kind.name(),
                    self.finder.kind().name()
                ));
                self.finder.set_strategy(kind);
                if self.mode == Mode::Auto {
                    self.start_search();
                }
            }
            Intent::Capture => self.capture("capture key"),
            Intent::Emergency if self.mode == Mode::Disarmed => self.event(
                EventKind::Error,
                "the motors are not running: nothing to cut",
            ),
            Intent::Emergency => {
                let _ = self.link.emergency();
                self.vehicle.fall_from_m = self.telemetry.map_or(0.0, |t| t.altitude);
                self.mode = Mode::Emergency;
                self.finder.stand_down(Phase::Idle);
                self.manual = None;
                self.event(EventKind::Emergency, "motors cut by the operator");
            }
        }
    }

    /// Logs a setting the operator changed; in auto the search starts again.
    fn setting_changed(&mut self, what: String) {
        let again = if self.mode == Mode::Auto {
            ", searching again"
        } else {
            ""
        };
        self.event(EventKind::Setting, format!("{what}{again}"));
    }
}
