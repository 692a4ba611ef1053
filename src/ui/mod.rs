//! The terminal ground station (ratatui + crossterm): a view of the flight core's
//! Snapshots that sends Intents and nothing else. Nothing that flies lives here.
//!
//! One loop takes keys, signals, snapshots and finished previews, and redraws at most
//! every 33 ms and only when something changed. The preview is scaled and encoded on
//! its own thread. The terminal is restored on quit, error, panic, SIGTERM and SIGHUP;
//! on SIGHUP (the SSH link dropped) the flight core is told the operator is lost.

pub mod app;
pub mod keymap;
pub mod preview;
pub mod replay;
pub mod styles;
pub mod terminal;
pub mod view;
pub mod widgets;

use crate::flight::live::LiveFlight;
use crate::flight::Intent;
use app::App;
use crossterm::event::{self, Event};
use keymap::KeyMap;
use preview::{Encoder, Painter, PreviewMode, Request};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use styles::Palette;

/// Shortest time between two redraws.
pub const FRAME_INTERVAL: Duration = Duration::from_millis(33);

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
    /// Ending, the drone never confirmed its landing and its link stayed silent.
    GaveUp,
}

/// Whether a style centres its subject (the preview's target is the centre).
pub fn centred_style(name: &str) -> bool {
    matches!(name, "single-center" | "validation")
}

struct Signals {
    hup: Arc<AtomicBool>,
    term: Arc<AtomicBool>,
}

impl Signals {
    fn register() -> std::io::Result<Signals> {
        let s = Signals {
            hup: Arc::new(AtomicBool::new(false)),
            term: Arc::new(AtomicBool::new(false)),
        };
        signal_hook::flag::register(signal_hook::consts::SIGHUP, s.hup.clone())?;
        signal_hook::flag::register(signal_hook::consts::SIGTERM, s.term.clone())?;
        Ok(s)
    }
}

/// Runs the ground station until the operator quits (the drone on the ground), the
/// terminal goes away, or SIGTERM.
pub fn run(setup: UiSetup) -> Result<Ending, String> {
    let signals = Signals::register().map_err(|e| format!("cannot watch signals: {e}"))?;
    let UiSetup {
        live,
        keys,
        palette,
        painter,
        preview_modes,
        preview_rate_hz,
        press_stick,
    } = setup;
    let mut snapshots = live.snapshots();
    let first = snapshots.borrow_and_update().clone();
    let mut app = App::new(keys, first, preview_modes);
    app.press_stick = press_stick;
    app.theme = palette.theme.name.clone();
    let encoder = Encoder::spawn(painter);
    let guard = terminal::TerminalGuard::enter().map_err(|e| format!("terminal: {e}"))?;
    let mut term = Terminal::new(CrosstermBackend::new(std::io::stdout()))
        .map_err(|e| format!("terminal: {e}"))?;
    let preview_period = Duration::from_secs_f64(1.0 / preview_rate_hz.clamp(0.5, 30.0));
    let mut rendered = None;
    let mut preview_area: Option<ratatui::layout::Rect> = None;
    let mut last_requested: Option<(u64, preview::PreviewMode, u16, u16)> = None;
    let mut next_preview = Instant::now();
    let mut last_draw = Instant::now() - FRAME_INTERVAL;
    let mut dirty = true;
    let mut terminated = false;
    let ending = loop {
        if signals.hup.load(Ordering::SeqCst) {
            break Ending::OperatorLost;
        }
        if signals.term.load(Ordering::SeqCst) && !terminated {
            terminated = true;
            app.dialog = None;
            if app.snap.mode.airborne() {
                app.quit_after_landing = true;
                app.notice = Some("SIGTERM: landing, then quitting".into());
                live.send(Intent::Land);
                live.request_stop();
            } else {
                app.quit = true;
            }
        }
        let wait = (last_draw + FRAME_INTERVAL).saturating_duration_since(Instant::now());
        match event::poll(wait.max(Duration::from_millis(1))) {
            Ok(true) => match event::read() {
                Ok(Event::Key(k)) => {
                    for intent in app.on_key(&k) {
                        live.send(intent);
                    }
                    dirty = true;
                }
                Ok(Event::Resize(..)) => {
                    dirty = true;
                    rendered = None;
                    let _ = term.autoresize();
                }
                Ok(_) => {}
                Err(_) => break Ending::OperatorLost,
            },
            Ok(false) => {}
            Err(_) => break Ending::OperatorLost,
        }
        if snapshots.has_changed().unwrap_or(false) {
            let snap = snapshots.borrow_and_update().clone();
            dirty |= app.on_snapshot(snap);
        }
        if let Some(r) = encoder.take() {
            rendered = Some(r);
            dirty = true;
        }
        let now = Instant::now();
        if let (Some(area), Some(frame)) = (preview_area, app.snap.frame.as_ref()) {
            let key = (frame.0, app.preview, area.width, area.height);
            let resized = last_requested.is_some_and(|k| (k.1, k.2, k.3) != (key.1, key.2, key.3));
            if (now >= next_preview || resized) && last_requested != Some(key) {
                encoder.request(Request {
                    frame: frame.clone(),
                    layout: app.snap.layout.clone(),
                    centred: centred_style(&app.snap.style),
                    mode: app.preview,
                    cols: area.width,
                    rows: area.height,
                });
                last_requested = Some(key);
                next_preview = now + preview_period;
            }
        }
        if dirty && now >= last_draw + FRAME_INTERVAL {
            let mut area = None;
            let drawn = term.draw(|f| {
                area = view::draw(f, &app, rendered.as_ref(), &palette);
            });
            if drawn.is_err() {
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
            if app.quit_after_landing {
                break if terminated {
                    Ending::Terminated
                } else {
                    Ending::Quit
                };
            }
            drop(guard);
            return Err("the flight core stopped".into());
        }
    };
    if ending == Ending::OperatorLost {
        // The terminal is gone: nothing more to draw. The core hovers, then lands.
        live.send(Intent::OperatorLost);
    }
    drop(term);
    drop(guard);
    if !live.finish() {
        return Ok(Ending::GaveUp);
    }
    Ok(ending)
}
