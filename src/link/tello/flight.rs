//! The Tello's flight state, from what it reports. Its state string has no flight state,
//! so the link reads one from the height, the vertical speed and the motor clock (the
//! state's `time`: seconds the motors have run since power-on, which stands still on
//! the ground and starts again from 0 after a restart), together with what the station
//! last asked for. The drone landing by itself (its own 15 s watchdog, a low battery,
//! someone else's `land`), falling after a motor cut, restarting, or being found in the
//! air are all read here, and each is told once.

use crate::drone::FlightState;
use crate::proto::tello::state::TelloState;

/// At or below this height above take-off, cm, the drone may be on the ground.
const GROUND_CM: f64 = 10.0;
/// Above this height, cm, with the motors running, it is in the air.
const AIR_CM: f64 = 30.0;
/// At most this vertical speed, cm/s, on the ground.
const STILL_CM_S: f64 = 10.0;
/// The motor clock has 1 s steps: motors count as stopped once it has stood still this
/// long, s.
const MOTORS_STOPPED_AFTER_S: f64 = 1.6;
/// After a motor cut, this long still on the ground, s, counts as down.
const DOWN_AFTER_CUT_S: f64 = 0.3;

/// What the drone did that the station did not ask for.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// The motor clock went back: the drone was switched off and on (or reset).
    Restarted {
        /// The motor clock before, s.
        was_s: f64,
        /// And now.
        now_s: f64,
    },
    /// It came down and stopped its motors while the station had it flying.
    LandedByItself,
    /// It is down after the motors were cut.
    DownAfterCut {
        /// The highest it was since the cut, m.
        from_m: f64,
    },
    /// It is in the air with its motors running while the station had it on the ground.
    FoundFlying {
        /// Its height, m.
        at_m: f64,
    },
}

/// The flight state of one Tello, from the station's requests and the drone's readings.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightWatch {
    state: FlightState,
    /// The motor clock's last value and when (link seconds) it last moved.
    motor: Option<(f64, f64)>,
    /// Since when the drone has been still on the ground (link seconds).
    still_since: Option<f64>,
    /// The highest it has been since the motors were cut, cm.
    cut_peak_cm: f64,
    /// The height of the newest reading, cm.
    last_h_cm: f64,
}

impl Default for FlightWatch {
    fn default() -> Self {
        FlightWatch {
            state: FlightState::Landed,
            motor: None,
            still_since: None,
            cut_peak_cm: 0.0,
            last_h_cm: 0.0,
        }
    }
}

impl FlightWatch {
    /// The flight state now.
    pub fn state(&self) -> FlightState {
        self.state
    }

    /// The station asked for `state` (taking off, landing, a motor cut), or a command's
    /// reply confirmed it (flying after `takeoff`, landed after `land`).
    pub fn set(&mut self, state: FlightState) {
        if state == FlightState::Emergency && self.state != FlightState::Emergency {
            self.cut_peak_cm = self.last_h_cm;
        }
        self.state = state;
    }

    /// A `takeoff` that got no `ok`: flying if the readings say so, else on the ground.
    pub fn takeoff_unanswered(&mut self, now: f64, last: Option<&TelloState>) {
        let up = last.is_some_and(|st| st.h > AIR_CM) && self.motors_running(now);
        self.state = if up {
            FlightState::Flying
        } else {
            FlightState::Landed
        };
    }

    fn motors_running(&self, now: f64) -> bool {
        self.motor
            .is_some_and(|(_, moved)| now - moved < MOTORS_STOPPED_AFTER_S)
    }

    /// Takes one reading at link time `now`; what the drone did by itself, if anything.
    pub fn read(&mut self, st: &TelloState, now: f64) -> Option<Change> {
        self.last_h_cm = st.h;
        let restarted = match self.motor {
            Some((was, _)) if st.motor_s + 0.5 < was => Some(Change::Restarted {
                was_s: was,
                now_s: st.motor_s,
            }),
            _ => None,
        };
        self.motor = match self.motor {
            Some((was, moved)) if restarted.is_none() && st.motor_s <= was => Some((was, moved)),
            // The first reading: the clock has not been seen to move.
            None => Some((st.motor_s, f64::NEG_INFINITY)),
            _ => Some((st.motor_s, now)),
        };
        if restarted.is_some() {
            self.state = FlightState::Landed;
            self.still_since = None;
            return restarted;
        }
        let still = st.h <= GROUND_CM && st.vgz.abs() <= STILL_CM_S;
        if !still {
            self.still_since = None;
        } else if self.still_since.is_none() {
            self.still_since = Some(now);
        }
        let running = self.motors_running(now);
        match self.state {
            FlightState::Flying | FlightState::Landing if still && !running => {
                let by_itself = self.state == FlightState::Flying;
                self.state = FlightState::Landed;
                by_itself.then_some(Change::LandedByItself)
            }
            FlightState::Emergency => {
                self.cut_peak_cm = self.cut_peak_cm.max(st.h);
                let down = self
                    .still_since
                    .is_some_and(|t| now - t >= DOWN_AFTER_CUT_S);
                if down {
                    self.state = FlightState::Landed;
                    return Some(Change::DownAfterCut {
                        from_m: self.cut_peak_cm / 100.0,
                    });
                }
                None
            }
            FlightState::Landed if running && st.h > AIR_CM => {
                self.state = FlightState::Flying;
                Some(Change::FoundFlying { at_m: st.h / 100.0 })
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(h: f64, vgz: f64, motor_s: f64) -> TelloState {
        TelloState {
            pitch: 0.0,
            roll: 0.0,
            yaw: 0.0,
            vgx: 0.0,
            vgy: 0.0,
            vgz,
            h,
            bat: 90.0,
            tof: h + 10.0,
            motor_s,
        }
    }

    /// Readings at 10 Hz from `t0` for `secs`, the motor clock running or not.
    fn feed(
        w: &mut FlightWatch,
        t0: f64,
        secs: f64,
        h: f64,
        motor_from: Option<f64>,
    ) -> Vec<Change> {
        let mut out = Vec::new();
        let mut t = t0;
        while t < t0 + secs {
            let motor = motor_from.map_or(w.motor.map_or(0.0, |m| m.0), |m| m + (t - t0).floor());
            out.extend(w.read(&at(h, 0.0, motor), t));
            t += 0.1;
        }
        out
    }

    #[test]
    fn a_flight_asked_for_stays_flying_and_a_landing_by_itself_is_told() {
        let mut w = FlightWatch::default();
        assert!(feed(&mut w, 0.0, 1.0, 0.0, None).is_empty());
        w.set(FlightState::TakingOff);
        assert!(feed(&mut w, 1.0, 3.0, 80.0, Some(0.0)).is_empty());
        w.set(FlightState::Flying);
        assert!(feed(&mut w, 4.0, 5.0, 120.0, Some(3.0)).is_empty());
        assert_eq!(w.state(), FlightState::Flying);
        // Someone else's `land`: it comes down and its motors stop.
        let changes = feed(&mut w, 9.0, 3.0, 0.0, None);
        assert_eq!(changes, vec![Change::LandedByItself]);
        assert_eq!(w.state(), FlightState::Landed);
    }

    #[test]
    fn a_motor_cut_is_down_only_once_on_the_ground() {
        let mut w = FlightWatch::default();
        w.set(FlightState::Flying);
        feed(&mut w, 0.0, 2.0, 137.0, Some(10.0));
        w.set(FlightState::Emergency);
        assert!(feed(&mut w, 2.0, 0.5, 90.0, None).is_empty(), "falling");
        assert_eq!(w.state(), FlightState::Emergency);
        let changes = feed(&mut w, 2.5, 1.0, 0.0, None);
        assert_eq!(changes.len(), 1);
        assert!(
            matches!(changes[0], Change::DownAfterCut { from_m } if (from_m - 1.37).abs() < 1e-9),
            "{changes:?}"
        );
        assert_eq!(w.state(), FlightState::Landed);
    }

    #[test]
    fn a_restart_is_read_from_the_motor_clock_going_back() {
        let mut w = FlightWatch::default();
        w.set(FlightState::Flying);
        feed(&mut w, 0.0, 3.0, 120.0, Some(40.0));
        let change = w.read(&at(0.0, 0.0, 0.0), 10.0);
        assert_eq!(
            change,
            Some(Change::Restarted {
                was_s: 42.0,
                now_s: 0.0
            })
        );
        assert_eq!(w.state(), FlightState::Landed);
    }

    #[test]
    fn a_drone_already_in_the_air_is_found_flying() {
        let mut w = FlightWatch::default();
        let changes = feed(&mut w, 0.0, 2.5, 150.0, Some(100.0));
        assert_eq!(changes, vec![Change::FoundFlying { at_m: 1.5 }]);
        assert_eq!(w.state(), FlightState::Flying);
    }

    #[test]
    fn a_take_off_without_its_ok_follows_the_readings() {
        let mut w = FlightWatch::default();
        w.set(FlightState::TakingOff);
        let last = at(0.0, 0.0, 0.0);
        w.takeoff_unanswered(1.0, Some(&last));
        assert_eq!(w.state(), FlightState::Landed);
        let mut w = FlightWatch::default();
        w.set(FlightState::TakingOff);
        feed(&mut w, 0.0, 3.0, 100.0, Some(0.0));
        w.takeoff_unanswered(3.0, Some(&at(100.0, 0.0, 2.0)));
        assert_eq!(w.state(), FlightState::Flying);
    }
}
