//! Which telemetry messages go out, how often, and SET_MESSAGE_INTERVAL's changes to
//! that. The default rates are those of PX4's "normal" stream set on a ground-station
//! link, rounded; ArduPilot's SRx_ rates are set by the GCS the same way.

/// Message ids the emulator streams.
pub mod id {
    pub const HEARTBEAT: u32 = 0;
    pub const SYS_STATUS: u32 = 1;
    pub const GPS_RAW_INT: u32 = 24;
    pub const ATTITUDE: u32 = 30;
    pub const LOCAL_POSITION_NED: u32 = 32;
    pub const GLOBAL_POSITION_INT: u32 = 33;
    pub const VFR_HUD: u32 = 74;
    pub const AUTOPILOT_VERSION: u32 = 148;
    pub const BATTERY_STATUS: u32 = 147;
    pub const HOME_POSITION: u32 = 242;
    pub const EXTENDED_SYS_STATE: u32 = 245;
}

/// The default streams: (message id, interval in seconds).
const DEFAULTS: [(u32, f64); 10] = [
    (id::HEARTBEAT, 1.0),
    (id::SYS_STATUS, 1.0),
    (id::BATTERY_STATUS, 1.0),
    (id::ATTITUDE, 0.1),
    (id::LOCAL_POSITION_NED, 0.1),
    (id::GLOBAL_POSITION_INT, 0.1),
    (id::GPS_RAW_INT, 0.2),
    (id::VFR_HUD, 0.25),
    (id::EXTENDED_SYS_STATE, 0.5),
    (id::HOME_POSITION, 2.0),
];

/// The fastest a stream may be set to, s (the simulator's frame period).
pub(crate) const FASTEST_S: f64 = 1.0 / 30.0;

/// What SET_MESSAGE_INTERVAL did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum IntervalResult {
    /// Set.
    Accepted,
    /// Not a message this vehicle can stream.
    Unsupported,
}

#[derive(Debug, Clone)]
struct Stream {
    id: u32,
    interval: Option<f64>,
    last: Option<f64>,
}

/// The stream table.
#[derive(Debug, Clone)]
pub(crate) struct Streams {
    list: Vec<Stream>,
}

impl Default for Streams {
    fn default() -> Self {
        Streams {
            list: DEFAULTS
                .iter()
                .map(|&(id, s)| Stream {
                    id,
                    interval: Some(s),
                    last: None,
                })
                .collect(),
        }
    }
}

fn default_of(id: u32) -> Option<f64> {
    DEFAULTS.iter().find(|d| d.0 == id).map(|d| d.1)
}

impl Streams {
    /// SET_MESSAGE_INTERVAL: `us` microseconds, -1 to stop, 0 for the default.
    pub fn set_interval(&mut self, id: u32, us: f32) -> IntervalResult {
        let Some(s) = self.list.iter_mut().find(|s| s.id == id) else {
            return IntervalResult::Unsupported;
        };
        s.interval = if !us.is_finite() || us < -0.5 {
            None
        } else if us < 0.5 {
            default_of(id)
        } else {
            Some((us as f64 / 1e6).max(FASTEST_S))
        };
        IntervalResult::Accepted
    }

    /// The interval of a stream, s; `None` when it is off or unknown.
    #[cfg(test)]
    pub fn interval(&self, id: u32) -> Option<f64> {
        self.list.iter().find(|s| s.id == id)?.interval
    }

    /// The ids due at `now`, each marked sent.
    pub fn due(&mut self, now: f64) -> Vec<u32> {
        let mut out = Vec::new();
        for s in &mut self.list {
            let Some(every) = s.interval else { continue };
            if s.last.is_none_or(|l| now - l >= every - 1e-6) {
                // Keep the phase: a late tick does not push every later one back.
                s.last = Some(match s.last {
                    Some(l) if now - l < 2.0 * every => l + every,
                    _ => now,
                });
                out.push(s.id);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heartbeat_at_one_hertz_attitude_at_ten() {
        let mut s = Streams::default();
        let mut hb = 0;
        let mut att = 0;
        for i in 0..1000 {
            let due = s.due(i as f64 * 0.01);
            hb += due.iter().filter(|d| **d == id::HEARTBEAT).count();
            att += due.iter().filter(|d| **d == id::ATTITUDE).count();
        }
        assert_eq!(hb, 10);
        assert!((99..=101).contains(&att), "{att}");
    }

    #[test]
    fn set_message_interval_changes_stops_and_restores() {
        let mut s = Streams::default();
        assert_eq!(
            s.set_interval(id::ATTITUDE, 50_000.0),
            IntervalResult::Accepted
        );
        assert_eq!(s.interval(id::ATTITUDE), Some(0.05));
        assert_eq!(s.set_interval(id::ATTITUDE, 1.0), IntervalResult::Accepted);
        assert_eq!(
            s.interval(id::ATTITUDE),
            Some(FASTEST_S),
            "capped at the frame rate"
        );
        assert_eq!(s.set_interval(id::ATTITUDE, -1.0), IntervalResult::Accepted);
        assert_eq!(s.interval(id::ATTITUDE), None);
        assert_eq!(s.set_interval(id::ATTITUDE, 0.0), IntervalResult::Accepted);
        assert_eq!(s.interval(id::ATTITUDE), Some(0.1));
        assert_eq!(s.set_interval(9999, 1e6), IntervalResult::Unsupported);
    }
}
