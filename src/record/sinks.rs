//! The recorder as a sink of the drivers: a flight's recording, started and stopped by
//! the operator (or kept from start to end), fed every intent and Snapshot. The sink
//! turns them into lines and frames on the control thread and hands them to the
//! recording's writer thread, never waiting on it: when the disk falls behind, frames
//! are dropped (and said), lines wait in memory up to `MAX_PENDING_LINES`; a writer that
//! has been inside one write for `STALL` is a disk that does not answer, and the
//! recording stops there while the flight goes on. Repeatable runs (the simulator's own
//! clock) wait for the disk instead, so that they keep every frame.

use super::disk::Writer;
use super::format::{Header, Line};
use super::writer::{RecJob, RecState, RecordingWork, SharedRecState};
use crate::drone::{clock, Pixels};
use crate::flight::events::EventReader;
use crate::flight::sink::{FlightSink, SinkContext};
use crate::flight::{Intent, Snapshot};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Jobs waiting for the recording's writer at most (about 4 s of ticks).
const QUEUE: usize = 128;
/// Lines held in memory while the queue is full; more and the recording stops.
const MAX_PENDING_LINES: usize = 4096;
/// Inside one write this long, the disk is not answering.
const STALL: Duration = Duration::from_secs(2);
/// Dropped frames are told at most this often.
const DROPS_TOLD_EVERY: Duration = Duration::from_secs(5);
/// How long a recording's start, and its end, may take when something waits for it.
const OPEN_WAIT: Duration = Duration::from_secs(5);

/// Where and how the flight records.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// The folder of recordings.
    pub dir: PathBuf,
    /// The header every recording starts with.
    pub header: Header,
    /// Start at once under this name.
    pub start: Option<String>,
    /// Wait for the disk rather than drop (the simulator on its own clock).
    pub repeatable: bool,
}

/// One recording being written.
struct Active {
    writer: Writer<RecJob>,
    state: SharedRecState,
    dir: PathBuf,
    /// The folder has been made (told to the core once).
    opened: bool,
    pending: Vec<Line>,
    /// The event log's stream, read whole from the recording's start.
    events: EventReader,
    last_frame: u64,
    last_frame_t: Option<f64>,
    frame_every_s: f64,
    dropped: u64,
    told: Option<(Instant, u64)>,
}

/// How a recording ended, for the headless summary.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ended {
    /// The folder, if it was made.
    pub dir: Option<PathBuf>,
    /// Why it stopped before the end, if it did.
    pub stopped: Option<String>,
}

/// A flight's recording: started and stopped by the operator's intents (or at once,
/// when the plan names one), fed every intent and Snapshot while it runs.
pub struct RecordingSink {
    plan: Option<RecordPlan>,
    active: Option<Active>,
    /// Recordings stopped and still being finished by their threads.
    closing: Vec<(Writer<RecJob>, SharedRecState)>,
    ended: Ended,
}

impl RecordingSink {
    /// A recording to the plan's folder, started at once when the plan names one (the
    /// flight has not begun: the start is waited for, so a failure is known now).
    pub fn new(plan: Option<RecordPlan>, core: &mut SinkContext<'_>) -> RecordingSink {
        let first = plan.as_ref().and_then(|p| p.start.clone());
        let mut sink = RecordingSink {
            plan,
            active: None,
            closing: Vec::new(),
            ended: Ended::default(),
        };
        if let Some(name) = first {
            sink.start(core, Some(name));
            let until = Instant::now() + OPEN_WAIT;
            while Instant::now() < until && sink.active.as_ref().is_some_and(|a| !a.settled()) {
                std::thread::sleep(Duration::from_millis(5));
            }
            sink.follow(core);
        }
        sink
    }

    /// Why the recording the plan named could not start, if it could not.
    pub fn failed_to_start(&self) -> Option<&str> {
        self.ended
            .stopped
            .as_deref()
            .filter(|_| self.active.is_none())
    }

    fn start(&mut self, core: &mut SinkContext<'_>, name: Option<String>) {
        let Some(plan) = &self.plan else {
            core.report_error("recording: this flight has no recordings folder");
            return;
        };
        if self.active.is_some() {
            return;
        }
        let name = name
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("flight-{}", clock::stamp(clock::now_ms())));
        let mut header = plan.header.clone();
        header.started = clock::stamp(clock::now_ms());
        let frame_every_s = header.frame_every_s;
        let dir = plan.dir.join(&name);
        let state = SharedRecState::default();
        let writer = match Writer::spawn("recording", QUEUE, RecordingWork::new(state.clone())) {
            Ok(w) => w,
            Err(e) => {
                core.report_error(&format!("recording not started: no writer thread: {e}"));
                return;
            }
        };
        if writer
            .offer(RecJob::Create(dir.clone(), Box::new(header)))
            .is_err()
        {
            core.report_error("recording not started: its writer did not take the first job");
            return;
        }
        self.ended = Ended::default();
        self.active = Some(Active {
            writer,
            state,
            dir,
            opened: false,
            pending: Vec::new(),
            events: core.events_from_now(),
            last_frame: 0,
            last_frame_t: None,
            frame_every_s,
            dropped: 0,
            told: None,
        });
    }

    /// Stops the recording: its thread finishes it (flushed, fsynced) while the flight
    /// goes on.
    fn stop(&mut self, core: &mut SinkContext<'_>, why: Option<String>) {
        let Some(mut a) = self.active.take() else {
            return;
        };
        core.set_recording(None);
        self.ended.dir = a.opened.then(|| a.dir.clone());
        if let Some(why) = why {
            core.report_error(&why);
            self.ended.stopped = Some(why);
            // A writer stuck in the kernel is let go: nothing waits on it.
            drop(a.writer);
            return;
        }
        let lines = std::mem::take(&mut a.pending);
        let repeatable = self.repeatable();
        let _ = send(&a.writer, RecJob::Lines(lines), repeatable);
        let _ = send(&a.writer, RecJob::Finish, repeatable);
        self.closing.push((a.writer, a.state));
    }

    fn repeatable(&self) -> bool {
        self.plan.as_ref().is_some_and(|p| p.repeatable)
    }

    /// Follows what the writer thread tells: the folder made, a failure.
    fn follow(&mut self, core: &mut SinkContext<'_>) {
        let Some(a) = self.active.as_mut() else {
            return;
        };
        let state: RecState = a.state.lock().clone();
        if let Some(why) = state.failed {
            self.stop(core, Some(why));
            return;
        }
        if !a.opened && state.dir.is_some() {
            a.opened = true;
            core.set_recording(Some(a.dir.display().to_string()));
            let name = a.dir.file_name().unwrap_or_default().to_string_lossy();
            let folder = a.dir.parent().unwrap_or(Path::new("."));
            core.note_recording(&format!(
                "recording {name} in {}/ (`skyframe replay {name}` plays it back)",
                folder.display()
            ));
        }
        if a.writer.busy_for().is_some_and(|d| d >= STALL) {
            let why = format!(
                "disk not answering: the recording {} has not finished a write for {:.1} s; the recording is stopped, the flight goes on",
                a.dir.display(),
                a.writer.busy_for().unwrap_or_default().as_secs_f64()
            );
            self.stop(core, Some(why));
        }
    }

    /// Writes one tick's lines and its frame, when one is due.
    fn record(&mut self, core: &mut SinkContext<'_>, s: &Snapshot) {
        let repeatable = self.repeatable();
        let Some(a) = self.active.as_mut().filter(|a| a.opened) else {
            return;
        };
        a.pending.push(Line::Tick {
            t: s.t,
            mode: s.mode,
            phase: s.phase,
            stick: s.stick,
            telemetry: s.telemetry,
        });
        // Every event logged since the last tick, from the event log's stream.
        for event in a.events.read() {
            a.pending.push(Line::Event { event });
        }
        let mut frame: Option<(u64, Pixels)> = None;
        if let Some((index, image)) = &s.frame {
            if *index != a.last_frame {
                a.last_frame = *index;
                if let Some(layout) = &s.layout {
                    a.pending.push(Line::Observation {
                        t: s.t,
                        frame: *index,
                        style: s.style.clone(),
                        layout: layout.clone(),
                        score: s.score,
                    });
                }
                let due = a
                    .last_frame_t
                    .is_none_or(|last| s.t - last >= a.frame_every_s - 1e-9);
                if due {
                    a.last_frame_t = Some(s.t);
                    frame = Some((*index, image.clone()));
                }
            }
        }
        let lines = std::mem::take(&mut a.pending);
        match send(&a.writer, RecJob::Lines(lines), repeatable) {
            Ok(()) => {
                if let Some((index, image)) = frame {
                    if send(&a.writer, RecJob::Frame(s.t, index, image), repeatable).is_err() {
                        a.dropped += 1;
                    }
                }
            }
            Err(RecJob::Lines(back)) => {
                a.pending = back;
                a.dropped += u64::from(frame.is_some());
            }
            Err(_) => {}
        }
        if a.pending.len() > MAX_PENDING_LINES {
            let why = format!(
                "recording stopped: the disk of {} is not keeping up ({} lines waiting)",
                a.dir.display(),
                a.pending.len()
            );
            self.stop(core, Some(why));
            return;
        }
        let due = a.dropped > 0
            && a.told
                .is_none_or(|(at, n)| a.dropped > n && at.elapsed() >= DROPS_TOLD_EVERY);
        if due {
            a.told = Some((Instant::now(), a.dropped));
            let text = format!(
                "recording: {} frames dropped so far, the disk of {} is not keeping up",
                a.dropped,
                a.dir.display()
            );
            core.report_warning(&text);
        }
    }

    /// Reports the recordings whose threads have finished them.
    fn reap(&mut self, core: &mut SinkContext<'_>, wait: Duration) {
        let until = Instant::now() + wait;
        let mut still = Vec::new();
        for (mut writer, state) in std::mem::take(&mut self.closing) {
            let left = until.saturating_duration_since(Instant::now());
            let finished = state.lock().finished || state.lock().failed.is_some();
            if !finished && left.is_zero() {
                still.push((writer, state));
                continue;
            }
            writer.close(left);
            let st = state.lock().clone();
            match st.failed {
                Some(why) => {
                    core.report_error(&why);
                    self.ended.stopped = Some(why);
                }
                None if !st.finished => {
                    let dir = st.dir.map(|d| d.display().to_string()).unwrap_or_default();
                    let why = format!("recording {dir}: the disk did not finish it in time");
                    core.report_error(&why);
                    self.ended.stopped = Some(why);
                }
                None => {}
            }
        }
        self.closing = still;
    }

    /// How the last recording ended (after `finish`).
    pub fn ended(&self) -> &Ended {
        &self.ended
    }
}

impl Active {
    /// Whether the writer has told how the start went.
    fn settled(&self) -> bool {
        let s = self.state.lock();
        s.dir.is_some() || s.failed.is_some()
    }
}

/// Hands `job` to `writer`: waiting for room in a repeatable run, else only if there is.
fn send(writer: &Writer<RecJob>, job: RecJob, repeatable: bool) -> Result<(), RecJob> {
    if repeatable {
        writer.give(job)
    } else {
        writer.offer(job)
    }
}

impl FlightSink for RecordingSink {
    fn intent(&mut self, core: &mut SinkContext<'_>, intent: &Intent) {
        match intent {
            Intent::StartRecording => self.start(core, None),
            Intent::StopRecording => self.stop(core, None),
            other => {
                if let Some(a) = self.active.as_mut().filter(|a| a.opened) {
                    a.pending.push(Line::Intent {
                        t: core.now(),
                        intent: format!("{other:?}"),
                    });
                }
            }
        }
    }

    fn tick(&mut self, core: &mut SinkContext<'_>, snapshot: &Snapshot) {
        self.follow(core);
        self.record(core, snapshot);
        if !self.closing.is_empty() {
            self.reap(core, Duration::ZERO);
        }
    }

    fn finish(&mut self, core: &mut SinkContext<'_>) {
        self.follow(core);
        self.stop(core, None);
        self.reap(core, OPEN_WAIT);
    }
}
