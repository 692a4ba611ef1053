//! Live flights: the flight core on its own thread, ticking on the wall clock and taking
//! intents the moment they arrive (an abort does not wait for the next tick). The
//! terminal UI is one client of it; it holds only the intent sender and a snapshot
//! receiver.
//!
//! If every intent sender is dropped while the drone is in the air (the UI died), the
//! core is told the operator is lost: it hovers, then lands after its grace period. The
//! thread ends only once the drone is on the ground and stop was asked for, or the
//! senders are gone. It gives up waiting for a landing only when the link has been
//! silent for the profile's `failsafe.landing_give_up_s`: the drone is then on its own
//! failsafe.

use super::headless::TICK_HZ;
use super::{FlightCore, Intent, Snapshot};
use crate::record::clock;
use crate::record::format::Header;
use crate::record::writer::Recorder;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The handle the UI keeps on a live flight.
pub struct LiveFlight {
    intents: mpsc::Sender<Intent>,
    snapshots: watch::Receiver<Snapshot>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<bool>>,
}

impl LiveFlight {
    /// Starts `core` ticking at `TICK_HZ` on a thread of its own.
    pub fn spawn(core: FlightCore) -> LiveFlight {
        Self::spawn_recording(core, None)
    }

    /// `spawn`, with recordings made as `plan` says when asked (or at once).
    pub fn spawn_recording(mut core: FlightCore, plan: Option<RecordPlan>) -> LiveFlight {
        let (tx, rx) = mpsc::channel();
        let snapshots = core.subscribe();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("flight-core".into())
            .spawn(move || run(&mut core, &rx, &stop_flag, plan))
            .expect("the OS refused to start the flight thread");
        LiveFlight {
            intents: tx,
            snapshots,
            stop,
            thread: Some(thread),
        }
    }

    /// Sends an intent; false if the flight thread has ended.
    pub fn send(&self, intent: Intent) -> bool {
        self.intents.send(intent).is_ok()
    }

    /// A sender for intents, for other threads.
    pub fn sender(&self) -> mpsc::Sender<Intent> {
        self.intents.clone()
    }

    /// The snapshot receiver.
    pub fn snapshots(&self) -> watch::Receiver<Snapshot> {
        self.snapshots.clone()
    }

    /// Whether the flight thread still runs.
    pub fn running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Asks the thread to end once the drone is on the ground, without waiting.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Asks the thread to end once the drone is on the ground, and waits for it; false
    /// when it gave up waiting (the link silent for `failsafe.landing_give_up_s`).
    pub fn finish(mut self) -> bool {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.take().is_none_or(|t| t.join().unwrap_or(false))
    }
}

/// Where and how the live flight records.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// The folder of recordings.
    pub dir: PathBuf,
    /// The header every recording starts with.
    pub header: Header,
    /// Start at once under this name.
    pub start: Option<String>,
}

struct Recording {
    plan: Option<RecordPlan>,
    rec: Option<Recorder>,
    snapshots: watch::Receiver<Snapshot>,
}

impl Recording {
    fn start(&mut self, core: &mut FlightCore, name: Option<String>) {
        let Some(plan) = &self.plan else {
            core.report_error("recording: this flight has no recordings folder");
            return;
        };
        if self.rec.is_some() {
            return;
        }
        let name = name
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("flight-{}", clock::stamp(clock::now_ms())));
        let mut header = plan.header.clone();
        header.started = clock::stamp(clock::now_ms());
        match Recorder::create(&plan.dir.join(&name), header) {
            Ok(r) => {
                core.set_recording(Some(r.dir().display().to_string()));
                self.rec = Some(r);
            }
            Err(e) => core.report_error(&format!("recording not started: {e}")),
        }
    }

    fn stop(&mut self, core: &mut FlightCore) {
        if let Some(r) = self.rec.take() {
            if let Err(e) = r.finish() {
                core.report_error(&format!("recording: {e}"));
            }
            core.set_recording(None);
        }
    }

    fn intent(&mut self, core: &mut FlightCore, intent: &Intent) {
        match intent {
            Intent::StartRecording => self.start(core, None),
            Intent::StopRecording => self.stop(core),
            other => {
                if let Some(r) = self.rec.as_mut() {
                    r.intent(core.now(), other);
                }
            }
        }
    }

    fn tick(&mut self, core: &mut FlightCore) {
        let Some(r) = self.rec.as_mut() else { return };
        r.snapshot(&self.snapshots.borrow());
        if let Some(why) = r.stopped.clone() {
            core.report_error(&why);
            self.stop(core);
        }
    }
}

fn run(
    core: &mut FlightCore,
    rx: &mpsc::Receiver<Intent>,
    stop: &AtomicBool,
    plan: Option<RecordPlan>,
) -> bool {
    let first = plan.as_ref().and_then(|p| p.start.clone());
    let mut recording = Recording {
        plan,
        rec: None,
        snapshots: core.subscribe(),
    };
    if let Some(name) = first {
        recording.start(core, Some(name));
    }
    let dt = 1.0 / TICK_HZ;
    let period = Duration::from_secs_f64(dt);
    let mut next = Instant::now() + period;
    let mut senders_gone = false;
    loop {
        // Take intents as they come until the next tick is due.
        while !senders_gone {
            let now = Instant::now();
            if now >= next {
                break;
            }
            match rx.recv_timeout(next - now) {
                Ok(intent) => {
                    recording.intent(core, &intent);
                    core.handle(intent);
                    core.publish();
                }
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => {
                    senders_gone = true;
                    core.handle(Intent::OperatorLost);
                }
            }
        }
        if senders_gone {
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
        if let Err(e) = core.link_mut().advance(dt) {
            core.report_error(&format!("link: {e}"));
        }
        core.tick(dt);
        recording.tick(core);
        next += period;
        let now = Instant::now();
        if next + period * 15 < now {
            // Far behind (a slow machine, a suspended process): do not try to catch up.
            next = now + period;
        }
        let grounded = !core.mode().airborne();
        let ending = stop.load(Ordering::SeqCst) || senders_gone;
        if ending && grounded {
            recording.stop(core);
            return true;
        }
        let give_up = core.failsafe().landing_give_up_s;
        if ending && core.link_silent_s() > give_up {
            core.report_error(&format!(
                "the link has been silent for {give_up:.0} s: no landing confirmed; the drone is on its own failsafe"
            ));
            recording.stop(core);
            return false;
        }
    }
}
