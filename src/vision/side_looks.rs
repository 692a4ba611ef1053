//! Side-on looks around faces, on a thread of their own.
//!
//! The profile cascade around one close face costs 35 to 55 ms on one core (measured
//! around Megamind.avi's faces, 110 to 220 px tall): more than a frame's time. With
//! `background` on, the frames' thread only asks, and takes the answer when it comes: a
//! followed face the frontal cascade missed is kept while its look is out, and a face a
//! full pass found side-on becomes a track once seen again here.

use super::faces::FaceDetector;
use super::haar::lower_priority;
use super::{PipelineConfig, VisionError};
use crate::compose::Rect;
use opencv::core::Mat;
use opencv::prelude::*;
use std::collections::VecDeque;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

/// Looks asked and not yet answered, at most: more would answer frames long gone.
const MAX_OUT: usize = 2;

/// What a look is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// The track with this id, missed by the frontal cascade.
    Track(u64),
    /// A face a full pass found on an older frame, to be seen again before it is followed.
    Candidate,
}

struct Ask {
    gray: Mat,
    face: Rect,
}

/// A look's answer: what it was for, the frame it was asked on, and the face it found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Answer {
    /// What the look was for.
    pub purpose: Purpose,
    /// The frame the look ran on.
    pub frame: u64,
    /// The side-on face nearest the one asked about, if any.
    pub found: Option<Rect>,
}

/// The side-on looks' thread.
pub(crate) struct SideLooks {
    requests: Option<Sender<Ask>>,
    results: Receiver<Result<Option<Rect>, VisionError>>,
    /// Looks out, oldest first (the thread answers in order), with the `reset`
    /// generation each was asked in.
    out: VecDeque<(Purpose, u64, u64)>,
    generation: u64,
    worker: Option<JoinHandle<()>>,
    /// Looks answered so far.
    pub calls: u64,
}

impl SideLooks {
    /// Loads its own cascades and starts the thread (nicer than the frames' thread, as
    /// the full passes' is).
    pub fn start(cfg: &PipelineConfig) -> Result<SideLooks, VisionError> {
        let mut detector = FaceDetector::new(&cfg.cascade, cfg.faces.clone())?;
        let (req_tx, req_rx) = mpsc::channel::<Ask>();
        let (res_tx, res_rx) = mpsc::channel();
        let worker = std::thread::Builder::new()
            .name("vision-side-on".into())
            .spawn(move || {
                lower_priority();
                for ask in req_rx {
                    let found = detector.profile_around(&ask.gray, ask.face);
                    if res_tx.send(found).is_err() {
                        break;
                    }
                }
            })
            .map_err(|source| VisionError::Spawn {
                thread: "side-on looks",
                source,
            })?;
        Ok(SideLooks {
            requests: Some(req_tx),
            results: res_rx,
            out: VecDeque::new(),
            generation: 0,
            worker: Some(worker),
            calls: 0,
        })
    }

    /// Asks for a side-on look near `face` on `gray` (frame number `frame`); false when
    /// too many are out already (ask again on a later frame).
    pub fn ask(
        &mut self,
        gray: &Mat,
        face: Rect,
        purpose: Purpose,
        frame: u64,
    ) -> Result<bool, VisionError> {
        if self.out.len() >= MAX_OUT {
            return Ok(false);
        }
        let Some(tx) = &self.requests else {
            return Ok(false);
        };
        let ask = Ask {
            gray: gray.try_clone()?,
            face,
        };
        if tx.send(ask).is_err() {
            return Ok(false);
        }
        self.out.push_back((purpose, frame, self.generation));
        Ok(true)
    }

    /// The frame a look for `purpose` was asked on, while it is out.
    pub fn out_since(&self, purpose: Purpose) -> Option<u64> {
        self.out
            .iter()
            .find(|(p, _, g)| *p == purpose && *g == self.generation)
            .map(|(_, frame, _)| *frame)
    }

    /// The answers that have come in since the last call, oldest first (answers to looks
    /// asked before a `forget` are dropped).
    pub fn answers(&mut self) -> Result<Vec<Answer>, VisionError> {
        let mut answers = Vec::new();
        while let Ok(found) = self.results.try_recv() {
            let Some((purpose, frame, generation)) = self.out.pop_front() else {
                break;
            };
            self.calls += 1;
            let found = found.map_err(|e| VisionError::Thread {
                thread: "side-on looks",
                source: Box::new(e),
            })?;
            if generation == self.generation {
                answers.push(Answer {
                    purpose,
                    frame,
                    found,
                });
            }
        }
        Ok(answers)
    }

    /// Drops the answers to every look out now (the footage changed).
    pub fn forget(&mut self) {
        self.generation += 1;
    }
}

impl Drop for SideLooks {
    fn drop(&mut self) {
        self.requests.take();
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}
