//! The stills of the vehicle's own camera: triggered with each photo where the link has
//! a camera, taken from the link as they come (or fail), handed to the photo sink to be
//! kept beside their photo, and what became of them told in the event log. The core
//! never waits for a still: a camera that does not answer fails its still within
//! `STILL_BUDGET_S`, and nothing else waits on it.

use super::*;
use crate::flight::capture::{StillKept, StillShot};

/// The stills asked for and not yet come, and those come for the photo sink.
#[derive(Debug, Default)]
pub(super) struct Stills {
    /// Tickets asked for, each with the style its photo was scored in.
    pending: Vec<(u32, Style)>,
    /// Stills come, not yet handed to the photo sink.
    outbox: Vec<StillShot>,
}

impl FlightCore {
    /// Asks the link's camera for a still with the photo being taken: its ticket (None
    /// without a camera, or when the link refused, which is said).
    pub(super) fn trigger_still(&mut self) -> Option<u32> {
        match self.link.trigger_still() {
            Ok(Some(ticket)) => {
                self.stills.pending.push((ticket, self.style.clone()));
                Some(ticket)
            }
            Ok(None) => None,
            Err(e) => {
                self.event(
                    EventKind::Error,
                    format!("camera still not triggered: {e}; the frame photo is kept"),
                );
                None
            }
        }
    }

    /// Takes the stills the link has come (or failed) since the last call (each tick;
    /// and the driver, waiting for them once the flight is over).
    pub fn take_stills(&mut self) {
        while let Some(r) = self.link.take_still() {
            let Some(at) = self.stills.pending.iter().position(|p| p.0 == r.ticket) else {
                continue;
            };
            let (ticket, style) = self.stills.pending.remove(at);
            match r.outcome {
                Ok(still) => self.stills.outbox.push(StillShot {
                    ticket,
                    still,
                    style,
                }),
                Err(why) => self.event(
                    EventKind::Error,
                    format!("camera still {ticket} failed: {why}; the frame photo is kept"),
                ),
            }
        }
    }

    /// Whether a still asked for has not come yet.
    pub fn stills_pending(&self) -> bool {
        !self.stills.pending.is_empty()
    }

    /// The stills come since the last call, for the photo sink.
    pub fn take_still_shots(&mut self) -> Vec<StillShot> {
        std::mem::take(&mut self.stills.outbox)
    }

    /// The photo sink refused a still (`why`).
    pub fn still_refused(&mut self, ticket: u32, why: &str) {
        self.event(
            EventKind::Error,
            format!("camera still {ticket} not kept: {why}; the frame photo is kept"),
        );
    }

    /// What became of a still the photo sink was given.
    pub fn still_outcome(&mut self, kept: StillKept) {
        match kept.outcome {
            Ok(s) => {
                let e = s.e.map_or("no score".to_string(), |e| format!("E {e:.3}"));
                self.event(
                    EventKind::Still,
                    format!(
                        "camera still {} (image {}, {} bytes): {} ({e}; the frame's E {:.3})",
                        kept.ticket,
                        s.image_index,
                        s.bytes,
                        s.path.display(),
                        s.frame_e
                    ),
                );
            }
            Err(why) => self.still_refused(kept.ticket, &why.to_string()),
        }
    }
}
