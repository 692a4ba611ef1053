//! The key table: every binding in one place. The help overlay and the footer are
//! generated from it, and a profile's `[keys.bindings]` remaps it.

use crate::config::profiles::KeySettings;
use crate::config::ConfigError;
use crate::drone::{Axis, Sign};
use crate::flight::Mode;
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

/// What a key asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Show or hide the help overlay.
    Help,
    /// Arm, or disarm on the ground.
    Arm,
    /// Take off.
    TakeOff,
    /// Land.
    Land,
    /// Start or stop automatic view finding.
    Auto,
    /// Use the n-th built-in style (0: single-thirds .. 3: validation).
    Style(usize),
    /// The next strategy.
    Strategy,
    /// Abort to manual: hover now.
    Abort,
    /// A manual press on one axis, one way.
    Stick(Axis, Sign),
    /// Tilt the camera's gimbal by hand, up (`Plus`) or down.
    Tilt(Sign),
    /// Save a photo now.
    Capture,
    /// Start or stop recording.
    Record,
    /// The next preview mode.
    Preview,
    /// Open or close the photo review.
    Photos,
    /// Coaching on or off: the view finder's advice while flying by hand.
    Coach,
    /// Cut the motors (asks first).
    Emergency,
    /// Quit (asks first while flying; lands first).
    Quit,
}

/// What a key asks of the replay screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ReplayAction {
    /// Play or pause.
    PlayPause,
    /// One frame on (pauses).
    StepForward,
    /// One frame back (pauses).
    StepBack,
    /// Five seconds on.
    SeekForward,
    /// Five seconds back.
    SeekBack,
    /// Twice the speed.
    Faster,
    /// Half the speed.
    Slower,
    /// Leave the replay.
    Quit,
}

/// The replay screen's table: name, help, action, keys.
const REPLAY_DEFAULTS: &[(&str, &str, ReplayAction, &[&str])] = &[
    ("play", "play/pause", ReplayAction::PlayPause, &["Space"]),
    ("step_back", "step back", ReplayAction::StepBack, &["Left"]),
    ("step", "step", ReplayAction::StepForward, &["Right"]),
    ("seek_back", "seek -5 s", ReplayAction::SeekBack, &["["]),
    ("seek", "seek +5 s", ReplayAction::SeekForward, &["]"]),
    ("slower", "slower", ReplayAction::Slower, &["-"]),
    ("faster", "faster", ReplayAction::Faster, &["+", "="]),
    ("quit", "quit", ReplayAction::Quit, &["Q", "q", "Esc"]),
];

/// One key: a code and whether Ctrl is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The key.
    pub code: KeyCode,
    /// Ctrl held.
    pub ctrl: bool,
}

/// One line of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding<A = Action> {
    /// The action's name in a profile.
    pub name: &'static str,
    /// What it does, for the help overlay.
    pub help: &'static str,
    /// The action.
    pub action: A,
    /// Its keys.
    pub keys: Vec<Key>,
}

/// The default table (cli.md, Default keys): name, help, action, keys.
const DEFAULTS: &[(&str, &str, Action, &[&str])] = &[
    ("help", "help: this overlay", Action::Help, &["?"]),
    ("arm", "arm / disarm", Action::Arm, &["A"]),
    ("takeoff", "take off", Action::TakeOff, &["T"]),
    ("land", "land", Action::Land, &["L"]),
    ("auto", "auto view finding on/off", Action::Auto, &["f"]),
    (
        "style_single_thirds",
        "style: single-thirds",
        Action::Style(0),
        &["1"],
    ),
    (
        "style_single_center",
        "style: single-center",
        Action::Style(1),
        &["2"],
    ),
    ("style_group", "style: group", Action::Style(2), &["3"]),
    (
        "style_validation",
        "style: validation",
        Action::Style(3),
        &["4"],
    ),
    ("strategy", "next strategy", Action::Strategy, &["g"]),
    (
        "abort",
        "ABORT: hover, leave auto",
        Action::Abort,
        &["Space", "Esc"],
    ),
    (
        "pitch_forward",
        "pitch forward",
        Action::Stick(Axis::Pitch, Sign::Plus),
        &["w"],
    ),
    (
        "pitch_back",
        "pitch back",
        Action::Stick(Axis::Pitch, Sign::Minus),
        &["s"],
    ),
    (
        "roll_left",
        "roll left",
        Action::Stick(Axis::Roll, Sign::Minus),
        &["a"],
    ),
    (
        "roll_right",
        "roll right",
        Action::Stick(Axis::Roll, Sign::Plus),
        &["d"],
    ),
    (
        "climb",
        "climb",
        Action::Stick(Axis::Throttle, Sign::Plus),
        &["Up"],
    ),
    (
        "descend",
        "descend",
        Action::Stick(Axis::Throttle, Sign::Minus),
        &["Down"],
    ),
    (
        "yaw_left",
        "yaw left",
        Action::Stick(Axis::Yaw, Sign::Minus),
        &["Left"],
    ),
    (
        "yaw_right",
        "yaw right",
        Action::Stick(Axis::Yaw, Sign::Plus),
        &["Right"],
    ),
    (
        "tilt_up",
        "tilt the gimbal up 5°",
        Action::Tilt(Sign::Plus),
        &["]"],
    ),
    (
        "tilt_down",
        "tilt the gimbal down 5°",
        Action::Tilt(Sign::Minus),
        &["["],
    ),
    ("capture", "capture a photo now", Action::Capture, &["c"]),
    ("record", "start / stop recording", Action::Record, &["r"]),
    ("preview", "next preview mode", Action::Preview, &["p"]),
    ("photos", "photo review (j/k move)", Action::Photos, &["v"]),
    ("coach", "coaching by hand on/off", Action::Coach, &["h"]),
    (
        "emergency",
        "EMERGENCY stop (asks y)",
        Action::Emergency,
        &["!"],
    ),
    (
        "quit",
        "quit (asks; lands first)",
        Action::Quit,
        &["Q", "ctrl-c"],
    ),
];

/// Parses a key name: a single character (case matters: `A` is Shift+a), `Space`, `Esc`,
/// `Enter`, `Tab`, `Backspace`, `Up`, `Down`, `Left`, `Right`, `F1`..`F12`, with an
/// optional `ctrl-` prefix.
pub(crate) fn parse_key(text: &str) -> Option<Key> {
    let (ctrl, rest) = match text.strip_prefix("ctrl-") {
        Some(r) => (true, r),
        None => (false, text),
    };
    let code = match rest {
        "Space" => KeyCode::Char(' '),
        "Esc" => KeyCode::Esc,
        "Enter" => KeyCode::Enter,
        "Tab" => KeyCode::Tab,
        "Backspace" => KeyCode::Backspace,
        "Up" => KeyCode::Up,
        "Down" => KeyCode::Down,
        "Left" => KeyCode::Left,
        "Right" => KeyCode::Right,
        f if f.len() >= 2 && f.starts_with('F') => {
            let n: u8 = f[1..].parse().ok()?;
            if !(1..=12).contains(&n) {
                return None;
            }
            KeyCode::F(n)
        }
        c => {
            let mut chars = c.chars();
            let ch = chars.next()?;
            if chars.next().is_some() || ch.is_control() {
                return None;
            }
            KeyCode::Char(if ctrl { ch.to_ascii_lowercase() } else { ch })
        }
    };
    Some(Key { code, ctrl })
}

/// How a key is written in the help and the footer.
pub(crate) fn key_name(k: Key) -> String {
    let base = match k.code {
        KeyCode::Char(' ') => "Space".to_string(),
        KeyCode::Char(c) => c.to_string(),
        KeyCode::Esc => "Esc".into(),
        KeyCode::Enter => "Enter".into(),
        KeyCode::Tab => "Tab".into(),
        KeyCode::Backspace => "Backspace".into(),
        KeyCode::Up => "↑".into(),
        KeyCode::Down => "↓".into(),
        KeyCode::Left => "←".into(),
        KeyCode::Right => "→".into(),
        KeyCode::F(n) => format!("F{n}"),
        other => format!("{other:?}"),
    };
    if k.ctrl {
        format!("Ctrl-{base}")
    } else {
        base
    }
}

/// The key table in force: the ground station's (`KeyMap`), or the replay screen's
/// (`KeyMap<ReplayAction>`).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyMap<A = Action> {
    /// Every binding, in the order of the help overlay.
    pub bindings: Vec<Binding<A>>,
}

impl<A: Copy> KeyMap<A> {
    fn of(table: &[(&'static str, &'static str, A, &[&str])]) -> KeyMap<A> {
        KeyMap {
            bindings: table
                .iter()
                .map(|(name, help, action, keys)| Binding {
                    name,
                    help,
                    action: *action,
                    keys: keys.iter().filter_map(|k| parse_key(k)).collect(),
                })
                .collect(),
        }
    }
}

impl Default for KeyMap {
    fn default() -> Self {
        KeyMap::of(DEFAULTS)
    }
}

impl KeyMap<ReplayAction> {
    /// The replay screen's keys.
    pub fn replay() -> KeyMap<ReplayAction> {
        KeyMap::of(REPLAY_DEFAULTS)
    }

    /// The footer line: each action's keys and what it does.
    pub fn footer(&self) -> String {
        self.bindings
            .iter()
            .map(|b| format!("{} {}", self.keys_of(b.action), b.help))
            .collect::<Vec<_>>()
            .join("  ")
    }
}

impl KeyMap {
    /// The defaults with a profile's remapped bindings over them.
    pub fn from_settings(keys: &KeySettings) -> Result<KeyMap, ConfigError> {
        let mut map = KeyMap::default();
        let names: Vec<&str> = map.bindings.iter().map(|b| b.name).collect();
        for (action, (list, file)) in &keys.bindings {
            let err = |value: String, allowed: String| ConfigError::Value {
                file: file.clone(),
                key: format!("keys.bindings.{action}"),
                value,
                allowed,
            };
            let Some(b) = map.bindings.iter_mut().find(|b| b.name == action) else {
                return Err(err(
                    "(an unknown action)".into(),
                    format!("one of the actions {}", names.join(", ")),
                ));
            };
            if list.is_empty() {
                return Err(err("[]".into(), "at least one key".into()));
            }
            let mut parsed = Vec::new();
            for k in list {
                parsed.push(parse_key(k).ok_or_else(|| {
                    err(
                        format!("{k:?}"),
                        "keys such as \"x\", \"X\", \"Space\", \"Esc\", \"Enter\", \"Up\", \
                         \"F5\" or \"ctrl-x\""
                            .into(),
                    )
                })?);
            }
            b.keys = parsed;
        }
        // One key, one action.
        for (i, a) in map.bindings.iter().enumerate() {
            for b in &map.bindings[i + 1..] {
                if let Some(k) = a.keys.iter().find(|k| b.keys.contains(k)) {
                    let file = keys
                        .bindings
                        .get(a.name)
                        .or_else(|| keys.bindings.get(b.name))
                        .map_or_else(|| "the profile".to_string(), |(_, f)| f.clone());
                    return Err(ConfigError::Value {
                        file,
                        key: format!("keys.bindings.{}", b.name),
                        value: format!("{:?}", key_name(*k)),
                        allowed: format!("a key that `{}` does not already use", a.name),
                    });
                }
            }
        }
        Ok(map)
    }
}

impl<A: Copy + PartialEq> KeyMap<A> {
    /// The action of a key event (presses and repeats; releases are ignored).
    pub fn action(&self, ev: &KeyEvent) -> Option<A> {
        if ev.kind == KeyEventKind::Release {
            return None;
        }
        let ctrl = ev.modifiers.contains(KeyModifiers::CONTROL);
        let code = match ev.code {
            KeyCode::Char(c) if ctrl => KeyCode::Char(c.to_ascii_lowercase()),
            c => c,
        };
        self.bindings
            .iter()
            .find(|b| b.keys.contains(&Key { code, ctrl }))
            .map(|b| b.action)
    }

    /// The keys of an action, joined for display.
    pub fn keys_of(&self, action: A) -> String {
        self.bindings
            .iter()
            .find(|b| b.action == action)
            .map(|b| {
                b.keys
                    .iter()
                    .map(|k| key_name(*k))
                    .collect::<Vec<_>>()
                    .join("/")
            })
            .unwrap_or_default()
    }
}

/// Whether an action matters in a mode (the footer shows only those).
pub(crate) fn relevant(action: Action, mode: Mode) -> bool {
    match action {
        Action::Help | Action::Quit | Action::Record => true,
        Action::Arm => matches!(mode, Mode::Disarmed | Mode::Armed),
        Action::TakeOff => mode == Mode::Armed,
        Action::Land | Action::Emergency => mode.airborne(),
        Action::Auto | Action::Capture => matches!(mode, Mode::Manual | Mode::Auto),
        Action::Abort => matches!(mode, Mode::Auto | Mode::Manual | Mode::TakingOff),
        Action::Stick(..) => matches!(mode, Mode::Manual | Mode::Auto),
        Action::Photos => mode == Mode::Disarmed,
        Action::Coach => mode == Mode::Manual,
        // The tilt keys are in the help, not the footer: most drones have no gimbal.
        Action::Style(_) | Action::Strategy | Action::Preview | Action::Tilt(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn press(code: KeyCode, m: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, m)
    }

    #[test]
    fn the_replay_keys_come_from_their_own_table_and_make_the_footer() {
        let keys = KeyMap::replay();
        let ev = |c| press(c, KeyModifiers::NONE);
        assert_eq!(
            keys.action(&ev(KeyCode::Char(' '))),
            Some(ReplayAction::PlayPause)
        );
        assert_eq!(
            keys.action(&ev(KeyCode::Left)),
            Some(ReplayAction::StepBack)
        );
        assert_eq!(
            keys.action(&ev(KeyCode::Char('='))),
            Some(ReplayAction::Faster)
        );
        assert_eq!(keys.action(&ev(KeyCode::Esc)), Some(ReplayAction::Quit));
        assert_eq!(keys.action(&ev(KeyCode::Char('x'))), None);
        let footer = keys.footer();
        assert!(
            footer.starts_with("Space play/pause  ← step back  → step"),
            "{footer}"
        );
        assert!(
            footer.contains("+/= faster") && footer.ends_with("Q/q/Esc quit"),
            "{footer}"
        );
        // Every replay action has a key.
        for b in &keys.bindings {
            assert!(!b.keys.is_empty(), "{}", b.name);
        }
    }

    #[test]
    fn key_names_parse_and_print_back() {
        for name in ["a", "A", "?", "!", "Space", "Esc", "Enter", "F5", "ctrl-c"] {
            let k = parse_key(name).unwrap_or_else(|| panic!("{name}"));
            assert!(!key_name(k).is_empty());
        }
        for bad in ["", "Spce", "F13", "ab", "ctrl-"] {
            assert_eq!(parse_key(bad), None, "{bad}");
        }
    }

    #[test]
    fn shift_letters_and_ctrl_keys_are_told_apart() {
        let m = KeyMap::default();
        assert_eq!(
            m.action(&press(KeyCode::Char('A'), KeyModifiers::SHIFT)),
            Some(Action::Arm)
        );
        assert_eq!(
            m.action(&press(KeyCode::Char('a'), KeyModifiers::NONE)),
            Some(Action::Stick(Axis::Roll, Sign::Minus))
        );
        assert_eq!(
            m.action(&press(KeyCode::Char('c'), KeyModifiers::CONTROL)),
            Some(Action::Quit)
        );
        assert_eq!(
            m.action(&press(KeyCode::Char('c'), KeyModifiers::NONE)),
            Some(Action::Capture)
        );
        let mut release = press(KeyCode::Char(' '), KeyModifiers::NONE);
        release.kind = KeyEventKind::Release;
        assert_eq!(m.action(&release), None);
    }

    fn settings(pairs: &[(&str, &[&str])]) -> KeySettings {
        let mut bindings = BTreeMap::new();
        for (a, keys) in pairs {
            bindings.insert(
                a.to_string(),
                (
                    keys.iter().map(|k| k.to_string()).collect(),
                    "my.toml".to_string(),
                ),
            );
        }
        KeySettings {
            press_stick: 0.5,
            press_hold_s: 0.3,
            bindings,
        }
    }

    #[test]
    fn a_profile_remaps_an_action() {
        let m = KeyMap::from_settings(&settings(&[("capture", &["Enter", "x"])])).unwrap();
        assert_eq!(
            m.action(&press(KeyCode::Enter, KeyModifiers::NONE)),
            Some(Action::Capture)
        );
        assert_eq!(
            m.action(&press(KeyCode::Char('c'), KeyModifiers::NONE)),
            None
        );
        assert_eq!(m.keys_of(Action::Capture), "Enter/x");
    }

    #[test]
    fn bad_remaps_name_the_file_the_key_and_the_fix() {
        let e = KeyMap::from_settings(&settings(&[("fly", &["x"])])).unwrap_err();
        assert!(
            e.to_string().starts_with("my.toml: `keys.bindings.fly`"),
            "{e}"
        );
        assert!(e.to_string().contains("abort"), "{e}");
        let e = KeyMap::from_settings(&settings(&[("capture", &["Entr"])])).unwrap_err();
        assert!(e.to_string().contains("\"Entr\""), "{e}");
        let e = KeyMap::from_settings(&settings(&[("capture", &["w"])])).unwrap_err();
        assert!(
            e.to_string()
                .contains("`pitch_forward` does not already use"),
            "{e}"
        );
        let e = KeyMap::from_settings(&settings(&[("abort", &[])])).unwrap_err();
        assert!(e.to_string().contains("at least one key"), "{e}");
    }
}
