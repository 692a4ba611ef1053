//! A drone emulator in the test's own process, on loopback, and a way to fly a flight
//! core on the wall clock until something happens.

use skyframe::flight::{FlightCore, Intent, Mode};
use skyframe::sim::emulate::{CommandLog, EmulatorError, EmulatorOptions, FrameLog, Protocol};
use skyframe::sim::faults::FaultPlan;
use skyframe::sim::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// `protocol`'s emulator of the portrait scene, noting every command it reads; stopped
/// (and its sockets closed) when dropped.
pub struct InProcess {
    /// Every command read, with when.
    pub log: CommandLog,
    /// Every frame sent, with where the drone really was.
    #[allow(dead_code)]
    pub frames: FrameLog,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), EmulatorError>>>,
}

/// Faults from their command-line spelling, space-separated.
pub fn plan(faults: &str) -> FaultPlan {
    FaultPlan(
        faults
            .split_whitespace()
            .map(|f| f.parse().unwrap())
            .collect(),
    )
}

impl InProcess {
    /// Starts it with the drone-side `faults` (space-separated, as `--inject` takes them).
    pub fn start(protocol: Protocol, faults: &str) -> InProcess {
        let log: CommandLog = Arc::default();
        let scene = Scene::builtin("portrait").unwrap().unwrap();
        let mut opts = EmulatorOptions::loopback(scene, 2);
        opts.faults = plan(faults);
        opts.command_log = Some(log.clone());
        let frames: FrameLog = Arc::default();
        opts.frame_log = Some(frames.clone());
        // The last test's sockets may take a moment to close.
        let until = Instant::now() + Duration::from_secs(5);
        loop {
            let stop = Arc::new(AtomicBool::new(false));
            let (tx, rx) = std::sync::mpsc::channel();
            let (s, o) = (stop.clone(), opts.clone());
            let thread = std::thread::spawn(move || protocol.serve(&o, s, Some(tx)));
            if rx.recv().is_ok() {
                return InProcess {
                    log,
                    frames,
                    stop,
                    thread: Some(thread),
                };
            }
            let why = thread.join().unwrap();
            assert!(
                Instant::now() < until,
                "the emulator did not start: {why:?}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Stops it now (the drone goes silent) and waits until it has.
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            t.join().unwrap().unwrap();
        }
    }
}

impl Drop for InProcess {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Ticks `core` at 30 Hz for up to `secs` of its clock; true once `done`.
pub fn tick_until(core: &mut FlightCore, secs: f64, done: impl Fn(&FlightCore) -> bool) -> bool {
    let until = core.now() + secs;
    while core.now() < until {
        core.link_mut().advance(1.0 / 30.0).unwrap();
        core.tick(1.0 / 30.0);
        if done(core) {
            return true;
        }
    }
    false
}

/// Arms and takes off; returns the core's time of take-off, once flying under manual.
pub fn take_off(core: &mut FlightCore) -> f64 {
    let until = Instant::now() + Duration::from_secs(10);
    while !core.link_mut().ready() {
        assert!(Instant::now() < until, "no telemetry from the emulator");
        core.link_mut().advance(0.05).unwrap();
    }
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    let t = core.now();
    assert!(
        tick_until(core, 15.0, |c| c.mode() == Mode::Manual),
        "took off: {:?}",
        core.events()
    );
    t
}

/// The commands `log` read at or after `t0`, each with its seconds since `t0`.
pub fn commands_since(
    log: &CommandLog,
    t0: Instant,
) -> Vec<(f64, skyframe::sim::emulate::Command)> {
    log.lock()
        .iter()
        .filter(|(at, _)| *at >= t0)
        .map(|(at, c)| ((*at - t0).as_secs_f64(), c.clone()))
        .collect()
}
