//! The recorder as a sink of the drivers: the live flight's recording, started and
//! stopped by the operator, and a headless flight's, kept from start to end.

use super::format::Header;
use super::writer::Recorder;
use crate::drone::clock;
use crate::flight::sink::FlightSink;
use crate::flight::{FlightCore, Intent, Snapshot};
use std::path::PathBuf;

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

/// The live flight's recording: started and stopped by the operator's intents (or at
/// once, when the plan names one), fed every intent and Snapshot while it runs.
pub struct LiveRecording {
    plan: Option<RecordPlan>,
    rec: Option<Recorder>,
}

impl LiveRecording {
    /// A recording to the plan's folder, started at once when the plan names one.
    pub fn new(plan: Option<RecordPlan>, core: &mut FlightCore) -> LiveRecording {
        let first = plan.as_ref().and_then(|p| p.start.clone());
        let mut recording = LiveRecording { plan, rec: None };
        if let Some(name) = first {
            recording.start(core, Some(name));
        }
        recording
    }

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
}

impl FlightSink for LiveRecording {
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

    fn tick(&mut self, core: &mut FlightCore, snapshot: &Snapshot) {
        let Some(r) = self.rec.as_mut() else { return };
        r.snapshot(snapshot);
        if let Some(why) = r.stopped.clone() {
            core.report_error(&why);
            self.stop(core);
        }
    }

    fn finish(&mut self, core: &mut FlightCore) {
        self.stop(core);
    }
}

impl FlightSink for Recorder {
    fn intent(&mut self, core: &mut FlightCore, intent: &Intent) {
        Recorder::intent(self, core.now(), intent);
    }

    fn tick(&mut self, _core: &mut FlightCore, snapshot: &Snapshot) {
        self.snapshot(snapshot);
    }
}
