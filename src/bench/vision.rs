//! `skyframe bench vision`: the per-frame pipeline of each detector against the naive
//! baseline.
//!
//! All run over the same synthetic 1280x720 footage (`sequence.rs`), made before the
//! clock starts and held in memory, so only vision is timed. Frames are handed over at
//! 30 a second, as a camera hands them (one that overruns delays the next), so that the
//! time between frames is there for what runs on its own thread (Haar's full passes);
//! fps is frames over the time spent in the pipeline. Each detector's pipeline is
//! run as the ground station runs it (YuNet or the Haar cascades with their schedule,
//! Haar's full passes on a worker thread, OpenCV single-threaded); the naive baseline
//! runs the full cascade on every frame at half resolution (the frontal cascade alone,
//! as the paper has it), plus the same line stage, with OpenCV's thread pool. A true face
//! counts as found when a reported face overlaps it with IoU >= 0.5; a reported face that
//! overlaps no true face by IoU >= 0.3 is a false subject.

use super::sequence::{Footage, SynthFrame};
use crate::compose::Rect;
use crate::vision::{Detector, Observation, Pipeline, PipelineConfig, VisionError};
use opencv::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// The time between two frames of the camera the footage stands for (30 fps).
const CAMERA_FRAME: std::time::Duration = std::time::Duration::from_nanos(33_333_333);

/// Faces at least this tall (full resolution) count toward recall.
pub(crate) const MIN_FACE_PX: f64 = 40.0;

/// Per-frame latency percentiles, milliseconds.
#[derive(Debug, Clone, Serialize)]
pub struct Latency {
    /// 50th percentile.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
}

/// One contender's figures.
#[derive(Debug, Clone, Serialize)]
pub struct RunFigures {
    /// Frames the pipeline could process per second: frames over the time spent in it.
    pub fps: f64,
    /// Per-frame latency.
    pub latency_ms: Latency,
    /// Share of true faces (>= 40 px) found.
    pub recall: f64,
    /// Reported faces matching no true face, per 100 frames.
    pub false_per_100: f64,
    /// Full-frame cascade passes.
    pub full_passes: u64,
    /// Windowed re-detections.
    pub local_passes: u64,
    /// OpenCV's thread-pool size during the run.
    pub opencv_threads: i32,
}

/// One detector's figures on the synthetic footage, and its detection range.
#[derive(Debug, Clone, Serialize)]
pub struct DetectorFigures {
    /// The detector.
    pub detector: Detector,
    /// Its pipeline, as shipped.
    pub pipeline: RunFigures,
    /// pipeline fps / naive fps.
    pub speedup: f64,
    /// How far away its searching pipeline finds a person (`range.rs`).
    pub range: super::range::RangeReport,
}

/// The report of `bench vision --json`.
#[derive(Debug, Clone, Serialize)]
pub struct VisionReport {
    /// Frames in the run.
    pub frames: usize,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The first detector's pipeline (the one `auto` takes), as shipped.
    pub pipeline: RunFigures,
    /// Full cascade on every frame at half resolution.
    pub naive: RunFigures,
    /// The first detector's pipeline fps / naive fps.
    pub speedup: f64,
    /// Each detector, side by side.
    pub detectors: Vec<DetectorFigures>,
}

/// The `p` quantile (0 to 1) of sorted values, nearest rank; 0 for none.
pub(crate) fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Counts (found, true, false) for one frame.
pub(crate) fn match_faces(truth: &[Rect], seen: &[Rect]) -> (usize, usize, usize) {
    let counted: Vec<&Rect> = truth.iter().filter(|t| t.h >= MIN_FACE_PX).collect();
    let found = counted
        .iter()
        .filter(|t| seen.iter().any(|s| s.iou(t) >= 0.5))
        .count();
    let false_hits = seen
        .iter()
        .filter(|s| truth.iter().all(|t| s.iou(t) < 0.3))
        .count();
    (found, counted.len(), false_hits)
}

fn faces_of(o: &Observation) -> Vec<Rect> {
    o.subjects.iter().filter_map(|s| s.face).collect()
}

fn measure(
    frames: &[SynthFrame],
    mut step: impl FnMut(&SynthFrame) -> Result<Observation, VisionError>,
) -> Result<(RunFigures, Vec<Observation>), VisionError> {
    let mut lat = Vec::with_capacity(frames.len());
    let mut seen = Vec::with_capacity(frames.len());
    let start = Instant::now();
    for (i, f) in frames.iter().enumerate() {
        let due = start + CAMERA_FRAME * i as u32;
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let t = Instant::now();
        let o = step(f)?;
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        seen.push(o);
    }
    let busy = lat.iter().sum::<f64>() / 1e3;
    let (mut found, mut total, mut false_hits) = (0, 0, 0);
    for (f, o) in frames.iter().zip(&seen) {
        let (a, b, c) = match_faces(&f.faces, &faces_of(o));
        found += a;
        total += b;
        false_hits += c;
    }
    lat.sort_by(f64::total_cmp);
    Ok((
        RunFigures {
            fps: frames.len() as f64 / busy.max(1e-9),
            latency_ms: Latency {
                median: percentile(&lat, 0.5),
                p95: percentile(&lat, 0.95),
                p99: percentile(&lat, 0.99),
            },
            recall: if total > 0 {
                found as f64 / total as f64
            } else {
                1.0
            },
            false_per_100: 100.0 * false_hits as f64 / frames.len().max(1) as f64,
            full_passes: 0,
            local_passes: 0,
            opencv_threads: crate::vision::opencv_threads(),
        },
        seen,
    ))
}

/// Makes `n` frames of synthetic footage (seeded) in memory.
pub fn footage(n: usize, seed: u64) -> Result<Vec<SynthFrame>, VisionError> {
    let mut f = Footage::new(seed)?;
    (0..n).map(|_| f.next_frame()).collect()
}

/// Runs the benchmark over `n` frames with each of the shipped configurations `cfgs`
/// (one per detector, the first being the one `auto` takes), and measures each one's
/// detection range.
///
/// The naive baseline runs first, with OpenCV's thread pool as the library sets it (both
/// cores on its full passes: the baseline at its fastest). The pipelines then run as the
/// ground station runs them, with OpenCV single-threaded. The pool stays
/// single-threaded afterwards.
pub fn run(n: usize, cfgs: &[PipelineConfig]) -> Result<VisionReport, VisionError> {
    let frames = footage(n, 1)?;
    let first = cfgs.first().cloned().unwrap_or_default();

    let mut naive_cfg = first.clone();
    naive_cfg.detector = crate::vision::FaceDetectorKind::Haar;
    naive_cfg.background = false;
    naive_cfg.faces.detect_scale = 0.5;
    // The paper's detector: the frontal cascade alone, no eye check, no profiles.
    naive_cfg.faces.verify_eyes = false;
    naive_cfg.faces.profiles = false;
    naive_cfg.faces.far = false;
    let mut baseline = Pipeline::new(naive_cfg)?;
    let (mut naive, _) = measure(&frames, |f| baseline.still(&f.image))?;
    (naive.full_passes, naive.local_passes) = baseline.detector_calls();
    drop(baseline);

    crate::vision::use_single_threaded_opencv()?;
    let mut detectors = Vec::with_capacity(cfgs.len());
    for cfg in cfgs {
        let mut shipped = Pipeline::new(cfg.clone())?;
        let mut last_seq = usize::MAX;
        let (mut pipeline, _) = measure(&frames, |f| {
            if f.sequence != last_seq {
                // A new sequence is a cut in the footage: nothing carries over.
                shipped.reset();
                last_seq = f.sequence;
            }
            shipped.process(&f.image)
        })?;
        (pipeline.full_passes, pipeline.local_passes) = shipped.detector_calls();
        drop(shipped);
        let range = super::range::run(cfg.clone())?;
        detectors.push(DetectorFigures {
            detector: cfg.source_detector(),
            speedup: pipeline.fps / naive.fps.max(1e-9),
            pipeline,
            range,
        });
    }
    let (width, height) = frames
        .first()
        .map(|f| (f.image.cols() as u32, f.image.rows() as u32))
        .unwrap_or((1280, 720));
    let lead = detectors
        .first()
        .ok_or_else(|| VisionError::Worker("bench vision was given no detector to run".into()))?;
    Ok(VisionReport {
        frames: n,
        width,
        height,
        pipeline: lead.pipeline.clone(),
        speedup: lead.speedup,
        naive,
        detectors,
    })
}

/// The report as a table.
pub fn table(r: &VisionReport) -> String {
    let row = |name: &str, f: &RunFigures| {
        format!(
            "{name:<9} {:>7.1} {:>7.2} {:>7.2} {:>7.2} {:>7.3} {:>9.2} {:>6} {:>6} {:>7}",
            f.fps,
            f.latency_ms.median,
            f.latency_ms.p95,
            f.latency_ms.p99,
            f.recall,
            f.false_per_100,
            f.full_passes,
            f.local_passes,
            f.opencv_threads
        )
    };
    let mut out = format!(
        "vision benchmark: {} synthetic frames, {}x{}\n\
         {:<9} {:>7} {:>7} {:>7} {:>7} {:>7} {:>9} {:>6} {:>6} {:>7}",
        r.frames,
        r.width,
        r.height,
        "",
        "fps",
        "median",
        "p95",
        "p99",
        "recall",
        "false/100",
        "full",
        "local",
        "threads",
    );
    for d in &r.detectors {
        out.push('\n');
        out.push_str(&row(d.detector.name(), &d.pipeline));
    }
    out.push('\n');
    out.push_str(&row("naive", &r.naive));
    for d in &r.detectors {
        out.push_str(&format!(
            "\nspeedup {} {:.2}x",
            d.detector.name(),
            d.speedup
        ));
    }
    for d in &r.detectors {
        out.push_str(&format!(
            "\n\n{}: {}",
            d.detector.name(),
            super::range::table(&d.range)
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matching_counts_hits_misses_and_false_faces() {
        let truth = [
            Rect::new(0.0, 0.0, 50.0, 50.0),
            Rect::new(200.0, 0.0, 30.0, 30.0),
        ];
        let seen = [
            Rect::new(2.0, 2.0, 50.0, 50.0),
            Rect::new(600.0, 0.0, 40.0, 40.0),
        ];
        // The 30 px face does not count toward recall; the far box is false.
        assert_eq!(match_faces(&truth, &seen), (1, 1, 1));
    }
}
