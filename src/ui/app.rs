//! The ground station's state between frames: the newest snapshot, the E history for the
//! chart, the open dialog, and what a key press turns into. Keys become Intents here and
//! nowhere else; nothing here flies.

use super::keymap::{Action, KeyMap};
use super::preview::{PreviewMode, Request};
use super::review::Review;
use crate::compose::{Style, Target};
use crate::drone::Stick;
use crate::flight::{Advice, Intent, Mode, Snapshot};
use crossterm::event::{KeyCode, KeyEvent, KeyEventKind};
use std::collections::VecDeque;
use std::path::PathBuf;

/// How far one press of a tilt key turns the gimbal, degrees.
pub const TILT_PRESS_DEG: f64 = 5.0;

/// Seconds of E the chart keeps.
pub(crate) const HISTORY_S: f64 = 60.0;

/// A question the operator must answer with `y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialog {
    /// Cut the motors?
    Emergency,
    /// Land and quit?
    Quit,
}

/// The UI's state.
pub struct App {
    /// The key table.
    pub keys: KeyMap,
    /// The newest snapshot.
    pub snap: Snapshot,
    /// (flight seconds, E) for the chart.
    pub history: VecDeque<(f64, f64)>,
    /// Replaying: (flight seconds, E) as the flight scored it, beside today's `history`.
    pub recorded_history: Vec<(f64, f64)>,
    /// The open dialog.
    pub dialog: Option<Dialog>,
    /// The help overlay is up.
    pub help: bool,
    /// The preview mode.
    pub preview: PreviewMode,
    /// The modes `p` cycles through (what this terminal can show).
    pub preview_modes: Vec<PreviewMode>,
    /// How far one key press moves its axis.
    pub press_stick: f64,
    /// Quit now.
    pub quit: bool,
    /// Quit once the drone is on the ground.
    pub quit_after_landing: bool,
    /// A line for the status bar from the UI itself (a cancelled dialog, a mode change).
    pub notice: Option<String>,
    /// The theme's name, for the status bar.
    pub theme: String,
    /// Replaying a recording: the footer's keys (the flight keys do not apply).
    pub replay_footer: Option<String>,
    /// The styles keys 1 to 4 choose, resolved (user files included) before the flight.
    pub styles: Vec<Style>,
    /// The photo review, while it is open.
    pub review: Option<Review>,
    /// The folder the review lists (the flight's photo folder).
    pub photos_dir: PathBuf,
    /// The path flown, for the map.
    pub track: super::track::Track,
    /// When the station started (`YYYYMMDD-HHMMSS.mmm`, UTC): photos from then on are
    /// this flight's.
    pub started: String,
}

impl App {
    /// A fresh UI state.
    pub fn new(keys: KeyMap, snap: Snapshot, preview_modes: Vec<PreviewMode>) -> App {
        App {
            keys,
            snap,
            history: VecDeque::new(),
            recorded_history: Vec::new(),
            dialog: None,
            help: false,
            preview: preview_modes.first().copied().unwrap_or(PreviewMode::Off),
            preview_modes,
            press_stick: 0.5,
            quit: false,
            quit_after_landing: false,
            notice: None,
            theme: String::new(),
            replay_footer: None,
            styles: Style::BUILTIN
                .iter()
                .filter_map(|n| Style::builtin(n))
                .collect(),
            review: None,
            photos_dir: PathBuf::new(),
            track: Default::default(),
            started: crate::drone::clock::stamp(crate::drone::clock::now_ms()),
        }
    }

    /// Takes a new snapshot; returns whether anything on screen changed.
    pub fn on_snapshot(&mut self, snap: Snapshot) -> bool {
        let changed = snap.ticks != self.snap.ticks
            || snap.mode != self.snap.mode
            || snap.events.len() != self.snap.events.len()
            || snap.frame.as_ref().map(|f| f.0) != self.snap.frame.as_ref().map(|f| f.0);
        if snap.layout.is_some()
            && snap.frame.as_ref().map(|f| f.0) != self.snap.frame.as_ref().map(|f| f.0)
        {
            self.history.push_back((snap.t, snap.score.e));
            while self
                .history
                .front()
                .is_some_and(|(t, _)| *t < snap.t - HISTORY_S)
            {
                self.history.pop_front();
            }
        }
        if snap.mode.airborne() {
            self.track.push(&snap.pose);
        }
        self.snap = snap;
        if self.quit_after_landing && !self.snap.mode.airborne() {
            self.quit = true;
        }
        changed
    }

    /// A key press: the intents to send (in order) and the UI's own changes.
    pub fn on_key(&mut self, ev: &KeyEvent) -> Vec<Intent> {
        if ev.kind == KeyEventKind::Release {
            return Vec::new();
        }
        let action = self.keys.action(ev);
        // Abort outranks everything on screen: dialogs and help close, the drone hovers.
        if action == Some(Action::Abort) {
            self.dialog = None;
            self.help = false;
            self.review = None;
            return vec![Intent::Abort];
        }
        if let Some(d) = self.dialog.take() {
            let yes = matches!(ev.code, KeyCode::Char('y') | KeyCode::Char('Y'));
            return match (d, yes) {
                (Dialog::Emergency, true) => vec![Intent::Emergency],
                (Dialog::Quit, true) => {
                    self.quit_after_landing = true;
                    self.notice = Some("landing, then quitting".into());
                    vec![Intent::Land]
                }
                (d, false) => {
                    self.notice = Some(match d {
                        Dialog::Emergency => "emergency stop cancelled".into(),
                        Dialog::Quit => "quit cancelled".into(),
                    });
                    Vec::new()
                }
            };
        }
        if self.help {
            self.help = false;
            if action == Some(Action::Help) {
                return Vec::new();
            }
        }
        // The review's own keys; every other key keeps its meaning.
        if let Some(review) = &mut self.review {
            let by = match ev.code {
                KeyCode::Char('j') => 1,
                KeyCode::Char('k') => -1,
                _ => 0,
            };
            if by != 0 {
                review.select(by);
                return Vec::new();
            }
        }
        let Some(action) = action else {
            return Vec::new();
        };
        let mode = self.snap.mode;
        match action {
            Action::Help => {
                self.help = true;
                Vec::new()
            }
            Action::Arm => match mode {
                Mode::Disarmed => vec![Intent::Arm],
                Mode::Armed => vec![Intent::Disarm],
                _ => vec![Intent::Disarm],
            },
            Action::TakeOff => vec![Intent::TakeOff],
            Action::Land => vec![Intent::Land],
            Action::Auto => {
                if mode == Mode::Auto {
                    vec![Intent::StopAuto]
                } else {
                    vec![Intent::StartAuto]
                }
            }
            Action::Style(i) => match self.styles.get(i) {
                Some(style) => vec![Intent::SetStyle(style.clone())],
                None => Vec::new(),
            },
            Action::Strategy => vec![Intent::SetStrategy(self.snap.strategy.next())],
            Action::Abort => vec![Intent::Abort],
            Action::Stick(axis, sign) => vec![Intent::Manual(
                Stick::HOVER.with(axis, self.press_stick * sign.value()),
            )],
            Action::Tilt(sign) => vec![Intent::Tilt(TILT_PRESS_DEG * sign.value())],
            Action::Capture => vec![Intent::Capture],
            Action::Record => {
                if self.snap.recording.is_some() {
                    vec![Intent::StopRecording]
                } else {
                    vec![Intent::StartRecording]
                }
            }
            Action::Preview => {
                self.cycle_preview();
                Vec::new()
            }
            Action::Photos => {
                self.review = match self.review {
                    Some(_) => None,
                    None => Some(Review::open(&self.photos_dir, &self.started)),
                };
                Vec::new()
            }
            Action::Coach => vec![Intent::Coach(!self.snap.coaching)],
            Action::Emergency => {
                if mode.airborne() || mode == Mode::Armed {
                    self.dialog = Some(Dialog::Emergency);
                    Vec::new()
                } else {
                    // The core says why there is nothing to cut.
                    vec![Intent::Emergency]
                }
            }
            Action::Quit => {
                if mode.airborne() {
                    self.dialog = Some(Dialog::Quit);
                } else {
                    self.quit = true;
                }
                Vec::new()
            }
        }
    }

    /// What the preview should draw in `cols x rows` cells: the open review's photo,
    /// else the newest frame with its overlay and, while coaching, the advised move.
    pub fn preview_request(&self, cols: u16, rows: u16) -> Option<Request> {
        let (frame, layout, advised) = match &self.review {
            Some(r) => ((r.frame_key(), r.image()?.clone()), None, None),
            None => {
                let advised = match self.snap.advice.as_deref() {
                    Some(Advice::Move { layout, .. }) => Some(layout.clone()),
                    _ => None,
                };
                (self.snap.frame.clone()?, self.snap.layout.clone(), advised)
            }
        };
        Some(Request {
            frame,
            layout,
            centred: self.snap.target == Target::Centre,
            advised,
            mode: self.preview,
            cols,
            rows,
        })
    }

    fn cycle_preview(&mut self) {
        if self.preview_modes.is_empty() {
            return;
        }
        let i = self
            .preview_modes
            .iter()
            .position(|m| *m == self.preview)
            .map_or(0, |i| (i + 1) % self.preview_modes.len());
        self.preview = self.preview_modes[i];
        self.notice = Some(format!("preview: {}", self.preview.name()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crossterm::event::KeyModifiers;

    fn app(mode: Mode) -> App {
        let (tx, _) = tokio::sync::watch::channel(blank());
        let mut snap = tx.borrow().clone();
        snap.mode = mode;
        App::new(
            KeyMap::default(),
            snap,
            vec![
                PreviewMode::Halfblocks,
                PreviewMode::Ascii,
                PreviewMode::Off,
            ],
        )
    }

    fn blank() -> Snapshot {
        Snapshot {
            link: "sim".into(),
            style: "single-thirds".into(),
            tau: 0.95,
            battery_thresholds: [30.0, 15.0],
            ..Snapshot::default()
        }
    }

    fn key(c: char) -> KeyEvent {
        let m = if c.is_ascii_uppercase() {
            KeyModifiers::SHIFT
        } else {
            KeyModifiers::NONE
        };
        KeyEvent::new(KeyCode::Char(c), m)
    }

    fn code(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    #[test]
    fn every_default_key_gives_its_intent() {
        let air = Mode::Manual;
        let cases: Vec<(Mode, KeyEvent, Vec<Intent>)> = vec![
            (Mode::Disarmed, key('A'), vec![Intent::Arm]),
            (Mode::Armed, key('A'), vec![Intent::Disarm]),
            (Mode::Armed, key('T'), vec![Intent::TakeOff]),
            (air, key('L'), vec![Intent::Land]),
            (air, key('f'), vec![Intent::StartAuto]),
            (Mode::Auto, key('f'), vec![Intent::StopAuto]),
            (
                air,
                key('1'),
                vec![Intent::SetStyle(Style::builtin("single-thirds").unwrap())],
            ),
            (
                air,
                key('2'),
                vec![Intent::SetStyle(Style::builtin("single-center").unwrap())],
            ),
            (
                air,
                key('3'),
                vec![Intent::SetStyle(Style::builtin("group").unwrap())],
            ),
            (
                air,
                key('4'),
                vec![Intent::SetStyle(Style::builtin("validation").unwrap())],
            ),
            (
                air,
                key('g'),
                vec![Intent::SetStrategy(
                    crate::config::settings::StrategyKind::Simplex,
                )],
            ),
            (Mode::Auto, key(' '), vec![Intent::Abort]),
            (Mode::Auto, code(KeyCode::Esc), vec![Intent::Abort]),
            (air, key('c'), vec![Intent::Capture]),
            (air, key('r'), vec![Intent::StartRecording]),
            (air, key(']'), vec![Intent::Tilt(TILT_PRESS_DEG)]),
            (Mode::Auto, key('['), vec![Intent::Tilt(-TILT_PRESS_DEG)]),
        ];
        for (mode, ev, want) in cases {
            assert_eq!(app(mode).on_key(&ev), want, "{mode:?} {ev:?}");
        }
        let sticks = [
            (
                key('w'),
                Stick {
                    pitch: 0.5,
                    ..Stick::HOVER
                },
            ),
            (
                key('s'),
                Stick {
                    pitch: -0.5,
                    ..Stick::HOVER
                },
            ),
            (
                key('a'),
                Stick {
                    roll: -0.5,
                    ..Stick::HOVER
                },
            ),
            (
                key('d'),
                Stick {
                    roll: 0.5,
                    ..Stick::HOVER
                },
            ),
            (
                code(KeyCode::Up),
                Stick {
                    throttle: 0.5,
                    ..Stick::HOVER
                },
            ),
            (
                code(KeyCode::Down),
                Stick {
                    throttle: -0.5,
                    ..Stick::HOVER
                },
            ),
            (
                code(KeyCode::Left),
                Stick {
                    yaw: -0.5,
                    ..Stick::HOVER
                },
            ),
            (
                code(KeyCode::Right),
                Stick {
                    yaw: 0.5,
                    ..Stick::HOVER
                },
            ),
        ];
        for (ev, stick) in sticks {
            assert_eq!(
                app(Mode::Auto).on_key(&ev),
                vec![Intent::Manual(stick)],
                "{ev:?}"
            );
        }
    }

    #[test]
    fn emergency_and_quit_ask_first_and_abort_beats_the_dialog() {
        let mut a = app(Mode::Auto);
        assert!(a.on_key(&key('!')).is_empty());
        assert_eq!(a.dialog, Some(Dialog::Emergency));
        assert_eq!(a.on_key(&key('y')), vec![Intent::Emergency]);
        assert_eq!(a.dialog, None);

        assert!(a.on_key(&key('!')).is_empty());
        assert!(a.on_key(&key('n')).is_empty(), "any other key cancels");
        assert_eq!(a.dialog, None);

        assert!(a.on_key(&key('Q')).is_empty());
        assert_eq!(a.dialog, Some(Dialog::Quit));
        assert_eq!(a.on_key(&key(' ')), vec![Intent::Abort]);
        assert_eq!(a.dialog, None, "abort closes the dialog");

        assert!(a.on_key(&key('Q')).is_empty());
        assert_eq!(a.on_key(&key('y')), vec![Intent::Land]);
        assert!(a.quit_after_landing && !a.quit);
        let mut s = a.snap.clone();
        s.mode = Mode::Armed;
        a.on_snapshot(s);
        assert!(a.quit, "quits once on the ground");

        let mut ground = app(Mode::Armed);
        ground.on_key(&key('Q'));
        assert!(
            ground.quit && ground.dialog.is_none(),
            "no question on the ground"
        );
    }

    #[test]
    fn help_toggles_and_preview_cycles() {
        let mut a = app(Mode::Manual);
        a.on_key(&key('?'));
        assert!(a.help);
        assert_eq!(
            a.on_key(&key('w')),
            vec![Intent::Manual(Stick {
                pitch: 0.5,
                ..Stick::HOVER
            })]
        );
        assert!(!a.help, "any key closes help and still acts");
        assert_eq!(a.preview, PreviewMode::Halfblocks);
        a.on_key(&key('p'));
        assert_eq!(a.preview, PreviewMode::Ascii);
        a.on_key(&key('p'));
        a.on_key(&key('p'));
        assert_eq!(a.preview, PreviewMode::Halfblocks);
    }
}
