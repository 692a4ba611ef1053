//! The time between control ticks, on the link's clock.

/// The longest tick the core believes, s: a process stopped for longer (a laptop lid
/// shut) does not move the search's timers on by all of it at once.
const MAX_TICK_S: f64 = 0.5;

/// Within this of the nominal tick, the clock is taken to agree with it, s.
const AGREES_S: f64 = 1e-6;

/// When the last tick was.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TickClock {
    last: Option<f64>,
}

impl TickClock {
    /// The time since the last tick at `now`: the caller's `nominal` where the clock
    /// agrees with it (the simulator steps exactly that), what the clock says where it
    /// does not (a loop running late on a loaded machine), at most `MAX_TICK_S`.
    pub(super) fn elapsed(&mut self, now: f64, nominal: f64) -> f64 {
        let measured = self
            .last
            .map_or(nominal, |at| (now - at).clamp(0.0, MAX_TICK_S));
        self.last = Some(now);
        if (measured - nominal).abs() < AGREES_S {
            nominal
        } else {
            measured
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_tick_counts_the_time_that_passed_and_a_stopped_process_half_a_second() {
        let mut c = TickClock::default();
        let dt = 1.0 / 30.0;
        assert_eq!(c.elapsed(10.0, dt), dt, "the first tick: the nominal time");
        assert_eq!(c.elapsed(10.0 + dt + 1e-9, dt), dt, "on time");
        let at = 10.0 + dt + 1e-9;
        assert!((c.elapsed(at + 0.25, dt) - 0.25).abs() < 1e-9, "late");
        assert_eq!(c.elapsed(at + 0.25, dt), 0.0, "no time passed");
        assert_eq!(c.elapsed(at + 30.0, dt), MAX_TICK_S, "stopped");
    }
}
