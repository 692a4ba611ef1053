//! The operator is a link too. The terminal UI beats a heartbeat; the live driver
//! watches it, and a silence longer than `failsafe.operator_heartbeat_s` means the
//! operator is lost, whatever the UI thread is doing (blocked on a dead terminal,
//! stuck, gone). The watch says only when the beat lapses and when it comes back; the
//! driver decides what that does to the flight.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The UI's side: cheap to clone, beaten from the UI loop.
#[derive(Debug, Clone)]
pub struct Heartbeat {
    origin: Instant,
    /// Milliseconds after `origin` of the last beat; 0 before the first.
    last_ms: Arc<AtomicU64>,
}

impl Default for Heartbeat {
    fn default() -> Self {
        Heartbeat {
            origin: Instant::now(),
            last_ms: Arc::new(AtomicU64::new(0)),
        }
    }
}

impl Heartbeat {
    /// A heartbeat that has not beaten yet (the watch waits for the first beat).
    pub fn new() -> Heartbeat {
        Heartbeat::default()
    }

    /// One beat: the operator's screen is alive now.
    pub fn beat(&self) {
        let ms = self.origin.elapsed().as_millis().max(1) as u64;
        self.last_ms.store(ms, Ordering::Relaxed);
    }

    /// How long since the last beat; `None` before the first one.
    pub fn silence(&self) -> Option<Duration> {
        match self.last_ms.load(Ordering::Relaxed) {
            0 => None,
            ms => Some(
                self.origin
                    .elapsed()
                    .saturating_sub(Duration::from_millis(ms)),
            ),
        }
    }
}

/// What the watch saw change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum OperatorChange {
    /// No beat for longer than the timeout (the silence so far, s).
    Lapsed(f64),
    /// Beats again after a lapse.
    Resumed,
}

/// The driver's side: reports a lapse once, and a resumption once.
#[derive(Debug)]
pub(crate) struct OperatorWatch {
    heart: Heartbeat,
    timeout: Duration,
    lapsed: bool,
}

impl OperatorWatch {
    /// Watches `heart`, lapsing after `timeout_s` seconds without a beat.
    pub fn new(heart: Heartbeat, timeout_s: f64) -> OperatorWatch {
        OperatorWatch {
            heart,
            timeout: Duration::from_secs_f64(timeout_s.max(0.05)),
            lapsed: false,
        }
    }

    /// Looks at the heartbeat now.
    pub fn check(&mut self) -> Option<OperatorChange> {
        let silence = self.heart.silence()?;
        match (self.lapsed, silence > self.timeout) {
            (false, true) => {
                self.lapsed = true;
                Some(OperatorChange::Lapsed(silence.as_secs_f64()))
            }
            (true, false) => {
                self.lapsed = false;
                Some(OperatorChange::Resumed)
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_lapse_before_the_first_beat_then_one_lapse_and_one_resumption() {
        let heart = Heartbeat::new();
        let mut watch = OperatorWatch::new(heart.clone(), 0.05);
        std::thread::sleep(Duration::from_millis(80));
        assert_eq!(watch.check(), None, "a heart that never beat cannot lapse");
        heart.beat();
        assert_eq!(watch.check(), None);
        std::thread::sleep(Duration::from_millis(80));
        assert!(matches!(watch.check(), Some(OperatorChange::Lapsed(s)) if s >= 0.05));
        assert_eq!(watch.check(), None, "a lapse is reported once");
        heart.beat();
        assert_eq!(watch.check(), Some(OperatorChange::Resumed));
        assert_eq!(watch.check(), None);
    }
}
