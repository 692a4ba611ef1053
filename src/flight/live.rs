//! Live flights: the flight core on its own thread, ticking on the wall clock and taking
//! intents the moment they arrive (an abort does not wait for the next tick). The
//! terminal UI is one client of it; it holds only the intent sender and a snapshot
//! receiver.
//!
//! If every intent sender is dropped while the drone is in the air (the UI died), the
//! core is told the operator is lost: it hovers, then lands after its grace period. The
//! thread ends only once the drone is on the ground and stop was asked for, or the
//! senders are gone.

use super::headless::TICK_HZ;
use super::{FlightCore, Intent, Snapshot};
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
    thread: Option<JoinHandle<()>>,
}

impl LiveFlight {
    /// Starts `core` ticking at `TICK_HZ` on a thread of its own.
    pub fn spawn(mut core: FlightCore) -> LiveFlight {
        let (tx, rx) = mpsc::channel();
        let snapshots = core.subscribe();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("flight-core".into())
            .spawn(move || run(&mut core, &rx, &stop_flag))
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

    /// Asks the thread to end once the drone is on the ground, and waits for it.
    pub fn finish(mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn run(core: &mut FlightCore, rx: &mpsc::Receiver<Intent>, stop: &AtomicBool) {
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
        next += period;
        let now = Instant::now();
        if next + period * 15 < now {
            // Far behind (a slow machine, a suspended process): do not try to catch up.
            next = now + period;
        }
        let grounded = !core.mode().airborne();
        if grounded && (stop.load(Ordering::SeqCst) || senders_gone) {
            return;
        }
    }
}
