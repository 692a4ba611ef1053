//! The flight time left: the battery's rate of drain over the last minute in the air,
//! fitted by least squares, and how long until it reaches the landing threshold at that
//! rate.

use std::collections::VecDeque;

/// Seconds of readings the rate is fitted over.
pub(crate) const DRAIN_WINDOW_S: f64 = 60.0;
/// Seconds of readings needed before an estimate is given.
pub(crate) const DRAIN_MIN_SPAN_S: f64 = 10.0;
/// A rate of drain below this, percent a second, gives no estimate (a battery that is
/// not draining, or noise).
const MIN_RATE_PCT_S: f64 = 1e-4;

/// Battery readings while airborne, and the rate they drain at.
#[derive(Debug, Clone, Default)]
pub struct BatteryDrain {
    /// (flight seconds, percent), oldest first, within `DRAIN_WINDOW_S`.
    readings: VecDeque<(f64, f64)>,
}

impl BatteryDrain {
    /// One reading at `now`; `airborne` false forgets the readings (the drain on the
    /// ground is not the drain in the air, and a swapped battery starts again).
    pub fn reading(&mut self, pct: f64, now: f64, airborne: bool) {
        if !airborne || !pct.is_finite() {
            self.readings.clear();
            return;
        }
        if self.readings.back().is_some_and(|&(t, _)| now <= t) {
            return;
        }
        self.readings.push_back((now, pct));
        while self
            .readings
            .front()
            .is_some_and(|&(t, _)| now - t > DRAIN_WINDOW_S)
        {
            self.readings.pop_front();
        }
    }

    /// Percent a second the battery is losing (positive while it drains), once the
    /// readings span `DRAIN_MIN_SPAN_S`.
    pub fn rate_pct_s(&self) -> Option<f64> {
        let (first, last) = (self.readings.front()?, self.readings.back()?);
        if last.0 - first.0 < DRAIN_MIN_SPAN_S {
            return None;
        }
        let n = self.readings.len() as f64;
        let mean_t = self.readings.iter().map(|r| r.0).sum::<f64>() / n;
        let mean_p = self.readings.iter().map(|r| r.1).sum::<f64>() / n;
        let (mut num, mut den) = (0.0, 0.0);
        for &(t, p) in &self.readings {
            num += (t - mean_t) * (p - mean_p);
            den += (t - mean_t) * (t - mean_t);
        }
        (den > 0.0).then(|| -num / den)
    }

    /// Seconds until the battery reaches `land_pct` at the present rate of drain; none
    /// while too few readings are in or the battery is not draining.
    pub fn seconds_left(&self, land_pct: f64) -> Option<f64> {
        let rate = self.rate_pct_s().filter(|&r| r > MIN_RATE_PCT_S)?;
        let now = self.readings.back()?.1;
        Some(((now - land_pct) / rate).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_steady_drain_gives_the_time_to_the_landing_threshold() {
        let mut d = BatteryDrain::default();
        // 0.1 % a second from 80 %, read at 10 Hz for 30 s, with a little noise.
        for i in 0..=300 {
            let t = i as f64 * 0.1;
            let noise = if i % 2 == 0 { 0.05 } else { -0.05 };
            d.reading(80.0 - 0.1 * t + noise, t, true);
        }
        let rate = d.rate_pct_s().unwrap();
        assert!((rate - 0.1).abs() < 0.002, "{rate}");
        // 77 % now, 62 points above 15 %, at 0.1 % a second: 620 s.
        let left = d.seconds_left(15.0).unwrap();
        assert!((left - 620.0).abs() < 15.0, "{left}");
    }

    #[test]
    fn no_estimate_before_ten_seconds_on_the_ground_or_without_a_drain() {
        let mut d = BatteryDrain::default();
        for i in 0..50 {
            d.reading(90.0 - 0.01 * i as f64, i as f64 * 0.1, true);
        }
        assert_eq!(d.seconds_left(15.0), None, "5 s of readings is too few");
        for i in 0..200 {
            d.reading(90.0, 5.0 + i as f64 * 0.1, true);
        }
        assert_eq!(d.seconds_left(15.0), None, "a battery that holds");
        d.reading(70.0, 40.0, false);
        assert!(d.readings.is_empty(), "landing forgets the readings");
    }

    #[test]
    fn only_the_last_minute_counts() {
        let mut d = BatteryDrain::default();
        // A fast drain for a minute, then a slow one for a minute.
        for i in 0..=600 {
            d.reading(100.0 - 0.05 * i as f64, i as f64 * 0.1, true);
        }
        for i in 1..=600 {
            d.reading(70.0 - 0.001 * i as f64, 60.0 + i as f64 * 0.1, true);
        }
        let rate = d.rate_pct_s().unwrap();
        assert!((rate - 0.01).abs() < 0.001, "{rate}");
    }
}
