//! Failure injection, for drilling the failsafes on the simulator and the emulators (as
//! PX4's `failure` command does in SITL): `NAME@SECONDS[+DURATION]`, seconds after
//! take-off. Each fault fires once.

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// The drone's telemetry and video stop reaching the ground station (commands still
    /// reach the drone). Simulator and emulators.
    LinkSilence,
    /// The battery drains at `BATTERY_DRAIN_PCT_S`, down to `BATTERY_DRAIN_FLOOR_PCT`.
    /// Simulator and emulators.
    BatteryDrain,
    /// The vision worker hangs. Any link.
    VisionStall,
    /// The vision worker panics. Any link.
    VisionPanic,
    /// A shove: the drone's velocity jumps by `PUSH_M_S` to its right, once (the paper's
    /// "external interference"). Simulator and emulators.
    Push,
    /// The pilot on the vehicle's own radio flips its mode switch to Hold (PX4) or
    /// LOITER (ArduCopter), once. MAVLink emulators only.
    PilotHold,
    /// The gimbal stops answering: its device sends no attitude (nor heartbeat) and no
    /// longer turns. The simulator's gimbal and the MAVLink emulators'.
    GimbalSilence,
}

/// How hard a `push` shoves the drone sideways, m/s.
pub(crate) const PUSH_M_S: f64 = 1.0;

/// Battery drain while a `battery-drain` fault is active, percent per second.
pub(crate) const BATTERY_DRAIN_PCT_S: f64 = 10.0;
/// The drill drains the battery no lower than this, percent: it drills the failsafes,
/// not a drone falling out of the sky.
pub(crate) const BATTERY_DRAIN_FLOOR_PCT: f64 = 5.0;

impl FaultKind {
    /// Every fault, with its name and default duration (s; infinite: until the end).
    pub const ALL: [(FaultKind, &'static str, f64); 7] = [
        (FaultKind::LinkSilence, "link-silence", 3.0),
        (FaultKind::BatteryDrain, "battery-drain", f64::INFINITY),
        (FaultKind::VisionStall, "vision-stall", 3.0),
        (FaultKind::VisionPanic, "vision-panic", 0.0),
        (FaultKind::Push, "push", 0.0),
        (FaultKind::PilotHold, "pilot-hold", 0.0),
        (FaultKind::GimbalSilence, "gimbal-silence", f64::INFINITY),
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        FaultKind::ALL
            .iter()
            .find(|(k, ..)| *k == self)
            .map_or("", |(_, n, _)| n)
    }

    /// Whether it happens on the drone's side (the simulator or an emulator) rather than
    /// in the ground station.
    pub fn on_drone(self) -> bool {
        matches!(
            self,
            FaultKind::LinkSilence
                | FaultKind::BatteryDrain
                | FaultKind::Push
                | FaultKind::PilotHold
                | FaultKind::GimbalSilence
        )
    }

    /// Whether only a MAVLink vehicle has it (flight modes a pilot can switch).
    pub fn mavlink_only(self) -> bool {
        self == FaultKind::PilotHold
    }
}

/// One injected fault.
#[derive(Debug, Clone)]
pub struct Fault {
    /// What.
    pub kind: FaultKind,
    /// Seconds after take-off.
    pub at_s: f64,
    /// For how long, s.
    pub for_s: f64,
    fired: Arc<AtomicBool>,
}

impl Fault {
    /// Whether it is active `since_takeoff` seconds after take-off.
    pub fn active(&self, since_takeoff: f64) -> bool {
        since_takeoff >= self.at_s && since_takeoff < self.at_s + self.for_s.max(0.0)
    }

    /// Whether it is due and has not fired yet; marks it fired (for one-shot faults).
    pub fn fire(&self, since_takeoff: f64) -> bool {
        since_takeoff >= self.at_s && !self.fired.swap(true, Ordering::SeqCst)
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind.name(), self.at_s)?;
        if self.for_s.is_finite() && self.for_s > 0.0 {
            write!(f, "+{}", self.for_s)?;
        }
        Ok(())
    }
}

/// A `--inject` value that is not a fault, with how to write one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BadFault(String);

impl FromStr for Fault {
    type Err = BadFault;

    fn from_str(s: &str) -> Result<Fault, BadFault> {
        Self::parse(s)
    }
}

impl Fault {
    fn parse(s: &str) -> Result<Fault, BadFault> {
        let names: Vec<&str> = FaultKind::ALL.iter().map(|(_, n, _)| *n).collect();
        let usage = format!(
            "write NAME@SECONDS[+DURATION], seconds after take-off, e.g. vision-stall@8+3; NAME is one of {}",
            names.join(", ")
        );
        let (name, when) = s
            .split_once('@')
            .ok_or_else(|| BadFault(format!("{s:?} has no @: {usage}")))?;
        let &(kind, _, default_for) = FaultKind::ALL
            .iter()
            .find(|(_, n, _)| *n == name)
            .ok_or_else(|| BadFault(format!("{name:?} is not a fault: {usage}")))?;
        let (at, dur) = match when.split_once('+') {
            Some((a, d)) => (a, Some(d)),
            None => (when, None),
        };
        let secs = |v: &str, what: &str| -> Result<f64, BadFault> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && (0.0..=3600.0).contains(x))
                .ok_or_else(|| {
                    BadFault(format!(
                        "{what} {v:?} in {s:?} is not 0 to 3600 seconds: {usage}"
                    ))
                })
        };
        Ok(Fault {
            kind,
            at_s: secs(at, "the time")?,
            for_s: match dur {
                Some(d) => secs(d, "the duration")?,
                None => default_for,
            },
            fired: Arc::new(AtomicBool::new(false)),
        })
    }
}

/// The faults of one flight.
#[derive(Debug, Clone, Default)]
pub struct FaultPlan(pub Vec<Fault>);

impl FaultPlan {
    /// Whether a fault of `kind` is active `since_takeoff` seconds after take-off.
    pub fn active(&self, kind: FaultKind, since_takeoff: Option<f64>) -> bool {
        since_takeoff.is_some_and(|t| self.0.iter().any(|f| f.kind == kind && f.active(t)))
    }

    /// The faults of `kind`.
    pub fn of(&self, kind: FaultKind) -> impl Iterator<Item = &Fault> {
        self.0.iter().filter(move |f| f.kind == kind)
    }

    /// Only the faults that happen on the drone's side, or only the others.
    pub fn split(&self) -> (FaultPlan, FaultPlan) {
        let (drone, station) = self.0.iter().cloned().partition(|f| f.kind.on_drone());
        (FaultPlan(drone), FaultPlan(station))
    }

    /// The vision faults (stalls and panics) as a hook for the vision worker, which calls
    /// it before each frame with the seconds since take-off; `None` when there are none.
    pub fn vision_hook(&self) -> Option<Arc<dyn Fn(f64) + Send + Sync>> {
        let plan = FaultPlan(
            self.0
                .iter()
                .filter(|f| matches!(f.kind, FaultKind::VisionStall | FaultKind::VisionPanic))
                .cloned()
                .collect(),
        );
        if plan.is_empty() {
            return None;
        }
        Some(Arc::new(move |t: f64| {
            for f in plan.of(FaultKind::VisionStall) {
                if f.fire(t) {
                    std::thread::sleep(Duration::from_secs_f64(f.for_s.min(3600.0)));
                }
            }
            for f in plan.of(FaultKind::VisionPanic) {
                if f.fire(t) {
                    panic!("injected fault {f}");
                }
            }
        }))
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_with_and_without_a_duration() {
        let f: Fault = "vision-stall@8+2.5".parse().unwrap();
        assert_eq!(
            (f.kind, f.at_s, f.for_s),
            (FaultKind::VisionStall, 8.0, 2.5)
        );
        assert!(!f.active(7.9) && f.active(8.0) && f.active(10.4) && !f.active(10.5));
        let f: Fault = "battery-drain@3".parse().unwrap();
        assert!(f.active(1e6));
        assert_eq!(f.to_string(), "battery-drain@3");
        let f: Fault = "link-silence@4".parse().unwrap();
        assert_eq!(f.to_string(), "link-silence@4+3");
    }

    #[test]
    fn bad_faults_say_how_to_write_one() {
        for (bad, says) in [
            ("vision-stall", "has no @"),
            ("smoke@3", "\"smoke\" is not a fault"),
            ("link-silence@soon", "the time \"soon\""),
            ("link-silence@3+-1", "the duration \"-1\""),
        ] {
            let e = bad.parse::<Fault>().unwrap_err().to_string();
            assert!(e.contains(says) && e.contains("NAME@SECONDS"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_fault_fires_once() {
        let f: Fault = "vision-panic@2".parse().unwrap();
        let copy = f.clone();
        assert!(!f.fire(1.0));
        assert!(f.fire(2.0));
        assert!(!copy.fire(3.0), "clones share the one shot");
    }
}
