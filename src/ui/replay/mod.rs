//! The replay screen: a recording played back on the main screen's panels, a screen of
//! the runner the live ground station shares (`runner.rs`). Each kept frame is decoded
//! and run through today's vision (the flight's own vision worker) and scorer; the
//! scores panel shows today's score, the status line sets the recorded score beside it,
//! and the recorded mode, phase, sticks, telemetry and events are shown as they were.
//! The keys are `KeyMap::replay()`'s (Space plays and pauses, ← → step a frame, [ ] seek
//! 5 s, - + halve and double the speed, Q quits), and the footer is made from them. A frame
//! that cannot be read or seen says why on the status line, and playing goes on past it.
//! The screen is redrawn only when what it shows changes. SIGTERM, SIGINT and a terminal
//! that went away end it quietly.

mod timeline;

use super::app::App;
use super::keymap::{KeyMap, ReplayAction};
use super::preview::{Painter, PreviewMode, Rendered, Request};
use super::runner::{self, Screen};
use super::styles::Palette;
use super::{view, UiError};
use crate::compose::score;
use crate::config::input_file;
use crate::drone::Frame;
use crate::flight::{Event, EventKind};
use crate::record::reader::Recording;
use crate::vision::worker::{Outcome, VisionWorker, WorkerSpec};
use crate::vision::{image_file, PipelineConfig, VisionError};
use crossterm::event::KeyEvent;
use ratatui::layout::Rect;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use timeline::{status, Seen, Timeline};

/// Why today's vision has no view of a kept frame.
#[derive(Debug, thiserror::Error)]
enum LookError {
    /// The frame's file cannot be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Vision could not start, decode the frame, or see it.
    #[error("{0}")]
    Vision(#[from] VisionError),
}

/// Reads and decodes the kept frame `index` of the timeline, for the vision worker.
fn load(path: &Path, index: usize, t: f64) -> Result<Frame, LookError> {
    let bytes =
        input_file::read(path, input_file::IMAGE_MAX).map_err(|source| LookError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    let mat = image_file::decode(path, &bytes)?;
    Ok(Frame {
        index: index as u64,
        t,
        image: crate::vision::mat::from_mat(&mat)?.into(),
    })
}

/// The flight's own vision worker, on the replay's pipeline settings (its detector),
/// full passes in line, and it answers without the screen ever waiting.
fn start_vision(mut cfg: PipelineConfig) -> Result<VisionWorker, VisionError> {
    cfg.background = false;
    VisionWorker::start(WorkerSpec {
        detector: cfg.source_detector(),
        circles: cfg.circles.is_some(),
        source: cfg.maker(),
        faults: None,
        wait: Duration::ZERO,
    })
}

/// Plays `rec` on the terminal until Q, SIGTERM or SIGINT, or the terminal goes away.
pub fn run(
    rec: &Recording,
    speed: f64,
    vision: PipelineConfig,
    palette: Palette,
    painter: Painter,
    preview: PreviewMode,
) -> Result<(), UiError> {
    let mut screen = ReplayScreen::new(rec, speed, vision, palette, preview)?;
    runner::run(&mut screen, painter, None)
}

/// What the screen shows, but for the preview: (frame, playing, speed, (today's newest
/// view, this frame unseen), failures). It is redrawn only when this changes (or the
/// preview does, or the terminal's size).
type Shown = (usize, bool, u64, (Option<usize>, bool), usize);

/// The replay's state.
struct ReplayScreen {
    tl: Timeline,
    vision: VisionWorker,
    keys: KeyMap<ReplayAction>,
    app: App,
    palette: Palette,
    /// The frame shown.
    i: usize,
    playing: bool,
    speed: f64,
    /// Today's newest view.
    seen: Option<Seen>,
    /// Today's E of every frame seen so far, by index, for the chart.
    today: HashMap<usize, f64>,
    /// The newest frame vision could not see, and why.
    failed: Option<(usize, String)>,
    /// Every such frame, for the log.
    failures: Vec<Event>,
    /// The frame vision was last given.
    asked_for: Option<usize>,
    /// When frame `i` came up (or the last key).
    clock: Instant,
    shown: Option<Shown>,
    quit: bool,
}

impl ReplayScreen {
    /// The screen of `rec`, playing from its first frame at `speed`, its frames seen by
    /// a vision worker on `vision`.
    fn new(
        rec: &Recording,
        speed: f64,
        vision: PipelineConfig,
        palette: Palette,
        preview: PreviewMode,
    ) -> Result<ReplayScreen, UiError> {
        let tl = Timeline::of(rec);
        if tl.frames.is_empty() {
            return Err(UiError::NoFrames(rec.dir.clone()));
        }
        let vision = start_vision(vision)?;
        let keys = KeyMap::replay();
        let mut app = App::new(KeyMap::default(), tl.snapshot(0, None, &[]), vec![preview]);
        app.replay_footer = Some(keys.footer());
        Ok(ReplayScreen {
            tl,
            vision,
            keys,
            app,
            palette,
            i: 0,
            playing: true,
            speed: speed.clamp(0.0625, 16.0),
            seen: None,
            today: HashMap::new(),
            failed: None,
            failures: Vec::new(),
            asked_for: None,
            clock: Instant::now(),
            shown: None,
            quit: false,
        })
    }

    /// Today's view of the frame shown, once vision has seen it.
    fn current(&self) -> Option<&Seen> {
        self.seen.as_ref().filter(|s| s.index == self.i)
    }

    /// Why vision could not see the frame shown.
    fn failure(&self) -> Option<&str> {
        self.failed
            .as_ref()
            .filter(|f| f.0 == self.i)
            .map(|f| f.1.as_str())
    }

    /// Playing: on to the next frame once its time has come and vision has answered
    /// for this one.
    fn advance(&mut self) {
        let last = self.tl.frames.len() - 1;
        if self.playing && self.i < last {
            let f = &self.tl.frames;
            let due = (f[self.i + 1].0 - f[self.i].0) / self.speed;
            let answered = self.current().is_some() || self.failure().is_some();
            if self.clock.elapsed() >= Duration::from_secs_f64(due.max(0.0)) && answered {
                self.i += 1;
                self.clock = Instant::now();
            }
        } else if self.i >= last {
            self.playing = false;
        }
    }

    /// Gives vision the frame shown (once), and takes what it saw.
    fn look(&mut self) {
        let i = self.i;
        let mut looked: Option<(usize, Result<Seen, LookError>)> = None;
        if self.asked_for != Some(i) {
            if self.asked_for.is_none_or(|a| i != a + 1) {
                self.vision.reset();
            }
            self.asked_for = Some(i);
            let (t, _, path) = &self.tl.frames[i];
            match load(path, i, *t) {
                Ok(frame) => self.vision.offer(frame),
                Err(why) => looked = Some((i, Err(why))),
            }
        }
        match self.vision.collect() {
            Some(Outcome::Seen(frame, result)) => {
                let index = frame.index as usize;
                looked = Some((
                    index,
                    result.map_err(LookError::Vision).map(|layout| Seen {
                        index,
                        score: score(&layout, &self.tl.style),
                        image: frame.image,
                        layout,
                    }),
                ));
            }
            Some(Outcome::Failed(why)) => {
                looked = Some((i, Err(LookError::Vision(VisionError::Worker(why)))));
                if let Err(e) = self.vision.restart() {
                    tracing::error!("replay: vision did not restart: {e}");
                }
            }
            None => {}
        }
        if let Some((index, looked)) = looked {
            self.keep(index, looked);
        }
    }

    /// Keeps what vision made of frame `index`: today's view, or why not (once a frame,
    /// in the log).
    fn keep(&mut self, index: usize, looked: Result<Seen, LookError>) {
        match looked {
            Ok(s) => {
                self.today.insert(s.index, s.score.e);
                self.seen = Some(s);
            }
            Err(why) => {
                tracing::warn!(frame = index, "replay: {why}");
                if self.failed.as_ref().is_none_or(|f| f.0 != index) {
                    self.failures.push(Event {
                        t: self.tl.frames.get(index).map_or(0.0, |f| f.0),
                        kind: EventKind::Error,
                        detail: why.to_string(),
                    });
                }
                self.failed = Some((index, why.to_string()));
            }
        }
    }

    /// Sets up what the screen shows, when it changed; whether it did.
    fn refresh(&mut self) -> bool {
        let failure = self.failure().is_some();
        let shown = (
            self.i,
            self.playing,
            self.speed.to_bits(),
            (self.seen.as_ref().map(|s| s.index), failure),
            self.failures.len(),
        );
        if self.shown == Some(shown) {
            return false;
        }
        self.shown = Some(shown);
        // While vision looks at frame i, the newest view (of the frame before) stays up,
        // else the scores would blink to "-" on every frame of a replay that plays.
        let (tl, i, view) = (&self.tl, self.i, self.seen.as_ref());
        self.app.snap = tl.snapshot(i, view, &self.failures);
        (self.app.history, self.app.recorded_history) = tl.histories(i, &self.today);
        let mut line = status(tl, i, self.playing, self.speed, view);
        if failure {
            line.push_str(" · vision cannot see this frame (see the log)");
        }
        self.app.notice = Some(line);
        true
    }

    /// The frame `dt` seconds from frame `i`'s (the first or last at the ends).
    fn seek(&self, dt: f64) -> usize {
        let f = &self.tl.frames;
        let target = f[self.i].0 + dt;
        f.partition_point(|f| f.0 < target).min(f.len() - 1)
    }
}

impl Screen for ReplayScreen {
    type Ending = ();

    fn key(&mut self, key: &KeyEvent) -> bool {
        let Some(action) = self.keys.action(key) else {
            return false;
        };
        let last = self.tl.frames.len() - 1;
        match action {
            ReplayAction::Quit => self.quit = true,
            ReplayAction::PlayPause => self.playing = !self.playing,
            ReplayAction::StepForward => {
                self.playing = false;
                self.i = (self.i + 1).min(last);
            }
            ReplayAction::StepBack => {
                self.playing = false;
                self.i = self.i.saturating_sub(1);
            }
            ReplayAction::SeekForward => self.i = self.seek(5.0),
            ReplayAction::SeekBack => self.i = self.seek(-5.0),
            ReplayAction::Faster => self.speed = (self.speed * 2.0).min(16.0),
            ReplayAction::Slower => self.speed = (self.speed / 2.0).max(0.0625),
        }
        self.clock = Instant::now();
        self.refresh()
    }

    fn terminate(&mut self, _signal: &'static str) -> bool {
        self.quit = true;
        false
    }

    fn tick(&mut self) -> bool {
        self.advance();
        self.look();
        self.refresh()
    }

    fn preview(&self, cols: u16, rows: u16) -> Option<Request> {
        let s = self.current()?;
        Some(Request {
            frame: (self.tl.frames[s.index].1, s.image.clone()),
            layout: Some(s.layout.clone()),
            centred: self.tl.style.target == crate::compose::Target::Centre,
            advised: None,
            mode: self.app.preview,
            cols,
            rows,
        })
    }

    fn preview_period(&self) -> Duration {
        // Every frame shown is previewed: the replay's pace is its own.
        Duration::ZERO
    }

    fn draw(&self, f: &mut ratatui::Frame, rendered: Option<&Rendered>) -> Option<Rect> {
        view::draw(f, &self.app, rendered, &self.palette)
    }

    fn stop(&mut self) -> Option<Result<(), UiError>> {
        self.quit.then_some(Ok(()))
    }

    fn lost(&mut self) {}
}

#[cfg(test)]
mod tests;
