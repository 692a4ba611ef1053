//! The live ground station as a screen of the shared runner (`runner.rs`): keys become
//! Intents for the flight core, every turn beats the operator heartbeat and looks at the
//! newest snapshot, SIGTERM lands and then quits, and a terminal that went away tells
//! the core the operator is lost.

use super::app::App;
use super::preview::{Rendered, Request};
use super::runner::Screen;
use super::styles::Palette;
use super::{view, Ending, UiError};
use crate::flight::events::EventReader;
use crate::flight::live::LiveFlight;
use crate::flight::operator::Heartbeat;
use crate::flight::{Event, Intent, Snapshot};
use crossterm::event::KeyEvent;
use ratatui::layout::Rect;
use ratatui::Frame;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::watch;

/// The live screen's state.
pub(crate) struct LiveScreen {
    live: LiveFlight,
    app: App,
    palette: Palette,
    heartbeat: Heartbeat,
    preview_period: Duration,
    snapshots: watch::Receiver<Arc<Snapshot>>,
    feed: EventFeed,
    terminated: bool,
}

impl LiveScreen {
    /// The screen of `live`, its first snapshot given to `make_app`.
    pub fn new(
        live: LiveFlight,
        palette: Palette,
        heartbeat: Heartbeat,
        preview_period: Duration,
        make_app: impl FnOnce(Snapshot) -> App,
    ) -> LiveScreen {
        let mut snapshots = live.snapshots();
        let mut feed = EventFeed {
            log: live.events(),
            ahead: Vec::new(),
            taken: 0,
        };
        let shared = Arc::clone(&snapshots.borrow_and_update());
        let app = make_app(feed.onto(&shared, Vec::new()));
        LiveScreen {
            live,
            app,
            palette,
            heartbeat,
            preview_period,
            snapshots,
            feed,
            terminated: false,
        }
    }

    /// The flight, for its caller to finish once the screen has ended.
    pub fn into_flight(self) -> LiveFlight {
        self.live
    }

    /// Quit, or Terminated after SIGTERM.
    fn quit_ending(&self) -> Ending {
        if self.terminated {
            Ending::Terminated
        } else {
            Ending::Quit
        }
    }
}

impl Screen for LiveScreen {
    type Ending = Ending;

    fn key(&mut self, key: &KeyEvent) -> bool {
        for intent in self.app.on_key(key) {
            self.live.send(intent);
        }
        true
    }

    fn terminate(&mut self, signal: &'static str) -> bool {
        // The signal watcher has told the core already.
        if self.terminated {
            return false;
        }
        self.terminated = true;
        let app = &mut self.app;
        app.dialog = None;
        if app.snap.mode.airborne() {
            app.quit_after_landing = true;
            app.notice = Some(format!("{signal}: landing, then quitting"));
        } else {
            app.quit = true;
        }
        true
    }

    fn tick(&mut self) -> bool {
        self.heartbeat.beat();
        let mut changed = false;
        if self.snapshots.has_changed().unwrap_or(false) {
            let shared = Arc::clone(&self.snapshots.borrow_and_update());
            let kept = std::mem::take(&mut self.app.snap.events);
            changed = self.app.on_snapshot(self.feed.onto(&shared, kept));
        }
        if let Some(review) = &mut self.app.review {
            review.load();
        }
        changed
    }

    fn preview(&self, cols: u16, rows: u16) -> Option<Request> {
        // The review's photo, while the review is open; else the newest video frame,
        // with the coaching's arrows while it is on.
        self.app.preview_request(cols, rows)
    }

    fn preview_period(&self) -> Duration {
        self.preview_period
    }

    fn draw(&self, f: &mut Frame, rendered: Option<&Rendered>) -> Option<Rect> {
        view::draw(f, &self.app, rendered, &self.palette)
    }

    fn stop(&mut self) -> Option<Result<Ending, UiError>> {
        if self.app.quit {
            return Some(Ok(self.quit_ending()));
        }
        if self.app.quit_after_landing {
            // The flight thread ends once landed, or gives up on a silent link.
            self.live.request_stop();
        }
        if self.live.running() {
            None
        } else if self.app.quit_after_landing || self.terminated {
            Some(Ok(self.quit_ending()))
        } else {
            Some(Err(UiError::CoreStopped))
        }
    }

    fn lost(&mut self) -> Ending {
        // The terminal is gone: nothing more to draw. The core hovers, then lands.
        self.live.send(Intent::OperatorLost);
        Ending::OperatorLost
    }
}

/// The event log's stream, as far as the snapshots have come.
struct EventFeed {
    log: EventReader,
    /// Read from the log, not yet counted by a snapshot.
    ahead: Vec<Event>,
    /// Events handed on so far.
    taken: usize,
}

impl EventFeed {
    /// The Snapshot the screen shows: the flight core's shared one, with the events the
    /// screen has read from the event log's stream (`kept`, then the new ones) up to the
    /// ones the snapshot counts. An event logged after the snapshot waits for the next,
    /// so that the screen never shows an event beside the state from before it (`landed`
    /// beside LANDING, where Q would still ask to land first).
    fn onto(&mut self, shared: &Snapshot, mut kept: Vec<Event>) -> Snapshot {
        self.ahead.extend(self.log.read());
        let due = shared.events_total.saturating_sub(self.taken);
        let due = due.min(self.ahead.len());
        kept.extend(self.ahead.drain(..due));
        self.taken += due;
        Snapshot {
            events: kept,
            ..shared.clone()
        }
    }
}
