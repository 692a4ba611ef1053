//! The terminal ground station (ratatui + crossterm): a view of the flight core's
//! Snapshots that sends Intents and nothing else. Nothing that flies lives here.
//!
//! One runner (`runner.rs`), shared by the live screen (`live.rs`) and the replay
//! (`replay/`), takes one channel of keys and signals (`input.rs`, each read on its own
//! thread), lets its screen take a turn (the live one looks at the snapshots and beats
//! the operator heartbeat), and redraws at most every 33 ms and only when something
//! changed. The preview is scaled and encoded on its own thread. The terminal is restored
//! on quit, error, panic, SIGTERM and SIGHUP. A hangup (SIGHUP, or the terminal's input
//! ending) tells the flight core the operator is lost; so does a heartbeat that stops.
//!
//! Imports: drone, compose, config, vision, flight, record.

pub mod app;
pub mod decode;
pub mod graphics;
pub mod input;
pub mod keymap;
mod live;
pub mod preview;
pub mod replay;
pub mod review;
mod runner;
pub mod styles;
pub mod terminal;
pub mod track;
pub mod view;
pub mod widgets;

use crate::compose::Style;
use crate::flight::live::LiveFlight;
use crate::flight::operator::Heartbeat;
use app::App;
use keymap::KeyMap;
use live::LiveScreen;
use preview::{Painter, PreviewMode};
use std::time::Duration;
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
    let theme = palette.theme.name.clone();
    let preview_period = Duration::from_secs_f64(1.0 / preview_rate_hz.clamp(0.5, 30.0));
    let handle = live.handle();
    let mut screen = LiveScreen::new(live, palette, heartbeat, preview_period, |first| {
        let mut app = App::new(keys, first, preview_modes);
        app.press_stick = press_stick;
        app.styles = styles;
        app.photos_dir = photos_dir;
        app.theme = theme;
        app
    });
    let ending = runner::run(&mut screen, painter, Some(handle))?;
    if !screen.into_flight().finish() {
        return Ok(Ending::GaveUp);
    }
    Ok(ending)
}
