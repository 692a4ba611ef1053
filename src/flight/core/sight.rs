//! The sight: what vision last saw and how it scores (and the view the search scores,
//! de-tilted for a body-mounted camera), the frames offered and answered, whether the
//! newest one was level, and the number of subjects with its debounce.

use super::config::CoreConfig;
use crate::compose::{score, Layout, Score, Style};
use crate::drone::Frame;
use crate::flight::detilt::Detilt;
use std::collections::VecDeque;

/// A body-mounted camera's frame taken with the body pitched or rolled more than this,
/// degrees, is not level: the search still uses it, but the photo is never one of them.
const LEVEL_DEG: f64 = 3.0;
/// Seconds a new number of subjects must hold before it counts as the subjects changing.
const COUNT_CHANGE_AFTER_S: f64 = 0.5;
/// Frames offered to vision whose tilt is remembered until their answer comes.
const TILTS_KEPT: usize = 16;

/// What the core has seen.
#[derive(Debug, Clone)]
pub(super) struct Sight {
    layout: Option<Layout>,
    score: Score,
    /// The newest observation as the search sees it: de-tilted for a body-mounted
    /// camera (`search.detilt`), else None (the same as `layout` and `score`).
    search_view: Option<(Layout, Score)>,
    /// The frame of the newest observation.
    frame: Option<Frame>,
    /// The newest frame offered to vision.
    latest_frame: Option<Frame>,
    /// Frames offered to vision, and the body's pitch and roll when each was taken.
    tilts: VecDeque<(u64, [f64; 2])>,
    /// The newest observation was made on a level frame.
    level: bool,
    /// New frames go to vision; off once a bench flight's search has ended.
    looking: bool,
    subject_count: usize,
    /// Seconds the newest subject count has held.
    count_held_s: f64,
    /// The subject count the search knows: a new one replaces it once it has held for
    /// `COUNT_CHANGE_AFTER_S`.
    settled_count: usize,
    no_subject_for: f64,
}

/// What a tick's observation did to the subject count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Counted {
    /// Subjects came into view where there were none: how many.
    pub(super) found: Option<usize>,
    /// The number of subjects changed, and the change has held.
    pub(super) changed: bool,
}

impl Default for Sight {
    fn default() -> Sight {
        Sight {
            layout: None,
            score: Score::default(),
            search_view: None,
            frame: None,
            latest_frame: None,
            tilts: VecDeque::new(),
            level: true,
            looking: true,
            subject_count: 0,
            count_held_s: 0.0,
            settled_count: 0,
            no_subject_for: 0.0,
        }
    }
}

impl Sight {
    pub(super) fn looking(&self) -> bool {
        self.looking
    }

    /// Stops offering frames to vision, for good.
    pub(super) fn stop_looking(&mut self) {
        self.looking = false;
    }

    /// `frame` is offered to vision, taken with the body tilted by `tilt`.
    pub(super) fn offered(&mut self, frame: Frame, tilt: [f64; 2]) {
        if self.tilts.len() == TILTS_KEPT {
            self.tilts.pop_front();
        }
        self.tilts.push_back((frame.index, tilt));
        self.latest_frame = Some(frame);
    }

    /// How frame `index` was tilted when it was offered (level if it is not known).
    pub(super) fn tilt_of(&self, index: u64) -> [f64; 2] {
        self.tilts
            .iter()
            .find(|(i, _)| *i == index)
            .map_or([0.0; 2], |(_, t)| *t)
    }

    /// Vision answered on `frame` (with a layout or an error).
    pub(super) fn answered(&mut self, frame: Frame) {
        self.frame = Some(frame);
    }

    /// Takes a new observation made with the body tilted by `tilt`: the layout and score
    /// the frame shows, and the view the search scores.
    pub(super) fn observed(
        &mut self,
        layout: Layout,
        tilt: [f64; 2],
        style: &Style,
        cfg: &CoreConfig,
    ) {
        self.level = tilt.iter().all(|a| a.abs() <= LEVEL_DEG);
        self.score = score(&layout, style);
        self.search_view = (cfg.search.detilt && tilt != [0.0; 2]).then(|| {
            let level = Detilt::new(&cfg.camera, tilt[0], tilt[1]).layout(&layout);
            let s = score(&level, style);
            (level, s)
        });
        self.layout = Some(layout);
    }

    /// Counts the subjects after a tick (`fresh`: a new observation came, `dt` seconds
    /// after the last tick). A new number of subjects is a change once it has held for
    /// a while: a face the cascade loses or doubles for a frame is not the group changing.
    pub(super) fn count(&mut self, fresh: bool, dt: f64) -> Counted {
        let count = self.layout.as_ref().map_or(0, |l| l.subjects.len());
        let mut found = None;
        if fresh {
            if count > 0 && self.subject_count == 0 {
                found = Some(count);
            }
            self.no_subject_for = if count == 0 {
                self.no_subject_for + dt
            } else {
                0.0
            };
            self.count_held_s = if count == self.subject_count {
                self.count_held_s + dt
            } else {
                0.0
            };
            self.subject_count = count;
        }
        let changed = fresh
            && count > 0
            && self.settled_count > 0
            && count != self.settled_count
            && self.count_held_s >= COUNT_CHANGE_AFTER_S;
        if fresh && count > 0 && (self.settled_count == 0 || changed) {
            self.settled_count = count;
        }
        Counted { found, changed }
    }

    pub(super) fn layout(&self) -> Option<&Layout> {
        self.layout.as_ref()
    }

    pub(super) fn score(&self) -> Score {
        self.score
    }

    /// The view the search scores: de-tilted, or the one the frame shows.
    pub(super) fn search_view(&self) -> (Option<&Layout>, Score) {
        match &self.search_view {
            Some((layout, score)) => (Some(layout), *score),
            None => (self.layout.as_ref(), self.score),
        }
    }

    /// The frame of the newest observation.
    pub(super) fn frame(&self) -> Option<&Frame> {
        self.frame.as_ref()
    }

    /// The newest frame offered to vision.
    pub(super) fn latest_frame(&self) -> Option<&Frame> {
        self.latest_frame.as_ref()
    }

    pub(super) fn level(&self) -> bool {
        self.level
    }

    pub(super) fn subjects(&self) -> usize {
        self.subject_count
    }

    pub(super) fn no_subject_for(&self) -> f64 {
        self.no_subject_for
    }
}
