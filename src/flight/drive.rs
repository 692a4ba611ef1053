//! The one loop body that drives a flight core, for the ground station (`live`) and for
//! headless runs (`headless`) alike: an intent goes to every sink and then to the core;
//! a step lets link time pass, ticks the core, hands each photo it took to the photo
//! sink (and tells the core where it went), and hands the Snapshot it published to
//! every sink (shared, not copied). The callers decide only when to step and which
//! intents to give.

use super::capture::PhotoSink;
use super::sink::{FlightSink, SinkContext};
use super::{FlightCore, Intent, Snapshot};
use crate::link::LinkError;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::watch;

/// At the end of a flight, how long the photo sink may take over the photos it holds.
const PHOTOS_CLOSE_WAIT: Duration = Duration::from_secs(5);

/// A flight core and the sinks of its intents and Snapshots.
pub struct Driver<'a> {
    core: &'a mut FlightCore,
    photos: Option<&'a mut dyn PhotoSink>,
    sinks: Vec<&'a mut dyn FlightSink>,
    snapshots: watch::Receiver<Arc<Snapshot>>,
}

impl<'a> Driver<'a> {
    /// Drives `core`, keeping its photos in `photos` (None: a capture is refused with an
    /// event) and feeding `sinks` (the recorder, a headless summary).
    pub fn new(
        core: &'a mut FlightCore,
        photos: Option<&'a mut dyn PhotoSink>,
        sinks: Vec<&'a mut dyn FlightSink>,
    ) -> Driver<'a> {
        let snapshots = core.subscribe();
        Driver {
            core,
            photos,
            sinks,
            snapshots,
        }
    }

    /// Gives an intent: the sinks note it, the core takes it and publishes at once (so the
    /// screen shows an abort without waiting for the next tick).
    pub fn give(&mut self, intent: Intent) {
        tracing::info!(t = self.core.now(), ?intent, "intent");
        let mut ctx = SinkContext::of(self.core);
        for sink in self.sinks.iter_mut() {
            sink.intent(&mut ctx, &intent);
        }
        self.core.handle(intent);
        self.deliver();
        self.core.publish();
    }

    /// Stops the core handing frames to vision (`FlightCore::stop_looking`).
    pub fn stop_looking(&mut self) {
        self.core.stop_looking();
    }

    /// Hands the core's new photos to the photo sink and tells the core what became of
    /// earlier ones (and whether the photo disk is answering); whether the core has
    /// something new to show.
    fn deliver(&mut self) -> bool {
        let before = self.core.events().len();
        for capture in self.core.take_captures() {
            match self.photos.as_deref_mut() {
                Some(sink) => {
                    if let Err((_, why)) = sink.submit(capture) {
                        self.core.photo_refused(&why);
                    }
                }
                None => self.core.photo_refused("no photo folder: nothing captured"),
            }
        }
        self.deliver_stills();
        if let Some(sink) = self.photos.as_deref_mut() {
            for kept in sink.outcomes() {
                self.core.photo_outcome(kept);
            }
            let busy = sink.busy_for().map(|d| d.as_secs_f64());
            self.core.photo_disk_stalled(&sink.folder(), busy);
        }
        self.core.events().len() != before
    }

    /// Hands the camera's stills come to the photo sink, and tells the core what became
    /// of earlier ones.
    fn deliver_stills(&mut self) {
        for shot in self.core.take_still_shots() {
            let ticket = shot.ticket;
            let refused = match self.photos.as_deref_mut() {
                Some(sink) => sink.submit_still(shot).err().map(|(_, why)| why),
                None => Some("no photo folder".to_string()),
            };
            if let Some(why) = refused {
                self.core.still_refused(ticket, &why);
            }
        }
        if let Some(sink) = self.photos.as_deref_mut() {
            for kept in sink.still_outcomes() {
                self.core.still_outcome(kept);
            }
        }
    }

    /// The flight is over with stills still coming: waits for them (their link fails
    /// each within `STILL_BUDGET_S` of its trigger), then hands them to the photo sink.
    fn wait_for_stills(&mut self) {
        let until =
            std::time::Instant::now() + Duration::from_secs_f64(crate::link::STILL_BUDGET_S + 1.0);
        while self.core.stills_pending() && std::time::Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
            self.core.take_stills();
        }
        self.deliver_stills();
    }

    /// Lets `dt` seconds pass on the link, then ticks (`tick`); a link that could not
    /// let time pass is an error, and the core did not tick.
    pub fn step(&mut self, dt: f64) -> Result<Arc<Snapshot>, LinkError> {
        self.core.link_mut().advance(dt)?;
        Ok(self.tick(dt))
    }

    /// Ticks the core and returns the Snapshot it published, after the sinks saw it.
    pub fn tick(&mut self, dt: f64) -> Arc<Snapshot> {
        self.core.tick(dt);
        if self.deliver() {
            self.core.publish();
        }
        let snapshot = self.snapshot();
        let mut ctx = SinkContext::of(self.core);
        for sink in self.sinks.iter_mut() {
            sink.tick(&mut ctx, &snapshot);
        }
        snapshot
    }

    /// The newest Snapshot.
    pub fn snapshot(&self) -> Arc<Snapshot> {
        Arc::clone(&self.snapshots.borrow())
    }

    /// The flight is over: the photo sink gets `PHOTOS_CLOSE_WAIT` to give the photos it
    /// still holds a last try, and the sinks close what they hold.
    pub fn finish(&mut self) {
        self.wait_for_stills();
        if let Some(sink) = self.photos.as_deref_mut() {
            for kept in sink.close(PHOTOS_CLOSE_WAIT) {
                self.core.photo_outcome(kept);
            }
            for kept in sink.still_outcomes() {
                self.core.still_outcome(kept);
            }
        }
        self.core.publish();
        let mut ctx = SinkContext::of(self.core);
        for sink in self.sinks.iter_mut() {
            sink.finish(&mut ctx);
        }
    }

    /// The core, for what a Snapshot does not say (the link's readiness before the first
    /// tick, the failsafe settings, an error to log).
    pub fn core(&mut self) -> &mut FlightCore {
        self.core
    }
}
