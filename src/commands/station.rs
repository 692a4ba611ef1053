//! `skyframe` / `skyframe fly`: the terminal ground station. Loads the theme, the key
//! table and the preview settings, asks the terminal what graphics it can show, starts
//! the flight core on its own thread and hands over to the UI.

use super::{Failure, FailureKind};
use crate::cli::FlyArgs;
use crate::compose::Style;
use crate::config::profiles::Profile;
use crate::config::settings::PreviewChoice;
use crate::config::themes;
use crate::flight::live::LiveFlight;
use crate::flight::operator::Heartbeat;
use crate::flight::sink::SinkContext;
use crate::flight::FlightCore;
use crate::record::photo_queue::PhotoQueue;
use crate::record::photos::PhotoStore;
use crate::record::sinks::{RecordPlan, RecordingSink};
use crate::ui::keymap::KeyMap;
use crate::ui::preview::{self, Painter, PreviewMode};
use crate::ui::styles::Palette;
use crate::ui::{self, Ending, UiSetup};
use ratatui_image::picker::{Picker, ProtocolType};
use std::io::IsTerminal;

/// How long the terminal may take to answer the graphics query.
const QUERY_TIMEOUT: std::time::Duration = std::time::Duration::from_millis(500);

/// After the flight ends, how long the screen's thread has to end the process itself.
const EXIT_GRACE: std::time::Duration = std::time::Duration::from_secs(2);

/// What the exit guard leaves behind when it ends a process whose screen hung.
fn last_words() {
    ui::terminal::restore();
    super::log::tell_where("skyframe: the terminal stopped answering; the drone was landed");
    super::log::flush();
}

/// Starts the ground station on `core` (built from `profile`, pacing itself in real time).
/// Every file is checked before the terminal is.
pub fn run(
    args: &FlyArgs,
    core: FlightCore,
    photos: PhotoStore,
    profile: &Profile,
    plan: RecordPlan,
) -> Result<(String, i32), Failure> {
    let theme = themes::load(&args.theme, themes::no_color_env())?;
    let keys = KeyMap::from_settings(&profile.keys)?;
    if !std::io::stdout().is_terminal() || !std::io::stdin().is_terminal() {
        return Err(Failure::input(
            "the ground station needs a terminal on stdin and stdout; for scripts use \
             `skyframe fly --headless --auto`",
        ));
    }
    let choice = args.preview.unwrap_or(profile.preview.mode);
    let (painter, modes) = preview_modes(choice, theme.monochrome, theme.overlay);
    crate::vision::use_single_threaded_opencv()?;
    // The styles keys 1 to 4 choose, with the user's files over the shipped ones: read
    // now, so a bad file is said before take-off and the flight core reads no file.
    let styles = Style::BUILTIN
        .iter()
        .map(|name| crate::config::styles::load(name))
        .collect::<Result<Vec<_>, _>>()?;
    let heartbeat = Heartbeat::new();
    let mut core = core;
    let recording = RecordingSink::new(Some(plan), &mut SinkContext::of(&mut core));
    let photos_dir = photos.dir().to_path_buf();
    let photos = PhotoQueue::start(photos, false).map_err(crate::setup::SetupError::PhotoWriter)?;
    let live = LiveFlight::spawn_with(
        core,
        Some(Box::new(photos)),
        Some(Box::new(recording)),
        Some(heartbeat.clone()),
    );
    // If the flight ends (landed after the operator was lost) and the screen's thread
    // never comes back, the process ends anyway.
    live.exit_when_done(EXIT_GRACE, 1, last_words);
    let snapshots = live.snapshots();
    let setup = UiSetup {
        live,
        keys,
        palette: Palette::new(theme),
        painter,
        preview_modes: modes,
        preview_rate_hz: profile.preview.rate_hz,
        press_stick: profile.keys.press_stick,
        heartbeat,
        styles,
        photos_dir: photos_dir.clone(),
    };
    let ending = ui::run(setup).map_err(|e| Failure::of(FailureKind::Runtime, e))?;
    let kept = photos_kept(snapshots.borrow().photos, &photos_dir);
    match ending {
        Ending::Quit => Ok((format!("skyframe: landed, bye; {kept}"), 0)),
        Ending::Terminated => Ok((
            format!("skyframe: terminated; the drone was landed first; {kept}"),
            0,
        )),
        Ending::OperatorLost => Ok((
            format!("skyframe: the terminal went away; the drone hovered, then landed; {kept}"),
            1,
        )),
        Ending::GaveUp => Ok((
            format!(
                "skyframe: the drone did not confirm its landing within \
                 failsafe.landing_give_up_s; it is on its own failsafe now; {kept}"
            ),
            1,
        )),
    }
}

/// The end-of-flight line's photos: how many this flight saved, and where.
fn photos_kept(count: usize, folder: &std::path::Path) -> String {
    match count {
        0 => format!("no photos taken (they would be in {}/)", folder.display()),
        1 => format!("1 photo in {}/", folder.display()),
        n => format!("{n} photos in {}/", folder.display()),
    }
}

/// The painter for this terminal, and the preview modes to cycle through with the chosen
/// one first. Graphics modes are offered only when the terminal answered for them (or were
/// forced).
pub fn preview_modes(
    choice: PreviewChoice,
    monochrome: bool,
    colors: crate::config::themes::OverlayColors,
) -> (Painter, Vec<PreviewMode>) {
    let forced = match choice {
        PreviewChoice::Auto => None,
        PreviewChoice::Mode(m) => Some(m),
    };
    let wants_query = forced.is_none_or(|m| m.graphics());
    let (picker, sixel_max) = if wants_query {
        ui::graphics::picker(QUERY_TIMEOUT)
    } else {
        (Picker::halfblocks(), None)
    };
    let mut modes = Vec::new();
    if picker.protocol_type() != ProtocolType::Halfblocks {
        modes.push(preview::mode_of(picker.protocol_type()));
    }
    if !monochrome {
        modes.push(PreviewMode::Halfblocks);
    }
    modes.push(PreviewMode::Ascii);
    modes.push(PreviewMode::Off);
    if let Some(forced) = forced {
        modes.retain(|m| *m != forced);
        modes.insert(0, forced);
    }
    let painter = Painter {
        picker,
        sixel_max,
        colors,
    };
    (painter, modes)
}
