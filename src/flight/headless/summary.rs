//! The headless summary: a sink of every tick's Snapshot that reads the whole event log
//! from its stream, counts stick sign changes after E first passed tau, and writes the
//! trace.

use crate::flight::events::EventReader;
use crate::flight::sink::{FlightSink, SinkContext};
use crate::flight::trace::TraceLine;
use crate::flight::{Event, Intent, Mode, Snapshot};
use std::io::Write;
use std::path::PathBuf;

/// What the headless report keeps of a flight's ticks.
pub(super) struct Summary {
    tau: f64,
    trace: Option<std::io::BufWriter<std::fs::File>>,
    trace_error: Option<std::io::Error>,
    reader: EventReader,
    pub(super) events: Vec<Event>,
    tau_seen: bool,
    last_sign: [i8; 4],
    pub(super) sign_changes: [u32; 4],
}

impl Summary {
    /// A summary reading the event log through `reader`, writing the trace to `trace`.
    pub(super) fn new(
        tau: f64,
        trace: Option<&PathBuf>,
        reader: EventReader,
    ) -> std::io::Result<Summary> {
        Ok(Summary {
            tau,
            trace: match trace {
                Some(p) => Some(std::io::BufWriter::new(std::fs::File::create(p)?)),
                None => None,
            },
            trace_error: None,
            reader,
            events: Vec::new(),
            tau_seen: false,
            last_sign: [0; 4],
            sign_changes: [0; 4],
        })
    }

    fn write_trace(&mut self, snap: &Snapshot, events: &[Event]) -> std::io::Result<()> {
        let Some(w) = self.trace.as_mut() else {
            return Ok(());
        };
        let line = TraceLine::of(snap, events.iter().map(|e| e.kind).collect());
        serde_json::to_writer(&mut *w, &line)?;
        w.write_all(b"\n")
    }

    fn count_signs(&mut self, snap: &Snapshot) {
        self.tau_seen |= snap.score.e > self.tau;
        if !self.tau_seen {
            return;
        }
        let s = snap.stick;
        for (i, v) in [s.throttle, s.roll, s.yaw, s.pitch].into_iter().enumerate() {
            let sign = if v > 1e-6 {
                1
            } else if v < -1e-6 {
                -1
            } else {
                0
            };
            if sign != 0 && self.last_sign[i] != 0 && sign != self.last_sign[i] {
                self.sign_changes[i] += 1;
            }
            if sign != 0 {
                self.last_sign[i] = sign;
            }
        }
    }

    /// Keeps the events logged since the last call; where they begin in the kept log.
    pub(super) fn take_events(&mut self) -> usize {
        let from = self.events.len();
        self.events.extend(self.reader.read());
        from
    }

    /// The trace, flushed; the first error writing it.
    pub(super) fn close(&mut self) -> std::io::Result<()> {
        if let Some(e) = self.trace_error.take() {
            return Err(e);
        }
        match self.trace.as_mut() {
            Some(w) => w.flush(),
            None => Ok(()),
        }
    }
}

impl FlightSink for Summary {
    fn intent(&mut self, _ctx: &mut SinkContext<'_>, _intent: &Intent) {}

    fn tick(&mut self, _ctx: &mut SinkContext<'_>, snap: &Snapshot) {
        let from = self.take_events();
        if self.trace_error.is_none() {
            let events = std::mem::take(&mut self.events);
            if let Err(e) = self.write_trace(snap, &events[from..]) {
                self.trace_error = Some(e);
            }
            self.events = events;
        }
        if snap.mode == Mode::Auto {
            self.count_signs(snap);
        }
    }
}
