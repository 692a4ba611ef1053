//! The replay screen: a recording played back on the main screen's panels. Each kept
//! frame is decoded and run through today's vision (the flight's own vision worker)
//! and scorer; the
//! scores panel shows today's score, the status line sets the recorded score beside it,
//! and the recorded mode, phase, sticks, telemetry and events are shown as they were.
//! The keys are `KeyMap::replay()`'s (Space plays and pauses, ← → step a frame, [ ] seek
//! 5 s, - + halve and double the speed, Q quits), and the footer is made from them. A frame
//! that cannot be read or seen says why on the status line, and playing goes on past it.

use super::app::{App, HISTORY_S};
use super::input::{self, UiEvent};
use super::keymap::{KeyMap, ReplayAction};
use super::preview::{Encoder, Painter, PreviewMode, Request};
use super::styles::Palette;
use super::{terminal, view, UiError, FRAME_INTERVAL};
use crate::compose::{score, Layout, Score, Style};
use crate::config::input_file;
use crate::drone::{Frame, Pixels, Stick, Telemetry};
use crate::flight::{Event, Mode, Phase, Snapshot};
use crate::record::format::Line;
use crate::record::reader::Recording;
use crate::vision::worker::{Outcome, VisionWorker, WorkerSpec};
use crate::vision::{image_file, PipelineConfig, VisionError};
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

struct Tick {
    t: f64,
    mode: Mode,
    phase: Phase,
    stick: Stick,
    telemetry: Option<Telemetry>,
}

/// A point of the E chart: (flight seconds, E).
type Point = (f64, f64);

/// A recording laid out for playing.
pub(crate) struct Timeline {
    frames: Vec<(f64, u64, PathBuf)>,
    recorded: HashMap<u64, Score>,
    ticks: Vec<Tick>,
    events: Vec<Event>,
    style: Style,
    link: String,
}

impl Timeline {
    /// The timeline of a recording.
    pub fn of(rec: &Recording) -> Timeline {
        let mut t = Timeline {
            frames: rec.frames(),
            recorded: HashMap::new(),
            ticks: Vec::new(),
            events: Vec::new(),
            style: rec
                .header
                .as_ref()
                .and_then(|h| crate::config::styles::load(&h.style).ok())
                .unwrap_or_else(|| Style::builtin("single-thirds").expect("built in")),
            link: rec
                .header
                .as_ref()
                .map_or("recording".into(), |h| h.link.clone()),
        };
        for l in &rec.lines {
            match l {
                Line::Observation { frame, score, .. } => {
                    t.recorded.insert(*frame, *score);
                }
                Line::Tick {
                    t: at,
                    mode,
                    phase,
                    stick,
                    telemetry,
                } => t.ticks.push(Tick {
                    t: *at,
                    mode: *mode,
                    phase: *phase,
                    stick: *stick,
                    telemetry: *telemetry,
                }),
                Line::Event { event } => t.events.push(event.clone()),
                _ => {}
            }
        }
        t
    }

    fn tick_at(&self, at: f64) -> Option<&Tick> {
        let i = self.ticks.partition_point(|k| k.t <= at);
        self.ticks.get(i.saturating_sub(1))
    }

    /// The chart's points over the minute up to frame `i`: today's E of the frames
    /// today's vision has seen (`today`, by frame index), and the recorded E.
    fn histories(&self, i: usize, today: &HashMap<usize, f64>) -> (VecDeque<Point>, Vec<Point>) {
        let t = self.frames[i].0;
        let from = self.frames.partition_point(|f| f.0 < t - HISTORY_S);
        let window = (from..=i).map(|k| (k, &self.frames[k]));
        let now = window
            .clone()
            .filter_map(|(k, f)| today.get(&k).map(|e| (f.0, *e)))
            .collect();
        let recorded = window
            .filter_map(|(_, f)| self.recorded.get(&f.1).map(|s| (f.0, s.e)))
            .collect();
        (now, recorded)
    }

    /// The snapshot the screen shows at frame `i`, with today's newest view (of frame
    /// `i`, or of the frame before while vision looks at `i`) and what today's vision
    /// could not see so far (`failures`, in the event log).
    fn snapshot(&self, i: usize, seen: Option<&Seen>, failures: &[Event]) -> Snapshot {
        let t = &self.frames[i].0;
        let tick = self.tick_at(*t);
        let mut events: Vec<Event> = self.events.iter().filter(|e| e.t <= *t).cloned().collect();
        events.extend(failures.iter().cloned());
        let start = events.len().saturating_sub(50);
        Snapshot {
            t: *t,
            ticks: i as u64,
            link: format!("replay:{}", self.link),
            mode: tick.map_or(Mode::Disarmed, |k| k.mode),
            phase: tick.map_or(Phase::Idle, |k| k.phase),
            telemetry: tick.and_then(|k| k.telemetry),
            layout: seen.map(|s| s.layout.clone()),
            score: seen.map_or(Score::default(), |s| s.score),
            style: self.style.name.clone(),
            strategy: crate::config::settings::StrategyKind::Servo,
            display: Default::default(),
            stick: tick.map_or(Stick::HOVER, |k| k.stick),
            last_photo: None,
            photos: events
                .iter()
                .filter(|e| e.kind == crate::flight::EventKind::Captured)
                .count(),
            events_total: events.len(),
            events: events[start..].to_vec(),
            frame: seen.map(|s| (self.frames[s.index].1, s.image.clone())),
            home: None,
            tau: 0.95,
            flight_time_s: *t,
            operator_lost_landing_in: None,
            battery_thresholds: [30.0, 15.0],
            auto_queued: false,
            target: self.style.target,
            ..Snapshot::default()
        }
    }
}

/// Today's view of one frame.
struct Seen {
    index: usize,
    image: Pixels,
    layout: Layout,
    score: Score,
}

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

fn status(tl: &Timeline, i: usize, playing: bool, speed: f64, seen: Option<&Seen>) -> String {
    let (t, frame, _) = &tl.frames[i];
    let end = tl.frames.last().map_or(0.0, |f| f.0);
    let rec = tl.recorded.get(frame);
    let e = |s: Option<&Score>| s.map_or("-".to_string(), |s| format!("{:.3}", s.e));
    let term = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    format!(
        "{} {speed:.2}x {t:.1}/{end:.1}s #{frame} · E rec {} now {} · RT {}/{} VB {}/{} RS {}/{}",
        if playing { "▶" } else { "⏸" },
        e(rec),
        e(seen.map(|s| &s.score)),
        term(rec.and_then(|s| s.e_rt)),
        term(seen.and_then(|s| s.score.e_rt)),
        term(rec.and_then(|s| s.e_vb)),
        term(seen.and_then(|s| s.score.e_vb)),
        term(rec.and_then(|s| s.e_rs)),
        term(seen.and_then(|s| s.score.e_rs)),
    )
}

/// Plays `rec` on the terminal until Q.
pub fn run(
    rec: &Recording,
    speed: f64,
    vision: PipelineConfig,
    palette: Palette,
    painter: Painter,
    preview: PreviewMode,
) -> Result<(), UiError> {
    let tl = Timeline::of(rec);
    if tl.frames.is_empty() {
        return Err(UiError::NoFrames(rec.dir.clone()));
    }
    let mut vision = start_vision(vision)?;
    let encoder = Encoder::spawn(painter);
    let keys = KeyMap::replay();
    let mut app = App::new(KeyMap::default(), tl.snapshot(0, None, &[]), vec![preview]);
    app.replay_footer = Some(keys.footer());
    let (tx, events) = std::sync::mpsc::channel();
    input::spawn_signals(tx.clone(), None).map_err(UiError::Signals)?;
    let guard = terminal::TerminalGuard::enter().map_err(UiError::Terminal)?;
    input::spawn_keys(tx).map_err(UiError::Keys)?;
    let mut term =
        Terminal::new(CrosstermBackend::new(std::io::stdout())).map_err(UiError::Terminal)?;
    let mut hung_up = false;
    let (mut i, mut playing, mut speed) = (0usize, true, speed.clamp(0.0625, 16.0));
    let mut seen: Option<Seen> = None;
    // Today's E of every frame seen so far, by index, for the chart.
    let mut today: HashMap<usize, f64> = HashMap::new();
    // The newest frame vision could not see, and why; every such frame, for the log.
    let mut failed: Option<(usize, String)> = None;
    let mut failures: Vec<Event> = Vec::new();
    let mut asked_for = None;
    let mut clock = Instant::now();
    let mut rendered = None;
    let mut area: Option<ratatui::layout::Rect> = None;
    let mut last_req = None;
    // What the screen last showed: redraw only when it would change.
    type Shown = (usize, bool, u64, (Option<usize>, bool), Option<u64>, usize);
    let mut drawn: Option<Shown> = None;
    loop {
        let mut looked: Option<(usize, Result<Seen, LookError>)> = None;
        if asked_for != Some(i) {
            if asked_for.is_none_or(|a| i != a + 1) {
                vision.reset();
            }
            asked_for = Some(i);
            let (t, _, path) = &tl.frames[i];
            match load(path, i, *t) {
                Ok(frame) => vision.offer(frame),
                Err(why) => looked = Some((i, Err(why))),
            }
        }
        match vision.collect() {
            Some(Outcome::Seen(frame, result)) => {
                let index = frame.index as usize;
                looked = Some((
                    index,
                    result.map_err(LookError::Vision).map(|layout| Seen {
                        index,
                        score: score(&layout, &tl.style),
                        image: frame.image,
                        layout,
                    }),
                ));
            }
            Some(Outcome::Failed(why)) => {
                looked = Some((i, Err(LookError::Vision(VisionError::Worker(why)))));
                if let Err(e) = vision.restart() {
                    tracing::error!("replay: vision did not restart: {e}");
                }
            }
            None => {}
        }
        if let Some((index, looked)) = looked {
            match looked {
                Ok(s) => {
                    today.insert(s.index, s.score.e);
                    seen = Some(s);
                }
                Err(why) => {
                    tracing::warn!(frame = index, "replay: {why}");
                    if failed.as_ref().is_none_or(|f| f.0 != index) {
                        failures.push(Event {
                            t: tl.frames.get(index).map_or(0.0, |f| f.0),
                            kind: crate::flight::EventKind::Error,
                            detail: why.to_string(),
                        });
                    }
                    failed = Some((index, why.to_string()));
                }
            }
        }
        let current = seen.as_ref().filter(|s| s.index == i);
        let failure = failed.as_ref().filter(|f| f.0 == i).map(|f| f.1.as_str());
        if let (Some(a), Some(s)) = (area, current) {
            let key = (s.index, a.width, a.height);
            if last_req != Some(key) {
                encoder.request(Request {
                    frame: (tl.frames[i].1, s.image.clone()),
                    layout: Some(s.layout.clone()),
                    centred: tl.style.target == crate::compose::Target::Centre,
                    advised: None,
                    mode: app.preview,
                    cols: a.width,
                    rows: a.height,
                });
                last_req = Some(key);
            }
        }
        if let Some(r) = encoder.take() {
            rendered = Some(r);
        }
        let shown = (
            i,
            playing,
            speed.to_bits(),
            (seen.as_ref().map(|s| s.index), failure.is_some()),
            rendered.as_ref().map(|r| r.frame),
            failures.len(),
        );
        if drawn != Some(shown) {
            // While vision looks at frame i, the newest view stays up (else the scores
            // would blink to "-" on every frame of a replay that plays).
            app.snap = tl.snapshot(i, current.or(seen.as_ref()), &failures);
            (app.history, app.recorded_history) = tl.histories(i, &today);
            let mut line = status(&tl, i, playing, speed, current.or(seen.as_ref()));
            if failure.is_some() {
                line.push_str(" · vision cannot see this frame (see the log)");
            }
            app.notice = Some(line);
            if term
                .draw(|f| area = view::draw(f, &app, rendered.as_ref(), &palette))
                .is_err()
            {
                hung_up = true;
                break;
            }
            drawn = Some(shown);
        }
        match events.recv_timeout(FRAME_INTERVAL) {
            Ok(UiEvent::Resize) => {
                let _ = term.autoresize();
                drawn = None;
            }
            Ok(UiEvent::InputEnded(_) | UiEvent::HangUp)
            | Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                hung_up = true;
                break;
            }
            Ok(UiEvent::Terminate(_)) => break,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Ok(UiEvent::Key(k)) => {
                let Some(action) = keys.action(&k) else {
                    continue;
                };
                let seek = |i: usize, dt: f64| {
                    let target = tl.frames[i].0 + dt;
                    tl.frames
                        .partition_point(|f| f.0 < target)
                        .min(tl.frames.len() - 1)
                };
                match action {
                    ReplayAction::Quit => break,
                    ReplayAction::PlayPause => playing = !playing,
                    ReplayAction::StepForward => {
                        playing = false;
                        i = (i + 1).min(tl.frames.len() - 1);
                    }
                    ReplayAction::StepBack => {
                        playing = false;
                        i = i.saturating_sub(1);
                    }
                    ReplayAction::SeekForward => i = seek(i, 5.0),
                    ReplayAction::SeekBack => i = seek(i, -5.0),
                    ReplayAction::Faster => speed = (speed * 2.0).min(16.0),
                    ReplayAction::Slower => speed = (speed / 2.0).max(0.0625),
                }
                clock = Instant::now();
            }
        }
        if playing && i + 1 < tl.frames.len() {
            let due = (tl.frames[i + 1].0 - tl.frames[i].0) / speed;
            let answered = current.is_some() || failure.is_some();
            if clock.elapsed() >= Duration::from_secs_f64(due.max(0.0)) && answered {
                i += 1;
                clock = Instant::now();
            }
        } else if i + 1 >= tl.frames.len() {
            playing = false;
        }
    }
    terminal::release(term, hung_up);
    drop(guard);
    Ok(())
}
