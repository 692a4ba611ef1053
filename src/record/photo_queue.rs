//! The photo sink the drivers use: photos are written by a thread of their own
//! (`disk::Writer`), so that the control thread never waits on the card. A photo that
//! cannot be saved (a full or failing card) is held in memory and tried again every
//! `RETRY_EVERY` until it is saved or the flight ends; each outcome goes back to the core.
//! A repeatable run (the simulator's clock) waits for each photo's outcome instead, so
//! that a seed gives the same flight to the last event.

use super::disk::{DiskWork, Writer};
use super::photos::PhotoStore;
use super::stills::{StillFor, StillVision};
use crate::drone::StillFailure;
use crate::flight::capture::{Capture, Kept, Outcome, PhotoSink, StillKept, StillShot};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::{Duration, Instant};

/// How often a held photo is tried again.
pub(crate) const RETRY_EVERY: Duration = Duration::from_secs(2);
/// Photos waiting for the writer at most; more are refused (and the core says so).
const QUEUE: usize = 8;
/// A repeatable run waits this long for one photo's outcome before it goes on.
const REPEATABLE_WAIT: Duration = Duration::from_secs(10);

/// Stills waiting for the writer at most.
const STILL_QUEUE: usize = 4;
/// How long a still waits for its photo to be saved before it is given up.
const STILL_WAITS_FOR_PHOTO: Duration = Duration::from_secs(60);

/// Photos kept by a writer thread, and the camera's stills beside them by another (a
/// still's vision takes a while, and is not the photo disk being slow).
pub struct PhotoQueue {
    writer: Writer<Capture>,
    outcomes: Receiver<Kept>,
    stills: Writer<StillShot>,
    still_outcomes: Receiver<StillKept>,
    /// Outcomes a repeatable submit waited for, not yet taken.
    waited: Vec<Kept>,
    dir: PathBuf,
    repeatable: bool,
}

struct PhotoWork {
    store: PhotoStore,
    /// Photos not saved yet: each with its attempts so far and the last reason.
    held: Vec<(Capture, u32, String)>,
    out: Sender<Kept>,
    next_retry: Instant,
    /// Photos saved that a still was asked for with, to the still writer.
    saved_for_stills: Sender<(u32, StillFor)>,
}

/// The still writer's work: the photos stills belong to, and stills waiting for theirs.
struct StillWork {
    vision: StillVision,
    photos: Receiver<(u32, StillFor)>,
    known: Vec<(u32, StillFor)>,
    waiting: Vec<(StillShot, Instant)>,
    out: Sender<StillKept>,
}

impl StillWork {
    /// Keeps every still waiting whose photo is now saved; with `last`, says of the
    /// others that their photo never was (and of any that waited too long, always).
    fn settle(&mut self, last: bool) {
        self.known.extend(self.photos.try_iter());
        for (shot, since) in std::mem::take(&mut self.waiting) {
            let photo = self.known.iter().position(|k| k.0 == shot.ticket);
            let outcome = match photo {
                Some(i) => {
                    let (_, photo) = self.known.remove(i);
                    super::stills::keep(&mut self.vision, &photo, &shot)
                        .map_err(|e| StillFailure(e.to_string()))
                }
                None if last || since.elapsed() > STILL_WAITS_FOR_PHOTO => Err(StillFailure(
                    "the frame photo it belongs to was not saved".into(),
                )),
                None => {
                    self.waiting.push((shot, since));
                    continue;
                }
            };
            if let Err(e) = &outcome {
                tracing::warn!(ticket = shot.ticket, "still not kept: {e}");
            }
            let _ = self.out.send(StillKept {
                ticket: shot.ticket,
                outcome,
            });
        }
    }
}

impl DiskWork for StillWork {
    type Job = StillShot;

    fn take(&mut self, shot: StillShot) {
        self.waiting.push((shot, Instant::now()));
        self.settle(false);
    }

    fn idle(&mut self) {
        if !self.waiting.is_empty() {
            self.settle(false);
        }
    }

    fn finish(&mut self) {
        self.settle(true);
    }
}

impl PhotoWork {
    fn attempt(&mut self, capture: Capture, tries: u32) {
        match self.store.keep(&capture) {
            Ok(path) => {
                if let Some(ticket) = capture.still {
                    let photo = StillFor {
                        photo: path.clone(),
                        frame_e: capture.score.e,
                        frame_size: (capture.frame.image.width(), capture.frame.image.height()),
                    };
                    let _ = self.saved_for_stills.send((ticket, photo));
                }
                let _ = self.out.send(Kept {
                    capture,
                    outcome: Outcome::Saved { path, tries },
                });
            }
            Err(e) => {
                let why = e.to_string();
                tracing::warn!(tries, "photo not saved: {why}");
                if tries == 1 {
                    let _ = self.out.send(Kept {
                        capture: capture.clone(),
                        outcome: Outcome::Held { why: why.clone() },
                    });
                }
                self.held.push((capture, tries, why));
            }
        }
    }
}

impl DiskWork for PhotoWork {
    type Job = Capture;

    fn take(&mut self, capture: Capture) {
        self.attempt(capture, 1);
    }

    fn idle(&mut self) {
        if self.held.is_empty() || Instant::now() < self.next_retry {
            return;
        }
        self.next_retry = Instant::now() + RETRY_EVERY;
        for (capture, tries, _) in std::mem::take(&mut self.held) {
            self.attempt(capture, tries + 1);
        }
    }

    fn finish(&mut self) {
        for (capture, tries, _) in std::mem::take(&mut self.held) {
            self.attempt(capture, tries + 1);
        }
        for (capture, tries, why) in std::mem::take(&mut self.held) {
            let _ = self.out.send(Kept {
                capture,
                outcome: Outcome::Lost { why, tries },
            });
        }
    }
}

impl PhotoQueue {
    /// `store`'s photos written on a thread of their own; `repeatable`: each submit waits
    /// for the photo's outcome.
    pub fn start(store: PhotoStore, repeatable: bool) -> std::io::Result<PhotoQueue> {
        let dir = store.dir().to_path_buf();
        let (out, outcomes) = mpsc::channel();
        let (saved_for_stills, photos) = mpsc::channel();
        let (still_out, still_outcomes) = mpsc::channel();
        let stills = StillWork {
            vision: StillVision::new(store.still_vision().cloned()),
            photos,
            known: Vec::new(),
            waiting: Vec::new(),
            out: still_out,
        };
        let work = PhotoWork {
            store,
            held: Vec::new(),
            out,
            next_retry: Instant::now() + RETRY_EVERY,
            saved_for_stills,
        };
        Ok(PhotoQueue {
            writer: Writer::spawn("photos", QUEUE, work)?,
            outcomes,
            stills: Writer::spawn("stills", STILL_QUEUE, stills)?,
            still_outcomes,
            waited: Vec::new(),
            dir,
            repeatable,
        })
    }
}

impl PhotoSink for PhotoQueue {
    fn submit(&mut self, capture: Capture) -> Result<(), (Box<Capture>, String)> {
        let gone = |c| {
            (
                Box::new(c),
                format!(
                    "photo not taken: the writer of {} has stopped",
                    self.dir.display()
                ),
            )
        };
        if self.repeatable {
            self.writer.give(capture).map_err(gone)?;
            if let Ok(kept) = self.outcomes.recv_timeout(REPEATABLE_WAIT) {
                self.waited.push(kept);
            }
            return Ok(());
        }
        self.writer.offer(capture).map_err(|c| {
            (
                Box::new(c),
                format!(
                    "photo not taken: {QUEUE} photos are already waiting for the disk of {}",
                    self.dir.display()
                ),
            )
        })
    }

    fn outcomes(&mut self) -> Vec<Kept> {
        let mut out = std::mem::take(&mut self.waited);
        out.extend(self.outcomes.try_iter());
        out
    }

    fn busy_for(&self) -> Option<Duration> {
        self.writer.busy_for()
    }

    fn folder(&self) -> PathBuf {
        self.dir.clone()
    }

    fn close(&mut self, wait: Duration) -> Vec<Kept> {
        let start = Instant::now();
        self.writer.close(wait);
        self.stills.close(wait.saturating_sub(start.elapsed()));
        self.outcomes()
    }

    fn submit_still(&mut self, shot: StillShot) -> Result<(), (Box<StillShot>, String)> {
        self.stills.offer(shot).map_err(|s| {
            (
                Box::new(s),
                format!("{STILL_QUEUE} stills are already waiting to be kept"),
            )
        })
    }

    fn still_outcomes(&mut self) -> Vec<StillKept> {
        self.still_outcomes.try_iter().collect()
    }
}
