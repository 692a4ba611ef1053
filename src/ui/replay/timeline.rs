//! A recording laid out for playing: its kept frames in order, the recorded score of
//! each, the ticks (mode, phase, sticks, telemetry) and the events, and what the replay
//! screen shows at a frame (the snapshot, the chart's two histories, the status line).

use crate::compose::{Layout, Score, Style};
use crate::drone::{Pixels, Stick, Telemetry};
use crate::flight::{Event, Mode, Phase, Snapshot};
use crate::record::format::Line;
use crate::record::reader::Recording;
use crate::ui::app::HISTORY_S;
use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;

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
pub(super) struct Timeline {
    /// The kept frames: (flight seconds, frame number, file), in order.
    pub frames: Vec<(f64, u64, PathBuf)>,
    recorded: HashMap<u64, Score>,
    ticks: Vec<Tick>,
    events: Vec<Event>,
    /// The style the flight flew (today's scorer scores by it).
    pub style: Style,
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
    pub fn histories(
        &self,
        i: usize,
        today: &HashMap<usize, f64>,
    ) -> (VecDeque<Point>, Vec<Point>) {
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
    pub fn snapshot(&self, i: usize, seen: Option<&Seen>, failures: &[Event]) -> Snapshot {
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
pub(super) struct Seen {
    /// The frame's index in the timeline.
    pub index: usize,
    /// Its pixels.
    pub image: Pixels,
    /// What vision saw.
    pub layout: Layout,
    /// Today's score.
    pub score: Score,
}

/// The status line at frame `i`: the recorded score beside today's.
pub(super) fn status(
    tl: &Timeline,
    i: usize,
    playing: bool,
    speed: f64,
    seen: Option<&Seen>,
) -> String {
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
