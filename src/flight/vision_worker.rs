//! The vision worker: OpenCV on its own thread, so that a slow, hung or panicking
//! pipeline never stops the flight core's command stream (or the replay screen's
//! keys). It takes the newest frame (older ones waiting are dropped) and hands back
//! the layout it saw.

use super::core::Detector;
use crate::compose::Layout;
use crate::drone::Frame;
use crate::vision::mat::to_mat;
use crate::vision::{Pipeline, PipelineConfig, VisionError};
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::Duration;

/// Faults injected into the worker (tests and `--fault`): called on the worker's thread
/// before each frame with the seconds since take-off; it may stall or panic.
pub type FaultHook = Arc<dyn Fn(f64) + Send + Sync>;

/// How a worker is made (kept, to make another when one fails).
#[derive(Clone)]
pub struct WorkerSpec {
    /// The pipeline's settings.
    pub pipeline: PipelineConfig,
    /// Where subjects come from.
    pub detector: Detector,
    /// Injected vision faults, if any.
    pub faults: Option<FaultHook>,
    /// How long a tick waits for the frame it submitted (the worker then runs on while
    /// the core ticks, and its answer is taken on a later tick).
    pub wait: Duration,
}

/// A frame to look at, with the simulator's truth where there is one.
struct Look {
    frame: Frame,
    truth: Option<Layout>,
    since_takeoff: Option<f64>,
}

enum Job {
    See(Look),
    Circles(bool),
    Reset,
}

/// What came back from the worker.
pub enum Outcome {
    /// The frame and what vision made of it.
    Seen(Frame, Result<Layout, VisionError>),
    /// The worker is gone (it panicked or stopped); the message says why.
    Failed(String),
}

thread_local! {
    static IN_WORKER: Cell<bool> = const { Cell::new(false) };
}

/// Whether this thread is a vision worker: its panics are caught and reported by the
/// flight core, so the process's panic hook (`ui::terminal::install_panic_hook`) stays
/// quiet for them.
pub fn in_worker() -> bool {
    IN_WORKER.with(Cell::get)
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// A handle on the worker thread.
pub struct VisionWorker {
    spec: WorkerSpec,
    jobs: Sender<Job>,
    results: Receiver<Outcome>,
    busy: bool,
    late: bool,
    dead: bool,
    circles: bool,
    pending: Option<Look>,
    /// Frames dropped because a newer one came before the worker was free.
    pub dropped: u64,
}

impl VisionWorker {
    /// Starts a worker (loading the cascade on its thread) and waits until it is ready.
    pub fn start(spec: WorkerSpec) -> Result<VisionWorker, VisionError> {
        let circles = spec.pipeline.circles.is_some();
        let (jobs, results) = spawn(&spec)?;
        Ok(VisionWorker {
            spec,
            jobs,
            results,
            busy: false,
            late: false,
            dead: false,
            circles,
            pending: None,
            dropped: 0,
        })
    }

    /// Replaces the worker with a fresh one (the old one, if hung, is abandoned).
    pub fn restart(&mut self) -> Result<(), VisionError> {
        let mut spec = self.spec.clone();
        spec.pipeline.circles = self
            .circles
            .then(|| spec.pipeline.circles.unwrap_or_default());
        let (jobs, results) = spawn(&spec)?;
        self.jobs = jobs;
        self.results = results;
        self.busy = false;
        self.late = false;
        self.dead = false;
        self.pending = None;
        Ok(())
    }

    /// Turns the circle target search on or off.
    pub fn set_circles(&mut self, on: bool) {
        self.circles = on;
        let _ = self.jobs.send(Job::Circles(on));
    }

    /// Forgets what the pipeline tracks (the next frame does not follow the last: a
    /// replay's seek).
    pub fn reset(&mut self) {
        let _ = self.jobs.send(Job::Reset);
    }

    /// Hands over the newest frame, with the simulator's truth for the truth detector
    /// (`since_takeoff` lets injected faults fire).
    pub fn offer(&mut self, frame: Frame, truth: Option<Layout>, since_takeoff: Option<f64>) {
        let look = Look {
            frame,
            truth,
            since_takeoff,
        };
        if self.pending.replace(look).is_some() {
            self.dropped += 1;
        }
    }

    fn submit(&mut self) {
        if !self.busy && !self.dead {
            if let Some(look) = self.pending.take() {
                self.busy = self.jobs.send(Job::See(look)).is_ok();
                self.dead = !self.busy;
            }
        }
    }

    /// Submits the waiting frame if the worker is free, and takes its answer: waiting up
    /// to the spec's `wait` for it, or not at all once the worker has been late.
    pub fn collect(&mut self) -> Option<Outcome> {
        if self.dead {
            return None;
        }
        self.submit();
        if self.dead {
            self.busy = false;
            return Some(Outcome::Failed("the vision worker stopped".into()));
        }
        if !self.busy {
            return None;
        }
        let wait = if self.late {
            Duration::ZERO
        } else {
            self.spec.wait
        };
        match self.results.recv_timeout(wait) {
            Ok(Outcome::Failed(why)) => {
                self.busy = false;
                self.dead = true;
                Some(Outcome::Failed(why))
            }
            Ok(seen) => {
                self.busy = false;
                self.late = false;
                self.submit();
                Some(seen)
            }
            Err(RecvTimeoutError::Timeout) => {
                self.late = true;
                None
            }
            Err(RecvTimeoutError::Disconnected) => {
                self.busy = false;
                self.dead = true;
                Some(Outcome::Failed("the vision worker stopped".into()))
            }
        }
    }
}

fn spawn(spec: &WorkerSpec) -> Result<(Sender<Job>, Receiver<Outcome>), VisionError> {
    let (jobs_tx, jobs_rx) = mpsc::channel::<Job>();
    let (out_tx, out_rx) = mpsc::channel::<Outcome>();
    let (ready_tx, ready_rx) = mpsc::channel::<Result<(), VisionError>>();
    let spec = spec.clone();
    std::thread::Builder::new()
        .name("vision".into())
        .spawn(move || {
            IN_WORKER.with(|w| w.set(true));
            let mut pipeline = match Pipeline::new(spec.pipeline.clone()) {
                Ok(p) => {
                    let _ = ready_tx.send(Ok(()));
                    p
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            for job in jobs_rx {
                match job {
                    Job::Circles(on) => pipeline.set_circles(on),
                    Job::Reset => pipeline.reset(),
                    Job::See(look) => {
                        let run = panic::catch_unwind(AssertUnwindSafe(|| {
                            inject(&spec.faults, look.since_takeoff);
                            observe(&mut pipeline, spec.detector, &look)
                        }));
                        let outcome = match run {
                            Ok(result) => Outcome::Seen(look.frame, result),
                            Err(p) => {
                                let _ = out_tx.send(Outcome::Failed(format!(
                                    "the vision worker panicked: {}",
                                    panic_text(p.as_ref())
                                )));
                                return;
                            }
                        };
                        if out_tx.send(outcome).is_err() {
                            return;
                        }
                    }
                }
            }
        })
        .map_err(|e| VisionError::Worker(e.to_string()))?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok((jobs_tx, out_rx)),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(VisionError::Worker(
            "the vision worker did not start".into(),
        )),
    }
}

/// Fires the injected vision faults that are due.
fn inject(faults: &Option<FaultHook>, since_takeoff: Option<f64>) {
    if let (Some(hook), Some(t)) = (faults, since_takeoff) {
        hook(t);
    }
}

fn observe(p: &mut Pipeline, detector: Detector, look: &Look) -> Result<Layout, VisionError> {
    match (detector, &look.truth) {
        // The scene's geometry: no pixel is needed (nor drawn).
        (Detector::Truth, Some(truth)) => Ok(truth.clone()),
        _ => Ok(p.process(&to_mat(look.frame.image.get())?)?.layout()),
    }
}
