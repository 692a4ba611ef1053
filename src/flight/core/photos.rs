//! The photos: taken and waiting for the photo sink (the outbox), saved (with the
//! flight time of each), the count of shots, whether the photo disk's stall has been
//! told, and the view of the last photo taken.

use crate::compose::{Layout, Score};
use crate::flight::capture::Capture;
use std::path::{Path, PathBuf};

/// Seconds inside one write before the photo folder's disk counts as not answering.
pub const DISK_STALL_S: f64 = 2.0;

/// The flight's photos.
#[derive(Debug, Default)]
pub(super) struct Photos {
    /// Photos taken and not yet handed to the photo sink.
    outbox: Vec<Capture>,
    /// Photos saved, with the flight time of each.
    saved: Vec<(f64, PathBuf)>,
    /// Photos taken (handed to the photo sink), saved or not.
    shots: usize,
    /// Whether the photo folder's stall has been told.
    stall_told: bool,
    /// The score and layout of the last photo taken.
    captured_view: Option<(Score, Layout)>,
}

/// A change in the photo disk's stall worth telling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Stall {
    /// Inside one write for this many seconds.
    Began(f64),
    /// It answers again.
    Ended,
}

impl Photos {
    /// A photo is taken: into the outbox.
    pub(super) fn took(&mut self, capture: Capture) {
        self.shots += 1;
        self.captured_view = Some((capture.score, capture.layout.clone()));
        self.outbox.push(capture);
    }

    /// The photos taken since the last call.
    pub(super) fn take_outbox(&mut self) -> Vec<Capture> {
        std::mem::take(&mut self.outbox)
    }

    /// A photo was saved at `path`, taken at link time `t`.
    pub(super) fn saved(&mut self, t: f64, path: PathBuf) {
        self.saved.push((t, path));
    }

    /// Photos saved so far.
    pub(super) fn saved_count(&self) -> usize {
        self.saved.len()
    }

    pub(super) fn shots(&self) -> usize {
        self.shots
    }

    pub(super) fn last_saved(&self) -> Option<&Path> {
        self.saved.last().map(|p| p.1.as_path())
    }

    pub(super) fn first_saved(&self) -> Option<&(f64, PathBuf)> {
        self.saved.first()
    }

    pub(super) fn captured_view(&self) -> Option<&(Score, Layout)> {
        self.captured_view.as_ref()
    }

    /// The photo disk has been inside one write for `secs` (None: it is not): a stall
    /// is told once when it passes `DISK_STALL_S`, and once when it ends.
    pub(super) fn disk_busy(&mut self, secs: Option<f64>) -> Option<Stall> {
        match (secs, self.stall_told) {
            (Some(s), false) if s >= DISK_STALL_S => {
                self.stall_told = true;
                Some(Stall::Began(s))
            }
            (None, true) => {
                self.stall_told = false;
                Some(Stall::Ended)
            }
            _ => None,
        }
    }
}
