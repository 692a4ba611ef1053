//! Live flights: the flight core on its own thread, ticking on the wall clock and taking
//! intents the moment they arrive (an abort does not wait for the next tick). The
//! terminal UI is one client of it; it holds only the intent sender and a snapshot
//! receiver.
//!
//! The operator is lost when every intent sender is dropped (the UI died), when an
//! `OperatorLost` intent comes (a hangup), or when the UI's heartbeat is silent longer
//! than `failsafe.operator_heartbeat_s` (the UI thread stuck): the core hovers, then
//! lands after its grace period, and the thread ends once the drone is down. It also
//! ends once the drone is on the ground and stop was asked for. It waits for a landing
//! at most `failsafe.landing_give_up_s` from the moment the drone is coming down: then
//! the drone is on its own failsafe, and the station says so. `exit_when_done` makes sure the process ends
//! with its flight even when the UI thread never returns.

use super::capture::PhotoSink;
use super::drive::Driver;
use super::events::{EventLog, EventReader};
use super::headless::TICK_HZ;
use super::operator::{Heartbeat, OperatorChange, OperatorWatch};
use super::sink::FlightSink;
use super::{FlightCore, Intent, Mode, Snapshot};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tokio::sync::watch;

/// The handle the UI keeps on a live flight.
pub struct LiveFlight {
    handle: FlightHandle,
    events: EventLog,
    snapshots: watch::Receiver<Arc<Snapshot>>,
    thread: Option<JoinHandle<bool>>,
    done: Arc<(std::sync::Mutex<bool>, std::sync::Condvar)>,
}

/// What another thread (the signal watcher) needs to tell a live flight: intents, and
/// "end once on the ground". Cheap to clone.
#[derive(Clone)]
pub struct FlightHandle {
    intents: mpsc::Sender<Intent>,
    stop: Arc<AtomicBool>,
}

impl FlightHandle {
    /// Sends an intent; false if the flight thread has ended.
    pub fn send(&self, intent: Intent) -> bool {
        self.intents.send(intent).is_ok()
    }

    /// Asks the flight thread to end once the drone is on the ground.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

impl LiveFlight {
    /// Starts `core` ticking at `TICK_HZ` on a thread of its own.
    pub fn spawn(core: FlightCore) -> LiveFlight {
        Self::spawn_with(core, None, None, None)
    }

    /// `spawn`, with photos kept in `photos`, intents and Snapshots fed to `sink` (the
    /// recording), and the operator watched through `heartbeat` once it first beats.
    pub fn spawn_with(
        mut core: FlightCore,
        photos: Option<Box<dyn PhotoSink>>,
        sink: Option<Box<dyn FlightSink>>,
        heartbeat: Option<Heartbeat>,
    ) -> LiveFlight {
        let (tx, rx) = mpsc::channel();
        let snapshots = core.subscribe();
        let events = core.event_log().clone();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = stop.clone();
        let done: Arc<(std::sync::Mutex<bool>, std::sync::Condvar)> = Arc::default();
        let done_flag = done.clone();
        let watch = heartbeat.map(|h| OperatorWatch::new(h, core.failsafe().operator_heartbeat_s));
        let thread = std::thread::Builder::new()
            .name("flight-core".into())
            .spawn(move || {
                let landed = run(&mut core, &rx, &stop_flag, photos, sink, watch);
                let (lock, cvar) = &*done_flag;
                *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
                cvar.notify_all();
                landed
            })
            .expect("the OS refused to start the flight thread");
        LiveFlight {
            handle: FlightHandle { intents: tx, stop },
            events,
            snapshots,
            thread: Some(thread),
            done,
        }
    }

    /// A handle for other threads.
    pub fn handle(&self) -> FlightHandle {
        self.handle.clone()
    }

    /// Once the flight thread has ended, gives the rest of the process `grace` to end by
    /// itself; if it has not (the UI thread stuck on a dead terminal), calls `last_words`
    /// and exits with `code`. A process never outlives its flight.
    pub fn exit_when_done(&self, grace: Duration, code: i32, last_words: fn()) {
        let done = self.done.clone();
        let spawned = std::thread::Builder::new()
            .name("exit-guard".into())
            .spawn(move || {
                let (lock, cvar) = &*done;
                let mut ended = lock.lock().unwrap_or_else(|e| e.into_inner());
                while !*ended {
                    ended = cvar.wait(ended).unwrap_or_else(|e| e.into_inner());
                }
                drop(ended);
                std::thread::sleep(grace);
                tracing::error!("the flight has ended but the screen did not: exiting");
                // The last words write to the terminal, which may block for good (a
                // stalled terminal, or the stuck screen thread holding stdout's lock):
                // they get half a second on a thread of their own.
                let (said, told) = mpsc::channel();
                let _ = std::thread::Builder::new()
                    .name("last-words".into())
                    .spawn(move || {
                        last_words();
                        let _ = said.send(());
                    });
                let _ = told.recv_timeout(Duration::from_millis(500));
                std::process::exit(code);
            });
        if let Err(e) = spawned {
            tracing::error!("no exit guard: {e}");
        }
    }

    /// Sends an intent; false if the flight thread has ended.
    pub fn send(&self, intent: Intent) -> bool {
        self.handle.send(intent)
    }

    /// The snapshot receiver.
    pub fn snapshots(&self) -> watch::Receiver<Arc<Snapshot>> {
        self.snapshots.clone()
    }

    /// A reader of the flight's whole event log, from its first event.
    pub fn events(&self) -> EventReader {
        self.events.reader()
    }

    /// Whether the flight thread still runs.
    pub fn running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Asks the thread to end once the drone is on the ground, without waiting.
    pub fn request_stop(&self) {
        self.handle.request_stop();
    }

    /// Asks the thread to end once the drone is on the ground, and waits for it; false
    /// when it gave up waiting (the link silent for `failsafe.landing_give_up_s`).
    pub fn finish(mut self) -> bool {
        self.handle.request_stop();
        self.thread.take().is_none_or(|t| t.join().unwrap_or(false))
    }
}

/// What ends a live flight's loop: the operator gone (no intent senders, a hangup, no
/// heartbeat), and since when the drone has been coming down while it ends.
#[derive(Default)]
struct Leaving {
    senders_gone: bool,
    operator_gone: bool,
    landing_since: Option<Instant>,
}

fn run(
    core: &mut FlightCore,
    rx: &mpsc::Receiver<Intent>,
    stop: &AtomicBool,
    mut photos: Option<Box<dyn PhotoSink>>,
    mut sink: Option<Box<dyn FlightSink>>,
    mut operator: Option<OperatorWatch>,
) -> bool {
    let sinks: Vec<&mut dyn FlightSink> = match sink.as_deref_mut() {
        Some(s) => vec![s],
        None => Vec::new(),
    };
    let photos = photos.as_deref_mut().map(|p| p as &mut dyn PhotoSink);
    let mut driver = Driver::new(core, photos, sinks);
    let dt = 1.0 / TICK_HZ;
    let period = Duration::from_secs_f64(dt);
    let mut next = Instant::now() + period;
    let mut leaving = Leaving::default();
    loop {
        take_intents(&mut driver, rx, next, &mut leaving);
        watch_operator(&mut driver, operator.as_mut(), &mut leaving);
        if leaving.senders_gone {
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
        let snapshot = match driver.step(dt) {
            Ok(snapshot) => snapshot,
            Err(e) => {
                driver.core().report_error(&format!("link: {e}"));
                driver.tick(dt)
            }
        };
        next += period;
        let now = Instant::now();
        if next + period * 15 < now {
            // Far behind (a slow machine, a suspended process): do not try to catch up.
            next = now + period;
        }
        let grounded = !snapshot.mode.airborne();
        let ending = stop.load(Ordering::SeqCst) || leaving.senders_gone || leaving.operator_gone;
        if ending && grounded {
            driver.finish();
            return true;
        }
        if gave_up_landing(
            &mut driver,
            &mut leaving,
            ending && matches!(snapshot.mode, Mode::Landing | Mode::Emergency),
        ) {
            driver.finish();
            return false;
        }
    }
}

/// Takes intents as they come until the next tick is due (`next`).
fn take_intents(
    driver: &mut Driver<'_>,
    rx: &mpsc::Receiver<Intent>,
    next: Instant,
    leaving: &mut Leaving,
) {
    while !leaving.senders_gone {
        let now = Instant::now();
        if now >= next {
            break;
        }
        match rx.recv_timeout(next - now) {
            Ok(intent) => {
                leaving.operator_gone = intent == Intent::OperatorLost;
                driver.give(intent);
            }
            Err(RecvTimeoutError::Timeout) => break,
            Err(RecvTimeoutError::Disconnected) => {
                tracing::warn!("every intent sender is gone: operator lost");
                leaving.senders_gone = true;
                driver.core().handle(Intent::OperatorLost);
            }
        }
    }
}

/// Follows the screen's heartbeat: its silence is the operator lost.
fn watch_operator(
    driver: &mut Driver<'_>,
    operator: Option<&mut OperatorWatch>,
    leaving: &mut Leaving,
) {
    match operator.and_then(OperatorWatch::check) {
        Some(OperatorChange::Lapsed(silent)) if !leaving.operator_gone => {
            tracing::warn!("no heartbeat from the screen for {silent:.2} s: operator lost");
            leaving.operator_gone = true;
            driver.core().handle(Intent::OperatorLost);
            driver.core().publish();
        }
        Some(OperatorChange::Resumed) => {
            // The screen is back: the landing countdown runs on until a key stops it,
            // but the process no longer ends by itself.
            tracing::info!("the screen's heartbeat is back");
            leaving.operator_gone = false;
        }
        _ => {}
    }
}

/// Waiting for the landing is bounded: from the moment the drone is coming down (or
/// falling) with the flight ending, at most `failsafe.landing_give_up_s`. True (and
/// said) once that is over.
fn gave_up_landing(driver: &mut Driver<'_>, leaving: &mut Leaving, coming_down: bool) -> bool {
    if !coming_down {
        leaving.landing_since = None;
    } else if leaving.landing_since.is_none() {
        leaving.landing_since = Some(Instant::now());
    }
    let give_up = driver.core().failsafe().landing_give_up_s;
    if !leaving
        .landing_since
        .is_some_and(|t| t.elapsed().as_secs_f64() > give_up)
    {
        return false;
    }
    let silent = driver.core().link_silent_s();
    let why = if silent > 1.0 {
        format!("its link has been silent for {silent:.0} s")
    } else {
        "it still reports that it is in the air".to_string()
    };
    driver.core().report_error(&format!(
        "the landing was not confirmed within failsafe.landing_give_up_s ({give_up:.0} s): {why}; the drone is on its own failsafe"
    ));
    true
}
