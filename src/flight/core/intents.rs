//! The core's intents: what each one does in each mode. Abort, manual input and
//! emergency act at once; a refused intent returns its `Refusal`, which is logged.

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
                | Intent::Tilt(_)
                | Intent::Emergency
                | Intent::OperatorLost
        );
        if cancels_queue && self.status.unqueue_auto() {
            self.event(EventKind::Manual, "queued auto view finding cancelled");
        }
        let done = match intent {
            Intent::StartRecording | Intent::StopRecording => Ok(()),
            Intent::OperatorLost => {
                self.operator_lost();
                Ok(())
            }
            Intent::Arm => self.arm(),
            Intent::Disarm => self.disarm(),
            Intent::TakeOff => self.take_off(),
            Intent::Land => self.land(),
            Intent::StartAuto => self.start_auto(),
            Intent::StopAuto | Intent::Abort => {
                self.manual = None;
                self.leave_auto(if intent == Intent::Abort {
                    "abort: hovering"
                } else {
                    "auto stopped"
                });
                self.hover_now();
                Ok(())
            }
            Intent::Manual(stick) => self.manual_stick(stick),
            Intent::Tilt(step) => self.tilt_by_hand(step),
            Intent::SetStyle(style) => {
                self.set_style(style);
                Ok(())
            }
            Intent::SetStrategy(kind) => {
                self.set_strategy(kind);
                Ok(())
            }
            Intent::Capture => self.capture("capture key"),
            Intent::Coach(on) => {
                self.set_coaching(on);
                Ok(())
            }
            Intent::Emergency => self.cut_motors(),
        };
        if let Err(refusal) = done {
            self.refuse(refusal);
        }
    }

    /// Coaching on or off: said once a change.
    fn set_coaching(&mut self, on: bool) {
        if self.guide.set_coaching(on) {
            self.event(
                EventKind::Setting,
                if on {
                    "coaching on: the view finder's advice is drawn while you fly; the sticks stay yours"
                } else {
                    "coaching off"
                },
            );
        }
    }

    /// Logs a refused intent.
    pub(super) fn refuse(&mut self, refusal: Refusal) {
        self.event(EventKind::Error, refusal.to_string());
    }

    /// The operator is gone: in the air, hover and count down to a landing. The hangup
    /// comes twice (the signal and the screen): the countdown runs on.
    fn operator_lost(&mut self) {
        if self.failsafes.operator_countdown() {
            return;
        }
        if self.status.can_land() {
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

    fn arm(&mut self) -> Result<(), Refusal> {
        if self.status.mode() != Mode::Disarmed {
            return Err(Refusal::AlreadyArmed);
        }
        if let Some(silent_s) = self.drone_silent_s() {
            return Err(Refusal::NoDrone {
                link: self.link_name.clone(),
                silent_s,
            });
        }
        self.status.set_mode(Mode::Armed);
        self.event(EventKind::Armed, "motors armed");
        Ok(())
    }

    fn disarm(&mut self) -> Result<(), Refusal> {
        match self.status.mode() {
            Mode::Armed => self.status.set_mode(Mode::Disarmed),
            m if m.airborne() => return Err(Refusal::DisarmInTheAir),
            _ => {}
        }
        Ok(())
    }

    fn take_off(&mut self) -> Result<(), Refusal> {
        if self.failsafes.battery_level() == BatteryLevel::Critical {
            return Err(Refusal::TakeOffBatteryCritical {
                land_pct: self.cfg.failsafe.battery_land_pct,
            });
        }
        match self.status.mode() {
            Mode::Armed => {
                self.link.takeoff().map_err(Refusal::TakeOffFailed)?;
                self.status.taking_off(self.link.now());
                self.event(EventKind::Takeoff, "taking off");
                Ok(())
            }
            Mode::Disarmed => Err(Refusal::ArmFirst),
            Mode::Landing => Err(Refusal::TakeOffWhileLanding),
            Mode::Emergency => Err(Refusal::TakeOffAfterCut),
            _ => Err(Refusal::AlreadyInTheAir),
        }
    }

    pub(super) fn land(&mut self) -> Result<(), Refusal> {
        if self.status.can_land() {
            self.leave_auto("landing");
            self.link.land().map_err(Refusal::LandFailed)?;
            self.status.set_mode(Mode::Landing);
            self.finder.stand_down(Phase::Idle);
            self.event(EventKind::Landing, "landing");
            Ok(())
        } else if self.status.mode() == Mode::Landing {
            Err(Refusal::AlreadyLanding)
        } else {
            Err(Refusal::NothingToLand)
        }
    }

    fn start_auto(&mut self) -> Result<(), Refusal> {
        if self.failsafes.link_lost() {
            return Err(Refusal::AutoLinkLost);
        }
        if self.status.control_lost() {
            return Err(Refusal::AutoControlLost);
        }
        if self.failsafes.battery_level() == BatteryLevel::Critical {
            return Err(Refusal::AutoBatteryCritical);
        }
        match self.status.mode() {
            Mode::Manual => {
                self.status.start_auto(self.link.now());
                self.manual = None;
                self.start_search();
            }
            Mode::Auto => {}
            Mode::TakingOff if self.status.unqueue_auto() => {
                self.event(EventKind::Manual, "queued auto view finding cancelled");
            }
            Mode::TakingOff => {
                self.status.queue_auto();
                self.event(
                    EventKind::Takeoff,
                    "auto view finding queued: it starts at the first steady hover",
                );
            }
            Mode::Landing => return Err(Refusal::AutoWhileLanding),
            _ => return Err(Refusal::AutoOnTheGround),
        }
        Ok(())
    }

    fn manual_stick(&mut self, stick: Stick) -> Result<(), Refusal> {
        match self.status.mode() {
            Mode::Auto | Mode::Manual => {}
            Mode::TakingOff => return Err(Refusal::SticksTakingOff),
            _ => return Err(Refusal::SticksOnTheGround),
        }
        // Already flying by hand (or from a hover): the stick goes out now, not at the
        // next tick.
        let at_once = self.status.mode() == Mode::Manual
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
        Ok(())
    }

    fn set_style(&mut self, style: Style) {
        self.vision.set_circles(style.circles);
        self.setting_changed(format!("style {} (was {})", style.name, self.style.name));
        self.style = style;
        if self.status.mode() == Mode::Auto {
            self.start_search();
        }
    }

    fn set_strategy(&mut self, kind: StrategyKind) {
        self.setting_changed(format!(
            "strategy {} (was {})",
            kind.name(),
            self.finder.kind().name()
        ));
        self.finder.set_strategy(kind);
        if self.status.mode() == Mode::Auto {
            self.start_search();
        }
    }

    fn cut_motors(&mut self) -> Result<(), Refusal> {
        if self.status.mode() == Mode::Disarmed {
            return Err(Refusal::NothingToCut);
        }
        let _ = self.link.emergency();
        self.vehicle.fall_from_m = self.telemetry.map_or(0.0, |t| t.altitude);
        self.status.set_mode(Mode::Emergency);
        self.finder.stand_down(Phase::Idle);
        self.manual = None;
        self.event(EventKind::Emergency, "motors cut by the operator");
        Ok(())
    }

    /// Logs a setting the operator changed; in auto the search starts again.
    fn setting_changed(&mut self, what: String) {
        let again = if self.status.mode() == Mode::Auto {
            ", searching again"
        } else {
            ""
        };
        self.event(EventKind::Setting, format!("{what}{again}"));
    }
}
