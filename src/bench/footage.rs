//! `skyframe bench vision --video FILE`: the per-frame pipeline timed on real footage.
//!
//! Frames are decoded outside the clock; only `Pipeline::process` is timed, as the
//! ground station runs it (OpenCV single-threaded, full passes on the worker thread).

use super::vision::{percentile, Latency};
use crate::vision::video_file::VideoFile;
use crate::vision::{Pipeline, PipelineConfig, VisionError};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The report of `bench vision --video FILE --json`.
#[derive(Debug, Clone, Serialize)]
pub struct FootageReport {
    /// The file.
    pub video: String,
    /// Frames run.
    pub frames: u64,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The video's own frame rate.
    pub video_fps: f64,
    /// Frames the pipeline processed per second of its own time.
    pub fps: f64,
    /// Per-frame latency.
    pub latency_ms: Latency,
    /// Frames with at least one subject.
    pub frames_with_subjects: u64,
    /// Subjects per frame, on average.
    pub mean_subjects: f64,
}

/// Runs the shipped pipeline over every frame of `path`.
pub fn run(path: &Path, cfg: PipelineConfig) -> Result<FootageReport, VisionError> {
    crate::vision::use_single_threaded_opencv()?;
    let mut video = VideoFile::open(path)?;
    let mut pipeline = Pipeline::new(cfg)?;
    let mut lat = Vec::new();
    let (mut width, mut height, mut with, mut subjects) = (0, 0, 0u64, 0usize);
    while let Some(frame) = video.next_frame()? {
        let t = Instant::now();
        let seen = pipeline.process(&frame)?;
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        (width, height) = (seen.width, seen.height);
        with += u64::from(!seen.subjects.is_empty());
        subjects += seen.subjects.len();
    }
    let busy: f64 = lat.iter().sum::<f64>() / 1e3;
    let n = lat.len();
    lat.sort_by(f64::total_cmp);
    Ok(FootageReport {
        video: path.display().to_string(),
        frames: n as u64,
        width,
        height,
        video_fps: video.fps,
        fps: n as f64 / busy.max(1e-9),
        latency_ms: Latency {
            median: percentile(&lat, 0.5),
            p95: percentile(&lat, 0.95),
            p99: percentile(&lat, 0.99),
        },
        frames_with_subjects: with,
        mean_subjects: subjects as f64 / n.max(1) as f64,
    })
}

/// The report as a table.
pub fn table(r: &FootageReport) -> String {
    format!(
        "vision on {}: {} frames, {}x{}, {:.1} fps video\n\
         pipeline {:.1} fps, median {:.2} ms, p95 {:.2} ms, p99 {:.2} ms\n\
         frames with a subject {} ({:.2} subjects a frame)",
        r.video,
        r.frames,
        r.width,
        r.height,
        r.video_fps,
        r.fps,
        r.latency_ms.median,
        r.latency_ms.p95,
        r.latency_ms.p99,
        r.frames_with_subjects,
        r.mean_subjects
    )
}
