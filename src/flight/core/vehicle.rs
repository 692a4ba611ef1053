//! The vehicle's own word on where it is and what it is doing. Each telemetry sample is
//! checked against what a drone can physically report before it is believed (a sample
//! that is not is dropped, counted and told), a position that jumps further than the
//! drone could have flown is taken only once it holds, and the station's mode follows
//! the flight state the vehicle reports: what the station asked for at once (a landing
//! or a fall ending on the ground, a take-off in the air: the vehicle does these by
//! itself, so following early risks nothing), anything the vehicle did unasked (landed,
//! began landing, cut its motors, was found flying) only once it has been reported for
//! `UNASKED_S`, so that one stray or forged reading never changes the mode.

use super::*;
use crate::drone::plausible;

/// Seconds a flight state the station did not ask for must be reported before the mode
/// follows it.
pub(super) const UNASKED_S: f64 = 1.5;
/// Dropped samples are told at most this often, s.
const DROPS_TOLD_EVERY_S: f64 = 5.0;
/// A position that moved further than this speed allows is held back, m/s.
const JUMP_SPEED_M_S: f64 = plausible::MAX_SPEED_M_S;
/// Slack on top of the distance the speed allows, m.
const JUMP_SLACK_M: f64 = 0.5;
/// A jumped position is taken once it has held this long, s (an estimator reset or a
/// new satellite fix).
const JUMP_HOLDS_S: f64 = 1.0;

/// What the core has made of the vehicle's reports so far.
#[derive(Debug, Clone, Default)]
pub(super) struct VehicleWatch {
    /// A reported state the mode does not match yet, and since when it is reported.
    pending: Option<(FlightState, f64)>,
    /// Samples dropped as beyond belief, and when that was last told (and at what count).
    dropped: u64,
    told: Option<(f64, u64)>,
    /// The last position taken, and when.
    position: Option<([f64; 3], f64)>,
    /// A position far from the last one taken, held back since when.
    jumped: Option<([f64; 3], f64)>,
    /// The highest altitude since the motors were cut, m.
    pub(super) fall_from_m: f64,
    /// When the pose was last moved on by the reported velocity (the link's clock).
    reckoned_at: Option<f64>,
}

/// Whether the mode already agrees with the reported state.
fn agrees(mode: Mode, state: FlightState) -> bool {
    matches!(
        (mode, state),
        (Mode::TakingOff, FlightState::TakingOff)
            | (Mode::Manual | Mode::Auto, FlightState::Flying)
            | (Mode::Landing, FlightState::Landing)
            | (Mode::Emergency, FlightState::Emergency)
            | (Mode::Armed | Mode::Disarmed, FlightState::Landed)
            // A motor cut on the ground, or by someone else on a grounded vehicle.
            | (Mode::Armed | Mode::Disarmed, FlightState::Emergency)
    )
}

/// How long `state` must be reported before a core in `mode` follows it.
fn confirm_s(mode: Mode, state: FlightState) -> f64 {
    match (mode, state) {
        (Mode::TakingOff, FlightState::Flying) => 0.0,
        (Mode::Landing | Mode::Emergency, FlightState::Landed) => 0.0,
        _ => UNASKED_S,
    }
}

impl FlightCore {
    /// Takes the link's newest sample: checked, then believed, or dropped and counted.
    pub(super) fn take_telemetry(&mut self, t: Telemetry, dt: f64) {
        let actions = self.failsafes.link(&t.health);
        self.apply(actions);
        if let Some(why) = plausible::implausible(&t) {
            self.drop_sample(&why);
            // The link's health is still the link's; the values stay the last believed.
            self.telemetry = self.telemetry.map(|old| Telemetry {
                health: t.health,
                ..old
            });
            return;
        }
        if t.health.since_telemetry_s <= self.cfg.failsafe.link_lost_s {
            self.update_pose(&t, dt);
            self.status.home_if_unset(self.pose, &self.cfg);
            if self.status.mode() == Mode::Emergency {
                self.vehicle.fall_from_m = self.vehicle.fall_from_m.max(t.altitude);
            }
            self.follow_flight_state(t.state);
            let now = self.link.now();
            self.drain
                .reading(t.battery, now, self.status.mode().airborne());
            let actions = self.failsafes.battery(t.battery, now);
            self.apply(actions);
        }
        self.telemetry = Some(t);
    }

    fn drop_sample(&mut self, why: &str) {
        let v = &mut self.vehicle;
        v.dropped += 1;
        let now = self.link.now();
        let due = v
            .told
            .is_none_or(|(at, n)| v.dropped > n && now - at >= DROPS_TOLD_EVERY_S);
        if due {
            v.told = Some((now, v.dropped));
            let n = v.dropped;
            self.event(
                EventKind::Warning,
                format!("telemetry not believed, dropped ({n} so far): {why}"),
            );
        }
    }

    /// Samples dropped as beyond belief since the core started.
    pub fn telemetry_dropped(&self) -> u64 {
        self.vehicle.dropped
    }

    /// The position `p` reported at `now`, if it is believed: a step no faster than
    /// `JUMP_SPEED_M_S` from the last one taken, or a jump that has held.
    fn believed_position(&mut self, p: [f64; 3], now: f64) -> Option<[f64; 3]> {
        let far = |a: [f64; 3], b: [f64; 3], secs: f64| {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            d > JUMP_SPEED_M_S * secs.max(0.0) + JUMP_SLACK_M
        };
        let v = &mut self.vehicle;
        let take = match v.position {
            None => true,
            Some((last, at)) if !far(p, last, now - at) => true,
            Some((last, _)) => match v.jumped {
                // The jump holds where it went: taken.
                Some((there, since)) if !far(p, there, 0.0) => {
                    if now - since >= JUMP_HOLDS_S {
                        let d = ((p[0] - last[0]).powi(2) + (p[1] - last[1]).powi(2)).sqrt();
                        let detail = format!(
                            "the position jumped {d:.1} m and held there for {JUMP_HOLDS_S:.0} s: taken (a new satellite fix or an estimator reset)"
                        );
                        v.jumped = None;
                        v.position = Some((p, now));
                        self.event(EventKind::Warning, detail);
                        return Some(p);
                    }
                    false
                }
                _ => {
                    v.jumped = Some((p, now));
                    let detail = format!(
                        "position {:.1}, {:.1}, {:.1} m is further than the drone could have flown: held back",
                        p[0], p[1], p[2]
                    );
                    self.drop_sample(&detail);
                    false
                }
            },
        };
        if take {
            let v = &mut self.vehicle;
            v.jumped = None;
            v.position = Some((p, now));
            return Some(p);
        }
        None
    }

    /// Takes the pose from the reported position or, without one (a Tello, an
    /// AR.Drone), moves it on by the reported velocity over the time since the last
    /// sample was taken, on the link's clock (`dt` only for the first): a tick may
    /// bring no sample, and a late loop's ticks are longer than their nominal 1/30 s.
    /// A pose moved on by less falls behind the drone, and the fence lets the drone fly
    /// past the limit it believes is still ahead.
    pub(super) fn update_pose(&mut self, t: &Telemetry, dt: f64) {
        let now = self.link.now();
        let step = self.vehicle.reckoned_at.map_or(dt, |at| {
            (now - at).clamp(0.0, self.cfg.failsafe.link_lost_s)
        });
        self.vehicle.reckoned_at = Some(now);
        let position = t.position.and_then(|p| self.believed_position(p, now));
        match position {
            Some(p) => self.pose = Pose::new(p[0], p[1], p[2], t.yaw_deg),
            None => {
                self.pose.x += t.velocity[0] * step;
                self.pose.y += t.velocity[1] * step;
                self.pose.z = t.altitude;
                self.pose.yaw_deg = t.yaw_deg;
            }
        }
        // Path from speed, not from differences of noisy positions.
        let v = t.velocity;
        self.path_m += (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * step;
    }

    /// Follows the vehicle's reported flight state, once confirmed.
    fn follow_flight_state(&mut self, state: FlightState) {
        if agrees(self.status.mode(), state) {
            self.vehicle.pending = None;
            return;
        }
        let now = self.link.now();
        let since = match self.vehicle.pending {
            Some((s, since)) if s == state => since,
            _ => {
                self.vehicle.pending = Some((state, now));
                now
            }
        };
        if now - since < confirm_s(self.status.mode(), state) {
            return;
        }
        self.vehicle.pending = None;
        self.became(state);
    }

    /// The mode follows `state`, which the vehicle has reported long enough.
    fn became(&mut self, state: FlightState) {
        let was = self.status.mode();
        match (was, state) {
            (Mode::TakingOff, FlightState::Flying) => {
                self.status.set_mode(Mode::Manual);
                self.finder.stand_down(Phase::Manual);
                if self.status.unqueue_auto() {
                    self.handle(Intent::StartAuto);
                }
            }
            (Mode::TakingOff, FlightState::Landed) => {
                self.on_the_ground(Mode::Armed);
                self.event(
                    EventKind::Error,
                    "the take-off did not happen: the vehicle is still on the ground",
                );
            }
            (Mode::Landing, FlightState::Landed) => {
                self.on_the_ground(Mode::Armed);
                self.event(EventKind::Landed, "on the ground");
            }
            (Mode::Emergency, FlightState::Landed) => {
                self.on_the_ground(Mode::Disarmed);
                let from = self.vehicle.fall_from_m;
                self.event(
                    EventKind::Landed,
                    format!(
                        "down after the motor cut (it fell from {from:.1} m): check it before arming (A) again"
                    ),
                );
            }
            (_, FlightState::Landed) => {
                self.leave_auto("the vehicle is on the ground");
                self.on_the_ground(Mode::Armed);
                self.event(
                    EventKind::Landed,
                    "on the ground without the station asking: the vehicle landed by itself (its own failsafe or battery), or someone else landed it",
                );
            }
            (_, FlightState::Landing) => self.landing_by_itself(),
            (_, FlightState::Emergency) => self.cut_by_itself(),
            (_, FlightState::Flying | FlightState::TakingOff) => self.up_unasked(state),
        }
        tracing::info!(?was, ?state, mode = ?self.status.mode(), "the mode follows the vehicle");
    }

    /// The vehicle began landing without the station asking.
    fn landing_by_itself(&mut self) {
        self.leave_auto("the vehicle is landing");
        self.manual = None;
        self.status.set_mode(Mode::Landing);
        self.finder.stand_down(Phase::Idle);
        self.event(
            EventKind::Landing,
            "the vehicle is landing by itself (its own failsafe, or someone else)",
        );
    }

    /// The vehicle cut its motors without the station asking.
    fn cut_by_itself(&mut self) {
        self.leave_auto("the vehicle cut its motors");
        self.manual = None;
        self.status.set_mode(Mode::Emergency);
        self.vehicle.fall_from_m = self.telemetry.map_or(0.0, |t| t.altitude);
        self.finder.stand_down(Phase::Idle);
        self.event(
            EventKind::Emergency,
            "the vehicle reports its motors cut (its own failsafe, or someone else)",
        );
    }

    /// In the air (`state`) without a take-off from here: flown by someone else, or
    /// already up when the station started. The station hovers it.
    fn up_unasked(&mut self, state: FlightState) {
        self.status.in_the_air_since(self.link.now());
        self.manual = None;
        self.status.set_mode(if state == FlightState::Flying {
            Mode::Manual
        } else {
            Mode::TakingOff
        });
        self.finder.stand_down(Phase::Manual);
        self.hover_now();
        let h = self.telemetry.map_or(0.0, |t| t.altitude);
        self.event(
            EventKind::Manual,
            format!(
                "the vehicle is in the air at {h:.1} m without a take-off from this station: manual, hovering"
            ),
        );
    }

    /// On the ground in `mode`, the search stood down.
    fn on_the_ground(&mut self, mode: Mode) {
        self.manual = None;
        self.status.set_mode(mode);
        self.finder.stand_down(Phase::Idle);
    }

    /// The link says the drone restarted: on the ground, motors off, whatever the
    /// station thought; it can be armed and take off again.
    pub(super) fn restarted(&mut self, why: &str) {
        self.leave_auto("the drone restarted");
        let was_up = self.status.mode().airborne() || self.status.mode() == Mode::Emergency;
        self.on_the_ground(Mode::Disarmed);
        self.vehicle.pending = None;
        self.vehicle.position = None;
        self.status.unqueue_auto();
        self.event(EventKind::Error, format!("the drone restarted: {why}"));
        if was_up {
            self.event(
                EventKind::Landed,
                "on the ground after the restart: arm (A) and take off (T) again",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_the_station_asked_for_is_followed_sooner_than_what_it_did_not() {
        assert_eq!(confirm_s(Mode::TakingOff, FlightState::Flying), 0.0);
        assert_eq!(confirm_s(Mode::Landing, FlightState::Landed), 0.0);
        assert_eq!(confirm_s(Mode::Emergency, FlightState::Landed), 0.0);
        for (mode, state) in [
            (Mode::Manual, FlightState::Landed),
            (Mode::Auto, FlightState::Landing),
            (Mode::Manual, FlightState::Emergency),
            (Mode::Armed, FlightState::Flying),
            (Mode::TakingOff, FlightState::Landed),
        ] {
            assert!(!agrees(mode, state), "{mode:?} {state:?}");
            assert_eq!(confirm_s(mode, state), UNASKED_S, "{mode:?} {state:?}");
        }
        assert!(agrees(Mode::Auto, FlightState::Flying));
        assert!(agrees(Mode::Disarmed, FlightState::Landed));
    }
}
