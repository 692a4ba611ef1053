//! The terminal ground station (ratatui + crossterm): a view of the flight core's
//! Snapshots that sends Intents and nothing else. Nothing that flies lives here.
//!
//! One loop takes one channel of keys and signals (`input.rs`, each read on its own
//! thread), looks at the snapshots and finished previews, beats the operator heartbeat,
//! and redraws at most every 33 ms and only when something changed. The preview is
//! scaled and encoded on its own thread. The terminal is restored on quit, error,
//! panic, SIGTERM and SIGHUP. A hangup (SIGHUP, or the terminal's input ending) tells
//! the flight core the operator is lost; so does a heartbeat that stops.
//!
//! Imports: drone, compose, config, vision, flight, record.

pub mod app;
pub mod decode;
pub mod graphics;
pub mod input;
pub mod keymap;
pub mod preview;
pub mod replay;
pub mod review;
pub mod styles;
pub mod terminal;
pub mod track;
pub mod view;
pub mod widgets;

use crate::compose::Style;
use crate::flight::events::EventReader;
use crate::flight::live::LiveFlight;
use crate::flight::operator::Heartbeat;
use crate::flight::{Event, Intent, Snapshot};
use app::App;
use input::UiEvent;
use keymap::KeyMap;
use preview::{Encoder, Painter, PreviewMode};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use styles::Palette;

/// Shortest time between two redraws.
pub(crate) const FRAME_INTERVAL: Duration = Duration::from_millis(33);

/// Everything the ground station is started with.
pub struct UiSetup {
    /// The flight.
    pub live: LiveFlight,
    /// The key table.
    pub keys: KeyMap,
    /// Colours.
    pub palette: Palette,
    /// How previews are drawn.
    pub painter: Painter,
    /// The modes `p` cycles through, the first one active.
    pub preview_modes: Vec<PreviewMode>,
    /// Preview frames per second.
    pub preview_rate_hz: f64,
    /// How far one key press moves its axis.
    pub press_stick: f64,
    /// Beaten by the UI loop; the flight core takes its silence as the operator lost.
    pub heartbeat: Heartbeat,
    /// The styles keys 1 to 4 choose.
    pub styles: Vec<Style>,
    /// The photo folder, which the photo review lists.
    pub photos_dir: std::path::PathBuf,
}

/// How the ground station ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// The operator quit (on the ground, or after landing).
    Quit,
    /// SIGTERM: landed, then quit.
    Terminated,
    /// The terminal went away (SIGHUP, or input failed): the drone hovered, then landed.
    OperatorLost,
    /// Ending, the drone did not confirm its landing within the give-up time.
    GaveUp,
}

/// Why a screen could not run.
#[derive(Debug, thiserror::Error)]
pub enum UiError {
    /// SIGHUP, SIGTERM and the rest cannot be watched.
    #[error("cannot watch signals: {0}")]
    Signals(std::io::Error),
    /// The terminal cannot be set up or drawn on.
    #[error("terminal: {0}")]
    Terminal(std::io::Error),
    /// The terminal's keys cannot be read.
    #[error("cannot read the terminal: {0}")]
    Keys(std::io::Error),
    /// The flight core's thread is gone.
    #[error("the flight core stopped")]
    CoreStopped,
    /// A recording with nothing to show.
    #[error("{}: the recording keeps no frames to replay", .0.display())]
    NoFrames(std::path::PathBuf),
    /// Vision could not start (the cascade, OpenCV).
    #[error("vision: {0}")]
    Vision(#[from] crate::vision::VisionError),
}

/// Runs the ground station until the operator quits (the drone on the ground), the
/// terminal goes away, or SIGTERM.
pub fn run(setup: UiSetup) -> Result<Ending, UiError> {
    let UiSetup {
        live,
        keys,
        palette,
        painter,
        preview_modes,
        preview_rate_hz,
        press_stick,
        heartbeat,
        styles,
        photos_dir,
    } = setup;
    let (tx, events) = mpsc::channel();
    input::spawn_signals(tx.clone(), Some(live.handle())).map_err(UiError::Signals)?;
    let mut snapshots = live.snapshots();
    let mut log = live.events();
    let shared = Arc::clone(&snapshots.borrow_and_update());
    let first = on_screen(&shared, Vec::new(), &mut log);
    let mut app = App::new(keys, first, preview_modes);
    app.press_stick = press_stick;
    app.styles = styles;
    app.photos_dir = photos_dir;
    app.theme = palette.theme.name.clone();
    let encoder = Encoder::spawn(painter);
    let guard = terminal::TerminalGuard::enter().map_err(UiError::Terminal)?;
    input::spawn_keys(tx).map_err(UiError::Keys)?;
    let mut term =
        Terminal::new(CrosstermBackend::new(std::io::stdout())).map_err(UiError::Terminal)?;
    let preview_period = Duration::from_secs_f64(1.0 / preview_rate_hz.clamp(0.5, 30.0));
    let mut rendered = None;
    let mut preview_area: Option<ratatui::layout::Rect> = None;
    let mut last_requested: Option<(u64, preview::PreviewMode, u16, u16)> = None;
    let mut next_preview = Instant::now();
    let mut last_draw = Instant::now() - FRAME_INTERVAL;
    let mut dirty = true;
    let mut terminated = false;
    let ending = 'ui: loop {
        heartbeat.beat();
        // Wake for the next draw when something waits to be drawn, else at the frame
        // rate anyway to look at the snapshots.
        let wait = if dirty {
            (last_draw + FRAME_INTERVAL).saturating_duration_since(Instant::now())
        } else {
            FRAME_INTERVAL
        };
        let mut next = match events.recv_timeout(wait.max(Duration::from_millis(1))) {
            Ok(ev) => Some(ev),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break 'ui Ending::OperatorLost,
        };
        while let Some(ev) = next {
            match ev {
                UiEvent::Key(k) => {
                    for intent in app.on_key(&k) {
                        live.send(intent);
                    }
                    dirty = true;
                }
                UiEvent::Resize => {
                    dirty = true;
                    rendered = None;
                    let _ = term.autoresize();
                }
                UiEvent::InputEnded(_) | UiEvent::HangUp => break 'ui Ending::OperatorLost,
                UiEvent::Terminate(name) => {
                    // The signal watcher has told the core already.
                    if !terminated {
                        terminated = true;
                        app.dialog = None;
                        if app.snap.mode.airborne() {
                            app.quit_after_landing = true;
                            app.notice = Some(format!("{name}: landing, then quitting"));
                        } else {
                            app.quit = true;
                        }
                        dirty = true;
                    }
                }
            }
            next = events.try_recv().ok();
        }
        if snapshots.has_changed().unwrap_or(false) {
            let shared = Arc::clone(&snapshots.borrow_and_update());
            let kept = std::mem::take(&mut app.snap.events);
            dirty |= app.on_snapshot(on_screen(&shared, kept, &mut log));
        }
        if let Some(r) = encoder.take() {
            rendered = Some(r);
            dirty = true;
        }
        let now = Instant::now();
        if let Some(review) = &mut app.review {
            review.load();
        }
        if let Some(area) = preview_area {
            let key = app.snap.frame.as_ref().map(|f| f.0);
            let key = match &app.review {
                Some(r) => r.image().map(|_| r.frame_key()),
                None => key,
            };
            let key = key.map(|k| (k, app.preview, area.width, area.height));
            let resized = last_requested
                .zip(key)
                .is_some_and(|(k, n)| (k.1, k.2, k.3) != (n.1, n.2, n.3));
            if key.is_some() && (now >= next_preview || resized) && last_requested != key {
                if let Some(req) = app.preview_request(area.width, area.height) {
                    encoder.request(req);
                    last_requested = key;
                    next_preview = now + preview_period;
                }
            }
        }
        if dirty && now >= last_draw + FRAME_INTERVAL {
            let mut area = None;
            let drawn = term.draw(|f| {
                area = view::draw(f, &app, rendered.as_ref(), &palette);
            });
            if let Err(e) = drawn {
                tracing::warn!("cannot draw on the terminal: {e}");
                break Ending::OperatorLost;
            }
            preview_area = area;
            last_draw = now;
            dirty = false;
        }
        if app.quit {
            break if terminated {
                Ending::Terminated
            } else {
                Ending::Quit
            };
        }
        if app.quit_after_landing {
            // The flight thread ends once landed, or gives up on a silent link.
            live.request_stop();
        }
        if !live.running() {
            if app.quit_after_landing || terminated {
                break if terminated {
                    Ending::Terminated
                } else {
                    Ending::Quit
                };
            }
            drop(guard);
            return Err(UiError::CoreStopped);
        }
    };
    tracing::info!(?ending, "the screen ends");
    if ending == Ending::OperatorLost {
        // The terminal is gone: nothing more to draw. The core hovers, then lands.
        live.send(Intent::OperatorLost);
    }
    terminal::release(term, ending == Ending::OperatorLost);
    drop(guard);
    if !live.finish() {
        return Ok(Ending::GaveUp);
    }
    Ok(ending)
}

/// The Snapshot the screen shows: the flight core's shared one, with the events the
/// screen has read from the event log's stream (`kept`, then the new ones).
fn on_screen(shared: &Snapshot, mut kept: Vec<Event>, events: &mut EventReader) -> Snapshot {
    kept.extend(events.read());
    Snapshot {
        events: kept,
        ..shared.clone()
    }
}
