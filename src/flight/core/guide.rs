//! What the map and the coaching show: the subjects of the newest frame placed on the
//! ground, and, while the operator flies by hand with coaching on, the servo's advice.
//! Nothing here flies: the advice goes into the Snapshot and nowhere else.

use crate::finder::coach::{place, Advice, Coach};
use crate::finder::View;
use std::sync::Arc;

/// The map's subjects and the coaching, kept between frames.
#[derive(Default)]
pub(super) struct Guide {
    /// The planner, while coaching is on.
    coach: Option<Coach>,
    /// The newest advice, while coaching is on and the operator flies.
    advice: Option<Arc<Advice>>,
    /// The newest frame's subjects on the ground, (east, north) m.
    placed: Arc<[[f64; 2]]>,
}

impl Guide {
    /// Whether coaching is on.
    pub(super) fn coaching(&self) -> bool {
        self.coach.is_some()
    }

    /// Turns coaching on or off; whether that changed anything.
    pub(super) fn set_coaching(&mut self, on: bool) -> bool {
        if on == self.coaching() {
            return false;
        }
        self.coach = on.then(Coach::new);
        self.advice = None;
        true
    }

    /// A new frame seen: its subjects placed, and advice for it while `by_hand`.
    pub(super) fn on_frame(&mut self, view: &View, by_hand: bool) {
        if let Some(layout) = view.layout {
            self.placed = layout
                .subjects
                .iter()
                .map(|s| place(s, &view.camera, view.pose))
                .collect();
        }
        self.advice = match (&mut self.coach, by_hand) {
            (Some(coach), true) => Some(Arc::new(coach.advise(view))),
            _ => None,
        };
    }

    /// The operator no longer flies by hand (auto, landing, on the ground): no advice.
    pub(super) fn not_by_hand(&mut self) {
        self.advice = None;
    }

    /// The newest advice.
    pub(super) fn advice(&self) -> Option<Arc<Advice>> {
        self.advice.clone()
    }

    /// The newest frame's subjects on the ground.
    pub(super) fn placed(&self) -> Arc<[[f64; 2]]> {
        Arc::clone(&self.placed)
    }
}
