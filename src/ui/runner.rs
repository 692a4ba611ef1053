//! The one terminal runner that the live ground station and the replay share. It starts
//! the signal watcher, the terminal guard, the key thread, ratatui's `Terminal` and the
//! preview's encoder, and runs the loop: it takes the keys and signals, lets the screen
//! take a turn of its own, asks the encoder for a preview when the frame, the mode or the
//! panel's size changed, and redraws at most every `FRAME_INTERVAL` and only when
//! something changed. A `Screen` says what a key, a signal and a turn do, what its
//! preview is made of, what to draw and when to stop.
//!
//! The terminal is restored however the loop ends. When it went away (SIGHUP, its input
//! ended, a draw failed) the screen hears of it first (`Screen::lost`), and ratatui's
//! `Terminal` is forgotten, not dropped (see `terminal::release`).

use super::input::{self, UiEvent};
use super::preview::{Encoder, Painter, PreviewMode, Rendered, Request};
use super::{terminal, UiError, FRAME_INTERVAL};
use crate::flight::live::FlightHandle;
use crossterm::event::KeyEvent;
use ratatui::backend::CrosstermBackend;
use ratatui::layout::Rect;
use ratatui::{Frame, Terminal};
use std::io::Stdout;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// What a screen run by the runner does. Each method that returns `bool` says whether
/// what the screen shows changed (and so must be redrawn).
pub(crate) trait Screen {
    /// How the screen ended.
    type Ending: std::fmt::Debug;
    /// A key press (after this turn's `tick`).
    fn key(&mut self, key: &KeyEvent) -> bool;
    /// SIGTERM or SIGINT (its name).
    fn terminate(&mut self, signal: &'static str) -> bool;
    /// One turn of the screen's own state, once every turn of the loop, before the keys
    /// and signals that came during the wait.
    fn tick(&mut self) -> bool;
    /// The preview the screen would show in a panel of `cols` x `rows` cells, if any.
    fn preview(&self, cols: u16, rows: u16) -> Option<Request>;
    /// The shortest time between the previews of two frames (a new size or mode is
    /// asked for at once).
    fn preview_period(&self) -> Duration;
    /// Draws the screen with the newest finished preview; the preview panel's area.
    fn draw(&self, f: &mut Frame, rendered: Option<&Rendered>) -> Option<Rect>;
    /// Whether to stop now, and how (looked at after every turn's draw).
    fn stop(&mut self) -> Option<Result<Self::Ending, UiError>>;
    /// The terminal went away: how the screen ends. Called before the terminal is let go.
    fn lost(&mut self) -> Self::Ending;
}

/// What a preview request is for: (frame, mode, cols, rows).
type PreviewKey = (u64, PreviewMode, u16, u16);

/// When to ask for a preview: when its frame, mode or size changed, a new frame no
/// sooner than a period after the last request, a new mode or size at once.
#[derive(Debug, Default)]
struct PreviewPace {
    last: Option<PreviewKey>,
    next: Option<Instant>,
}

impl PreviewPace {
    /// Whether to ask for `key` now; if so, it is taken as asked for.
    fn ask(&mut self, key: PreviewKey, now: Instant, period: Duration) -> bool {
        let resized = self
            .last
            .is_some_and(|k| (k.1, k.2, k.3) != (key.1, key.2, key.3));
        let due = self.next.is_none_or(|at| now >= at);
        if (due || resized) && self.last != Some(key) {
            self.last = Some(key);
            self.next = Some(now + period);
            return true;
        }
        false
    }
}

/// The terminal, the inputs and the encoder of one screen, and the loop's own state.
struct Runner {
    term: Terminal<CrosstermBackend<Stdout>>,
    events: Receiver<UiEvent>,
    encoder: Encoder,
    rendered: Option<Rendered>,
    preview_area: Option<Rect>,
    pace: PreviewPace,
    last_draw: Instant,
    dirty: bool,
}

/// Why the loop ended.
enum Exit<E> {
    /// The screen stopped.
    Stopped(Result<E, UiError>),
    /// The terminal went away.
    Lost,
}

/// Runs `screen` on the terminal until it stops or the terminal goes away. With a
/// flight, the signal watcher tells its core of SIGHUP and SIGTERM directly.
pub(crate) fn run<S: Screen>(
    screen: &mut S,
    painter: Painter,
    flight: Option<FlightHandle>,
) -> Result<S::Ending, UiError> {
    let (tx, events) = mpsc::channel();
    input::spawn_signals(tx.clone(), flight).map_err(UiError::Signals)?;
    let encoder = Encoder::spawn(painter);
    let guard = terminal::TerminalGuard::enter().map_err(UiError::Terminal)?;
    input::spawn_keys(tx).map_err(UiError::Keys)?;
    let term =
        Terminal::new(CrosstermBackend::new(std::io::stdout())).map_err(UiError::Terminal)?;
    let now = Instant::now();
    let mut runner = Runner {
        term,
        events,
        encoder,
        rendered: None,
        preview_area: None,
        pace: PreviewPace::default(),
        last_draw: now - FRAME_INTERVAL,
        dirty: true,
    };
    let exit = runner.run(screen);
    let lost = matches!(exit, Exit::Lost);
    let ending = match exit {
        // Nothing more can be drawn: the screen says so (to the flight) first.
        Exit::Lost => Ok(screen.lost()),
        Exit::Stopped(ending) => ending,
    };
    if let Ok(ending) = &ending {
        tracing::info!(?ending, "the screen ends");
    }
    terminal::release(runner.term, lost);
    drop(guard);
    ending
}

impl Runner {
    /// The loop.
    fn run<S: Screen>(&mut self, screen: &mut S) -> Exit<S::Ending> {
        loop {
            if self.take_events(screen).is_err() {
                return Exit::Lost;
            }
            if let Some(r) = self.encoder.take() {
                self.rendered = Some(r);
                self.dirty = true;
            }
            let now = Instant::now();
            self.ask_for_preview(screen, now);
            if self.dirty && now >= self.last_draw + FRAME_INTERVAL {
                let (mut area, rendered) = (None, self.rendered.as_ref());
                if let Err(e) = self.term.draw(|f| area = screen.draw(f, rendered)) {
                    tracing::warn!("cannot draw on the terminal: {e}");
                    return Exit::Lost;
                }
                self.preview_area = area;
                self.last_draw = now;
                self.dirty = false;
            }
            if let Some(ending) = screen.stop() {
                return Exit::Stopped(ending);
            }
        }
    }

    /// Waits for the next key or signal, until the next draw is due when something waits
    /// to be drawn, else one frame interval; lets the screen take its turn; then takes
    /// every key and signal that came. The turn comes first so that a key acts on what
    /// the screen knows now (the newest snapshot), not on what it knew before the wait.
    /// `Err`: the terminal went away.
    fn take_events<S: Screen>(&mut self, screen: &mut S) -> Result<(), TerminalGone> {
        let wait = if self.dirty {
            (self.last_draw + FRAME_INTERVAL).saturating_duration_since(Instant::now())
        } else {
            FRAME_INTERVAL
        };
        let mut next = match self.events.recv_timeout(wait.max(Duration::from_millis(1))) {
            Ok(ev) => Some(ev),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => return Err(TerminalGone),
        };
        self.dirty |= screen.tick();
        while let Some(ev) = next {
            match ev {
                UiEvent::Key(k) => self.dirty |= screen.key(&k),
                UiEvent::Resize => {
                    // The old preview is the old size: drop it, and ask again.
                    self.dirty = true;
                    self.rendered = None;
                    let _ = self.term.autoresize();
                }
                UiEvent::InputEnded(_) | UiEvent::HangUp => return Err(TerminalGone),
                UiEvent::Terminate(name) => self.dirty |= screen.terminate(name),
            }
            next = self.events.try_recv().ok();
        }
        Ok(())
    }

    /// Asks the encoder for the screen's preview in the panel drawn last, at the pace of
    /// `PreviewPace`.
    fn ask_for_preview<S: Screen>(&mut self, screen: &S, now: Instant) {
        let Some(area) = self.preview_area else {
            return;
        };
        let Some(req) = screen.preview(area.width, area.height) else {
            return;
        };
        let key = (req.frame.0, req.mode, area.width, area.height);
        if self.pace.ask(key, now, screen.preview_period()) {
            self.encoder.request(req);
        }
    }
}

/// The terminal went away (SIGHUP, its input ended, the key channel closed).
struct TerminalGone;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_preview_is_asked_for_once_a_frame_at_the_pace_and_at_once_for_a_new_size() {
        let mut pace = PreviewPace::default();
        let (t0, period) = (Instant::now(), Duration::from_millis(100));
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let ascii = PreviewMode::Ascii;
        assert!(pace.ask((1, ascii, 80, 20), at(0), period), "the first");
        assert!(
            !pace.ask((1, ascii, 80, 20), at(200), period),
            "the same again"
        );
        assert!(
            !pace.ask((2, ascii, 80, 20), at(50), period),
            "a new frame too soon"
        );
        assert!(
            pace.ask((2, ascii, 80, 20), at(100), period),
            "a new frame on time"
        );
        // A resize, or another mode, is asked for at once, and starts the period again.
        assert!(pace.ask((2, ascii, 100, 30), at(110), period), "a new size");
        let halfblocks = PreviewMode::Halfblocks;
        assert!(
            pace.ask((2, halfblocks, 100, 30), at(120), period),
            "a new mode"
        );
        assert!(!pace.ask((3, halfblocks, 100, 30), at(180), period));
        assert!(pace.ask((3, halfblocks, 100, 30), at(220), period));
        // With no period (the replay), every new frame goes at once, each only once.
        let mut pace = PreviewPace::default();
        for frame in 1..5 {
            assert!(pace.ask((frame, ascii, 80, 20), at(0), Duration::ZERO));
            assert!(!pace.ask((frame, ascii, 80, 20), at(0), Duration::ZERO));
        }
    }
}
