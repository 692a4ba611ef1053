//! Pointing the vehicle's gimbal (MAVLink gimbal protocol v2), as the station does it:
//! primary control is taken with MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE for the station's
//! own system and component, once a second until GIMBAL_MANAGER_STATUS names the station
//! (a few times at most); then GIMBAL_MANAGER_SET_PITCHYAW streams the pitch at 10 Hz.
//! The stream lives only as long as the flight core keeps asking (`HOLD`): a core that
//! stops pointing the gimbal (it stopped answering) stops the commands. A gimbal that
//! another station holds is never fought over.

use crate::drone::GimbalReport;
use crate::proto::mavlink::common::*;
use std::time::{Duration, Instant};

/// How long one ask of the flight core keeps the stream going.
pub const HOLD: Duration = Duration::from_millis(500);
/// How often the pitch is sent while it is held.
pub const SEND_EVERY: Duration = Duration::from_millis(100);
/// How often control is asked for until the manager's status names the station.
pub const CONFIGURE_EVERY: Duration = Duration::from_secs(1);
/// Times control is asked for before the station takes it that it will not get it.
pub const CONFIGURE_TRIES: u8 = 5;

/// The station's side of the gimbal's control.
#[derive(Debug, Default)]
pub struct GimbalControl {
    /// The pitch asked for, degrees (positive up), and when the core last asked.
    wanted: Option<(f64, Instant)>,
    configure_sent: Option<Instant>,
    tries: u8,
    last_sent: Option<Instant>,
    /// Whether the stream was going on the last call (for the log).
    streaming: bool,
}

/// Why a pitch was not taken.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PointError {
    /// No gimbal manager has answered.
    #[error("no gimbal manager has answered: the vehicle has no gimbal the station can point")]
    NoGimbal,
    /// The pitch is not a number.
    #[error("gimbal pitch {0} is not a number")]
    NotANumber(f64),
}

/// What the control says of itself, for the log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Said {
    /// The stream of the pitch started, at this pitch.
    Started(f64),
    /// The stream stopped: the core no longer points the gimbal.
    Stopped,
}

impl GimbalControl {
    /// The core asks for `pitch_deg` at `now`; it is clamped to the gimbal's reported
    /// range, and refused without a gimbal manager that answered.
    pub fn point(
        &mut self,
        pitch_deg: f64,
        gimbal: Option<GimbalReport>,
        now: Instant,
    ) -> Result<f64, PointError> {
        let g = gimbal.ok_or(PointError::NoGimbal)?;
        let pitch = g
            .clamp(pitch_deg)
            .ok_or(PointError::NotANumber(pitch_deg))?;
        self.wanted = Some((pitch, now));
        Ok(pitch)
    }

    /// What to send to the vehicle's `target` (system, component) at `now`, with the
    /// gimbal as reported; and a line for the log when the stream starts or stops.
    pub fn due(
        &mut self,
        target: (u8, u8),
        station: (u8, u8),
        gimbal: Option<GimbalReport>,
        now: Instant,
    ) -> (Option<MavMessage>, Option<Said>) {
        let held = self
            .wanted
            .filter(|(_, at)| now.duration_since(*at) <= HOLD)
            .map(|(p, _)| p);
        let (msg, on) = match (held, gimbal) {
            (Some(pitch), Some(g)) if g.ours => (self.pitch_due(target, pitch, now), true),
            // Nobody holds it: ask for it (someone else holding it: leave it be).
            (Some(_), Some(g)) if !g.controlled => {
                (self.configure_due(target, station, now), false)
            }
            _ => (None, false),
        };
        let said = match (self.streaming, on) {
            (false, true) => held.map(Said::Started),
            (true, false) => Some(Said::Stopped),
            _ => None,
        };
        self.streaming = on;
        (msg, said)
    }

    fn pitch_due(&mut self, target: (u8, u8), pitch: f64, now: Instant) -> Option<MavMessage> {
        if self
            .last_sent
            .is_some_and(|t| now.duration_since(t) < SEND_EVERY)
        {
            return None;
        }
        self.last_sent = Some(now);
        Some(MavMessage::GIMBAL_MANAGER_SET_PITCHYAW(
            GIMBAL_MANAGER_SET_PITCHYAW_DATA {
                // Pitch held against the horizon, yaw left as it is.
                flags: GimbalManagerFlags::GIMBAL_MANAGER_FLAGS_PITCH_LOCK,
                pitch: (pitch as f32).to_radians(),
                yaw: f32::NAN,
                pitch_rate: f32::NAN,
                yaw_rate: f32::NAN,
                target_system: target.0,
                target_component: target.1,
                gimbal_device_id: 0,
            },
        ))
    }

    fn configure_due(
        &mut self,
        target: (u8, u8),
        station: (u8, u8),
        now: Instant,
    ) -> Option<MavMessage> {
        let due = self.tries < CONFIGURE_TRIES
            && self
                .configure_sent
                .is_none_or(|t| now.duration_since(t) >= CONFIGURE_EVERY);
        if !due {
            return None;
        }
        self.tries += 1;
        self.configure_sent = Some(now);
        Some(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE,
            // Primary control for the station itself; secondary left as it is; all the
            // manager's gimbals.
            param1: station.0 as f32,
            param2: station.1 as f32,
            param3: -1.0,
            param4: -1.0,
            param7: 0.0,
            target_system: target.0,
            target_component: target.1,
            ..Default::default()
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VEHICLE: (u8, u8) = (1, 1);
    const STATION: (u8, u8) = (255, 190);

    fn gimbal(ours: bool, controlled: bool) -> Option<GimbalReport> {
        Some(GimbalReport {
            pitch_deg: Some(-8.0),
            yaw_deg: Some(0.0),
            pitch_min_deg: -90.0,
            pitch_max_deg: 30.0,
            ours,
            controlled,
            attitude_age_s: Some(0.05),
        })
    }

    #[test]
    fn control_is_taken_for_the_station_then_the_clamped_pitch_streams_at_10_hz() {
        let mut c = GimbalControl::default();
        let t0 = Instant::now();
        assert_eq!(c.point(-200.0, gimbal(false, false), t0), Ok(-90.0));
        let (m, _) = c.due(VEHICLE, STATION, gimbal(false, false), t0);
        match m {
            Some(MavMessage::COMMAND_LONG(cmd)) => {
                assert_eq!(cmd.command, MavCmd::MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE);
                assert_eq!((cmd.param1, cmd.param2), (255.0, 190.0));
                assert_eq!((cmd.target_system, cmd.target_component), VEHICLE);
            }
            other => panic!("{other:?}"),
        }
        // Not again within the second.
        let soon = t0 + Duration::from_millis(200);
        assert!(c
            .due(VEHICLE, STATION, gimbal(false, false), soon)
            .0
            .is_none());
        // Ours now: the pitch streams, and the log hears of it once.
        assert_eq!(c.point(-200.0, gimbal(true, true), soon), Ok(-90.0));
        let (m, said) = c.due(VEHICLE, STATION, gimbal(true, true), soon);
        assert_eq!(said, Some(Said::Started(-90.0)));
        match m {
            Some(MavMessage::GIMBAL_MANAGER_SET_PITCHYAW(p)) => {
                assert!((p.pitch - (-90f32).to_radians()).abs() < 1e-6);
                assert!(p.yaw.is_nan());
            }
            other => panic!("{other:?}"),
        }
        let next = soon + Duration::from_millis(50);
        assert!(c
            .due(VEHICLE, STATION, gimbal(true, true), next)
            .0
            .is_none());
        let later = soon + Duration::from_millis(120);
        assert!(c
            .due(VEHICLE, STATION, gimbal(true, true), later)
            .0
            .is_some());
    }

    #[test]
    fn the_stream_stops_when_the_core_stops_asking_and_a_gimbal_held_by_another_is_left_alone() {
        let mut c = GimbalControl::default();
        let t0 = Instant::now();
        c.point(-20.0, gimbal(true, true), t0).unwrap();
        assert!(c.due(VEHICLE, STATION, gimbal(true, true), t0).0.is_some());
        let late = t0 + HOLD + Duration::from_millis(100);
        let (m, said) = c.due(VEHICLE, STATION, gimbal(true, true), late);
        assert_eq!((m, said), (None, Some(Said::Stopped)));
        // Held by another: no configure, no pitch, however long it is asked.
        let mut c = GimbalControl::default();
        for i in 0..30 {
            let t = t0 + Duration::from_millis(100 * i);
            c.point(-20.0, gimbal(false, true), t).unwrap();
            assert_eq!(
                c.due(VEHICLE, STATION, gimbal(false, true), t),
                (None, None)
            );
        }
        // Control asked for five times at most.
        let mut c = GimbalControl::default();
        let asked = (0..20)
            .filter(|i| {
                let t = t0 + Duration::from_secs(*i);
                c.point(-20.0, gimbal(false, false), t).unwrap();
                c.due(VEHICLE, STATION, gimbal(false, false), t).0.is_some()
            })
            .count();
        assert_eq!(asked, CONFIGURE_TRIES as usize);
        // No gimbal: refused, with why.
        let e = GimbalControl::default().point(0.0, None, t0).unwrap_err();
        assert_eq!(e, PointError::NoGimbal);
        assert!(e.to_string().contains("no gimbal"), "{e}");
    }
}
