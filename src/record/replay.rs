//! Replaying a recording through today's vision and scorer (`skyframe replay
//! --headless`): every recorded frame decoded and run through the pipeline in order,
//! every recorded observation re-scored, and both set beside what the flight recorded.

use super::format::Line;
use super::reader::Recording;
use crate::compose::{score, Style};
use crate::config::input_file;
use crate::vision::{image_file, Pipeline, PipelineConfig, VisionError};
use serde::Serialize;

/// min, mean, max.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Stats {
    /// Smallest.
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Largest.
    pub max: f64,
}

fn stats(v: &[f64]) -> Option<Stats> {
    if v.is_empty() {
        return None;
    }
    Some(Stats {
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        mean: v.iter().sum::<f64>() / v.len() as f64,
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// How far two sets of scores differ.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Difference {
    /// Pairs compared.
    pub compared: usize,
    /// Mean |ΔE|.
    #[serde(rename = "mean_abs_dE")]
    pub mean_abs_d_e: f64,
    /// Largest |ΔE|.
    #[serde(rename = "max_abs_dE")]
    pub max_abs_d_e: f64,
}

fn difference(pairs: &[(f64, f64)]) -> Difference {
    let d: Vec<f64> = pairs.iter().map(|(a, b)| (a - b).abs()).collect();
    Difference {
        compared: d.len(),
        mean_abs_d_e: if d.is_empty() {
            0.0
        } else {
            d.iter().sum::<f64>() / d.len() as f64
        },
        max_abs_d_e: d.iter().copied().fold(0.0, f64::max),
    }
}

/// The best recorded frame by today's score.
#[derive(Debug, Clone, Serialize)]
pub struct Best {
    /// Its frame number.
    pub frame: u64,
    /// Flight seconds.
    pub t: f64,
    /// Its file.
    pub file: String,
    /// Today's score of it.
    pub score: crate::compose::Score,
}

/// `replay --headless --json`.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    /// The recording's folder.
    pub recording: String,
    /// The style scored with.
    pub style: String,
    /// Frames replayed.
    pub frames: usize,
    /// Observations in the recording.
    pub observations: usize,
    /// Flight seconds from the first line to the last.
    pub duration_s: f64,
    /// Today's E over the replayed frames.
    #[serde(rename = "E")]
    pub e: Option<Stats>,
    /// The best frame by today's vision and scorer.
    pub best: Option<Best>,
    /// Recorded score against today's scorer on the recorded observation (same code:
    /// no difference).
    pub rescored: Difference,
    /// Recorded score against today's vision and scorer on the recorded JPEG frame
    /// (JPEG is lossy, and the flight saw every frame where the recording keeps some).
    pub recomputed: Difference,
    /// What was skipped, if anything.
    pub warning: Option<String>,
    /// Each kept frame that could not be replayed: its file and why.
    pub dropped_frames: Vec<String>,
}

/// Why a replay stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// Vision could not start, or failed on a frame.
    #[error("{0}")]
    Vision(#[from] VisionError),
}

/// Replays `rec` with today's vision (`vision`) and scorer.
pub fn run(rec: &Recording, mut vision: PipelineConfig) -> Result<ReplayReport, ReplayError> {
    let style_name = rec
        .header
        .as_ref()
        .map_or("single-thirds".to_string(), |h| h.style.clone());
    let load = |name: &str| {
        crate::config::styles::load(name)
            .ok()
            .or_else(|| Style::builtin(name))
    };
    let style =
        load(&style_name).unwrap_or_else(|| Style::builtin("single-thirds").expect("built in"));
    vision.background = false;
    vision.circles = style.circles.then(Default::default);
    let mut pipeline = Pipeline::new(vision)?;
    let mut recorded = std::collections::HashMap::new();
    let mut rescored = Vec::new();
    for l in &rec.lines {
        if let Line::Observation {
            frame,
            layout,
            score: s,
            style: st,
            ..
        } = l
        {
            recorded.insert(*frame, s.e);
            let style_now = load(st).unwrap_or_else(|| style.clone());
            rescored.push((s.e, score(layout, &style_now).e));
        }
    }
    let mut es = Vec::new();
    let mut recomputed = Vec::new();
    let mut best: Option<Best> = None;
    let mut dropped = Vec::new();
    let frames = rec.frames();
    for (t, frame, path) in &frames {
        let mat = match input_file::read(path, input_file::IMAGE_MAX) {
            Ok(bytes) => match image_file::decode(path, &bytes) {
                Ok(m) => m,
                Err(e) => {
                    dropped.push(e.to_string());
                    continue;
                }
            },
            Err(e) => {
                dropped.push(format!("{}: {e}", path.display()));
                continue;
            }
        };
        let layout = pipeline.process(&mat)?.layout();
        let s = score(&layout, &style);
        es.push(s.e);
        if let Some(r) = recorded.get(frame) {
            recomputed.push((*r, s.e));
        }
        if best.as_ref().is_none_or(|b| s.e > b.score.e) {
            best = Some(Best {
                frame: *frame,
                t: *t,
                file: path.display().to_string(),
                score: s,
            });
        }
    }
    let t0 = rec.lines.first().map_or(0.0, Line::t);
    let t1 = rec.lines.last().map_or(0.0, Line::t);
    Ok(ReplayReport {
        recording: rec.dir.display().to_string(),
        style: style.name.clone(),
        frames: es.len(),
        observations: rescored.len(),
        duration_s: t1 - t0,
        e: stats(&es),
        best,
        rescored: difference(&rescored),
        recomputed: difference(&recomputed),
        warning: match (&rec.warning, dropped.len()) {
            (w, 0) => w.clone(),
            (None, n) => Some(format!("{n} frame(s) could not be replayed")),
            (Some(w), n) => Some(format!("{w}; {n} frame(s) could not be replayed")),
        },
        dropped_frames: dropped,
    })
}
