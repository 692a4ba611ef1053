//! The vision worker: a subject source on its own thread, so that a slow, hung or
//! panicking OpenCV never stops the flight core's command stream (or the replay
//! screen's keys). It takes the newest frame (older ones waiting are dropped) and hands
//! back the layout it saw.

use super::source::{Detector, MakeSource, SubjectSource};
use super::VisionError;
use crate::compose::Layout;
use crate::drone::Frame;
use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::Duration;

/// Faults injected into the worker (tests and `--inject`): called on the worker's thread
/// before each frame taken after take-off, with the seconds from the take-off to the
/// frame; it may stall or panic.
pub(crate) type FaultHook = Arc<dyn Fn(f64) + Send + Sync>;

/// How a worker is made (kept, to make another when one fails).
#[derive(Clone)]
pub struct WorkerSpec {
    /// Makes the source of subjects (on the worker's thread).
    pub source: MakeSource,
    /// Which detector the source is.
    pub detector: Detector,
    /// Look for the circle target from the start.
    pub circles: bool,
    /// Injected vision faults, if any.
    pub faults: Option<FaultHook>,
    /// How long a tick waits for the frame it submitted (the worker then runs on while
    /// the core ticks, and its answer is taken on a later tick).
    pub wait: Duration,
}

enum Job {
    See(Frame),
    Circles(bool),
    Reset,
    /// The flight took off at this time of the link's clock (injected faults count from
    /// it).
    TookOff(f64),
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
    took_off_at: Option<f64>,
    pending: Option<Frame>,
    /// Says when the worker thread has ended, its pipeline dropped.
    ended: Receiver<()>,
    /// Frames dropped because a newer one came before the worker was free.
    pub dropped: u64,
}

/// Most seconds dropping a worker waits for its thread to end (a stalled one is left).
const END_WAIT: Duration = Duration::from_secs(2);

impl Drop for VisionWorker {
    /// Closes the worker's queue and waits (at most `END_WAIT`) for its thread to finish
    /// the frame in hand and drop its pipeline. A process that exited with the thread
    /// still inside OpenCV crashed in OpenCV's thread pool as it was torn down.
    fn drop(&mut self) {
        drop(std::mem::replace(&mut self.jobs, mpsc::channel().0));
        let _ = self.ended.recv_timeout(END_WAIT);
    }
}

/// Sends on its channel when dropped: the last thing a worker thread does.
struct EndSignal(Sender<()>);

impl Drop for EndSignal {
    fn drop(&mut self) {
        let _ = self.0.send(());
    }
}

impl VisionWorker {
    /// Starts a worker (making its source on its thread) and waits until it is ready.
    pub fn start(spec: WorkerSpec) -> Result<VisionWorker, VisionError> {
        let circles = spec.circles;
        let (jobs, results, ended) = spawn(&spec, circles, None)?;
        Ok(VisionWorker {
            spec,
            jobs,
            results,
            ended,
            busy: false,
            late: false,
            dead: false,
            circles,
            took_off_at: None,
            pending: None,
            dropped: 0,
        })
    }

    /// Replaces the worker with a fresh one (the old one, if hung, is abandoned).
    pub fn restart(&mut self) -> Result<(), VisionError> {
        // The old thread, if hung, is abandoned: its end is no longer waited for.
        let (jobs, results, ended) = spawn(&self.spec, self.circles, self.took_off_at)?;
        self.jobs = jobs;
        self.results = results;
        self.ended = ended;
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

    /// Which detector the worker's source is.
    pub fn detector(&self) -> Detector {
        self.spec.detector
    }

    /// Says when the flight took off, on the link's clock: injected faults count from it.
    pub fn took_off(&mut self, at: f64) {
        if self.took_off_at != Some(at) {
            self.took_off_at = Some(at);
            let _ = self.jobs.send(Job::TookOff(at));
        }
    }

    /// Hands over the newest frame.
    pub fn offer(&mut self, frame: Frame) {
        if self.pending.replace(frame).is_some() {
            self.dropped += 1;
        }
    }

    fn submit(&mut self) {
        if !self.busy && !self.dead {
            if let Some(frame) = self.pending.take() {
                self.busy = self.jobs.send(Job::See(frame)).is_ok();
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

/// The worker's queue, its answers, and the signal that it has ended.
type Spawned = (Sender<Job>, Receiver<Outcome>, Receiver<()>);

fn spawn(
    spec: &WorkerSpec,
    circles: bool,
    took_off_at: Option<f64>,
) -> Result<Spawned, VisionError> {
    let (jobs_tx, jobs_rx) = mpsc::channel::<Job>();
    let (out_tx, out_rx) = mpsc::channel::<Outcome>();
    let (ready_tx, ready_rx) = mpsc::channel::<Result<(), VisionError>>();
    let (ended_tx, ended_rx) = mpsc::channel::<()>();
    let spec = spec.clone();
    std::thread::Builder::new()
        .name("vision".into())
        .spawn(move || {
            // Declared first, so dropped last: after the pipeline, the spec and the
            // channels, which are taken into locals for that.
            let _ended = EndSignal(ended_tx);
            let (spec, jobs_rx, out_tx, ready_tx) = (spec, jobs_rx, out_tx, ready_tx);
            IN_WORKER.with(|w| w.set(true));
            let mut took_off_at = took_off_at;
            let mut source: Box<dyn SubjectSource> = match (spec.source)() {
                Ok(mut s) => {
                    s.set_circles(circles);
                    let _ = ready_tx.send(Ok(()));
                    s
                }
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            for job in jobs_rx {
                match job {
                    Job::Circles(on) => source.set_circles(on),
                    Job::Reset => source.reset(),
                    Job::TookOff(at) => took_off_at = Some(at),
                    Job::See(frame) => {
                        let run = panic::catch_unwind(AssertUnwindSafe(|| {
                            inject(&spec.faults, took_off_at.map(|at| frame.t - at));
                            source.look(&frame)
                        }));
                        let outcome = match run {
                            Ok(result) => Outcome::Seen(frame, result),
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
        .map_err(|source| VisionError::Spawn {
            thread: "worker",
            source,
        })?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok((jobs_tx, out_rx, ended_rx)),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(VisionError::Worker(
            "the vision worker did not start".into(),
        )),
    }
}

/// Fires the injected vision faults that are due (`since_takeoff`: from the take-off to
/// the frame).
fn inject(faults: &Option<FaultHook>, since_takeoff: Option<f64>) {
    if let (Some(hook), Some(t)) = (faults, since_takeoff) {
        hook(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drone::Image;
    use crate::vision::{Pipeline, PipelineConfig};

    #[test]
    fn dropping_a_worker_waits_for_its_thread_to_finish_the_frame_in_hand() {
        // The hook holds the worker busy for 0.3 s on the frame it is given.
        let hook: FaultHook = Arc::new(|_| std::thread::sleep(Duration::from_millis(300)));
        let source: MakeSource = Arc::new(|| {
            Ok(Box::new(Pipeline::new(PipelineConfig {
                background: false,
                ..PipelineConfig::default()
            })?) as Box<dyn SubjectSource>)
        });
        let spec = WorkerSpec {
            source,
            detector: Detector::Haar,
            circles: false,
            faults: Some(hook.clone()),
            wait: Duration::ZERO,
        };
        let mut worker = VisionWorker::start(spec).expect("the cascade loads");
        let frame = Frame {
            index: 1,
            t: 1.0,
            image: Image::new(64, 36).into(),
        };
        worker.took_off(0.0);
        worker.offer(frame);
        assert!(worker.collect().is_none(), "the answer is not in yet");
        assert_eq!(
            Arc::strong_count(&hook),
            3,
            "ours, the worker's, its thread's"
        );
        drop(worker);
        assert_eq!(
            Arc::strong_count(&hook),
            1,
            "the thread has ended, its spec dropped, when the worker is gone"
        );
    }
}
