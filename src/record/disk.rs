//! A writer thread for one folder: the control thread hands it jobs through a bounded
//! queue and never waits on it (a full queue hands the job back), the thread does the
//! disk work, and a job the thread has been inside for long is a stall that the
//! control thread can see and act on (a frozen or failing memory card). A thread stuck
//! in the kernel cannot be killed: on a stall the owner stops feeding it and lets it go.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How often an idle writer is woken for its periodic work (retries).
const IDLE_EVERY: Duration = Duration::from_millis(500);

/// What a writer thread does.
pub(crate) trait DiskWork: Send + 'static {
    /// What it is handed.
    type Job: Send + 'static;
    /// Does one job.
    fn take(&mut self, job: Self::Job);
    /// Called when no job came for a while (to retry what failed).
    fn idle(&mut self) {}
    /// The queue is closed: finish what is held.
    fn finish(&mut self) {}
}

/// When the thread began its current piece of work, if it is in one.
type Busy = Arc<parking_lot::Mutex<Option<Instant>>>;

/// A writer thread and the sending end of its queue.
pub(crate) struct Writer<J> {
    jobs: Option<SyncSender<J>>,
    busy: Busy,
    ended: Receiver<()>,
    thread: Option<JoinHandle<()>>,
}

fn timed<T>(busy: &Busy, f: impl FnOnce() -> T) -> T {
    *busy.lock() = Some(Instant::now());
    let out = f();
    *busy.lock() = None;
    out
}

impl<J: Send + 'static> Writer<J> {
    /// Starts thread `name` doing `work`, with room for `capacity` jobs in its queue.
    pub fn spawn<W: DiskWork<Job = J>>(
        name: &str,
        capacity: usize,
        mut work: W,
    ) -> std::io::Result<Writer<J>> {
        let (tx, rx) = mpsc::sync_channel::<J>(capacity.max(1));
        let (ended_tx, ended) = mpsc::channel();
        let busy: Busy = Arc::default();
        let thread_busy = busy.clone();
        let thread = std::thread::Builder::new()
            .name(name.to_string())
            .spawn(move || {
                loop {
                    match rx.recv_timeout(IDLE_EVERY) {
                        Ok(job) => timed(&thread_busy, || work.take(job)),
                        Err(RecvTimeoutError::Timeout) => timed(&thread_busy, || work.idle()),
                        Err(RecvTimeoutError::Disconnected) => break,
                    }
                }
                timed(&thread_busy, || work.finish());
                let _ = ended_tx.send(());
            })?;
        Ok(Writer {
            jobs: Some(tx),
            busy,
            ended,
            thread: Some(thread),
        })
    }

    /// Hands `job` over without waiting; it comes back when the queue is full (the disk
    /// is behind) or the thread has ended.
    pub fn offer(&self, job: J) -> Result<(), J> {
        match &self.jobs {
            Some(tx) => tx.try_send(job).map_err(|e| match e {
                TrySendError::Full(j) | TrySendError::Disconnected(j) => j,
            }),
            None => Err(job),
        }
    }

    /// Hands `job` over, waiting for room (for repeatable runs, where no real drone
    /// waits on the disk); it comes back if the thread has ended.
    pub fn give(&self, job: J) -> Result<(), J> {
        match &self.jobs {
            Some(tx) => tx.send(job).map_err(|e| e.0),
            None => Err(job),
        }
    }

    /// How long the thread has been inside its current piece of work.
    pub fn busy_for(&self) -> Option<Duration> {
        self.busy.lock().map(|since| since.elapsed())
    }

    /// Closes the queue and waits at most `wait` for the thread to finish what it holds;
    /// whether it did (if not, it is left to end by itself).
    pub fn close(&mut self, wait: Duration) -> bool {
        self.jobs = None;
        let Some(thread) = self.thread.take() else {
            return true;
        };
        match self.ended.recv_timeout(wait) {
            Ok(()) | Err(RecvTimeoutError::Disconnected) => {
                let _ = thread.join();
                true
            }
            Err(RecvTimeoutError::Timeout) => false,
        }
    }
}

impl<J> Drop for Writer<J> {
    fn drop(&mut self) {
        // Closing the queue ends the thread once it is done; nobody waits for it here.
        self.jobs = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    struct Slow {
        gate: Arc<AtomicBool>,
        done: Arc<AtomicUsize>,
        finished: Arc<AtomicBool>,
    }

    impl DiskWork for Slow {
        type Job = u32;
        fn take(&mut self, _job: u32) {
            while !self.gate.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(5));
            }
            self.done.fetch_add(1, Ordering::SeqCst);
        }
        fn finish(&mut self) {
            self.finished.store(true, Ordering::SeqCst);
        }
    }

    #[test]
    fn a_stuck_writer_never_holds_up_the_sender_and_its_stall_shows() {
        let gate = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let finished = Arc::new(AtomicBool::new(false));
        let work = Slow {
            gate: gate.clone(),
            done: done.clone(),
            finished: finished.clone(),
        };
        let mut w = Writer::spawn("test-writer", 2, work).unwrap();
        let t0 = Instant::now();
        let mut refused = 0;
        for i in 0..50 {
            if w.offer(i).is_err() {
                refused += 1;
            }
        }
        assert!(
            t0.elapsed() < Duration::from_millis(100),
            "offer never waits"
        );
        // One job in the thread, two in the queue: the rest came back.
        assert!((47..=48).contains(&refused), "{refused}");
        std::thread::sleep(Duration::from_millis(150));
        assert!(w.busy_for().unwrap() >= Duration::from_millis(100));
        assert!(
            !w.close(Duration::from_millis(50)),
            "still stuck: not waited for"
        );
        gate.store(true, Ordering::SeqCst);
        let until = Instant::now() + Duration::from_secs(5);
        while !finished.load(Ordering::SeqCst) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(
            finished.load(Ordering::SeqCst),
            "it finishes once the disk is back"
        );
        assert!((2..=3).contains(&done.load(Ordering::SeqCst)));
    }
}
