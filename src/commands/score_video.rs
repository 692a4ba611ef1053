//! `skyframe score VIDEO`: the live pipeline, with tracking, over every frame of a video
//! file; the `--best N` best-composed frames (at least a second apart) kept as photos
//! with sidecars.

use super::{Context, Failure};
use crate::compose::{score, ScoreReport, Style};
use crate::record::exif::PhotoExif;
use crate::record::photos::PhotoStore;
use crate::vision::video_file::VideoFile;
use crate::vision::{mat, Pipeline, PipelineConfig};
use serde::Serialize;
use std::io::{IsTerminal, Write};
use std::path::Path;

/// Kept frames are at least this far apart, seconds.
pub(crate) const MIN_GAP_S: f64 = 1.0;

/// One kept frame.
#[derive(Debug, Clone, Serialize)]
pub struct BestFrame {
    /// Its index in the video, from 0.
    pub frame: u64,
    /// Its time in the video, seconds.
    pub t: f64,
    /// Where the photo was written.
    pub photo: String,
    /// Its score, as `score --json` gives it for an image.
    pub score: ScoreReport,
}

/// What `score --json` prints for a video.
#[derive(Debug, Clone, Serialize)]
pub struct VideoReport {
    /// The file.
    pub video: String,
    /// Frames read and scored.
    pub frames: u64,
    /// Frames a second.
    pub fps: f64,
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// The style scored against.
    pub style: String,
    /// The kept frames, best first.
    pub best: Vec<BestFrame>,
}

#[derive(Serialize)]
struct Sidecar<'a> {
    score: &'a ScoreReport,
    style: &'a str,
    video: &'a str,
    frame: u64,
    t: f64,
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
struct Progress {
    on: bool,
    total: u64,
    shown: u64,
}

impl Progress {
    fn new(total: u64) -> Progress {
        Progress {
            on: std::io::stderr().is_terminal(),
            total,
            shown: u64::MAX,
        }
    }

    fn at(&mut self, done: u64, label: &str) {
        if !self.on {
            return;
        }
        let total = self.total.max(done).max(1);
        let pct = done * 100 / total;
        if pct == self.shown {
            return;
        }
        self.shown = pct;
        let filled = (pct / 5) as usize;
        let _ = write!(
            std::io::stderr(),
            "\r{label} [{}{}] {pct:>3}% {done}/{total} frames",
            "#".repeat(filled),
            " ".repeat(20 - filled)
        );
    }

    fn done(&self) {
        if self.on {
            let _ = writeln!(std::io::stderr());
        }
    }
}

/// The frames to keep: best E first, each at least `gap` frames from every one kept
/// before it, at most `n`, and only frames with a subject to compose (E above 0).
pub(crate) fn pick_best(scores: &[f64], n: usize, gap: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len()).filter(|&i| scores[i] > 0.0).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::with_capacity(n);
    for i in order {
        if kept.len() == n {
            break;
        }
        if kept
            .iter()
            .all(|&k| (k as i64 - i as i64).unsigned_abs() >= gap)
        {
            kept.push(i);
        }
    }
    kept
}

/// Scores every frame of `path` and keeps the `best` best as photos in `store`.
pub fn run(
    path: &Path,
    style: &Style,
    mut cfg: PipelineConfig,
    best: usize,
    store: &PhotoStore,
) -> Result<VideoReport, Failure> {
    let shown = path.display().to_string();
    cfg.background = false;
    cfg.circles = style.circles.then(Default::default);
    let mut pipeline = Pipeline::new(cfg)?;
    let mut video = VideoFile::open(path)?;
    let fps = video.fps;
    let mut progress = Progress::new(video.claimed_frames);
    let mut reports: Vec<ScoreReport> = Vec::new();
    let (mut width, mut height) = (0, 0);
    while let Some(frame) = video.next_frame()? {
        let seen = pipeline.process(&frame)?;
        (width, height) = (seen.width, seen.height);
        let layout = seen.layout();
        let s = score(&layout, style);
        reports.push(ScoreReport::new(&layout, &style.name, s));
        progress.at(video.read, "scoring");
    }
    progress.done();
    if reports.is_empty() {
        return Err(Failure::input(format!(
            "{shown}: no frame could be read; is it a video OpenCV's videoio opens (MP4, MOV, AVI, MKV)?"
        )));
    }
    let scores: Vec<f64> = reports.iter().map(|r| r.score.e).collect();
    let gap = (MIN_GAP_S * fps).ceil() as u64;
    let picked = pick_best(&scores, best, gap);

    // A second pass decodes only the kept frames, so no frame is held in memory meanwhile.
    let mut photos = vec![String::new(); picked.len()];
    let mut video = VideoFile::open(path)?;
    let last = picked.iter().copied().max();
    let mut index = 0usize;
    while last.is_some_and(|l| index <= l) {
        let wanted = picked.iter().position(|&p| p == index);
        match wanted {
            Some(slot) => {
                let Some(frame) = video.next_frame()? else {
                    break;
                };
                let report = &reports[index];
                let t = index as f64 / fps;
                let sidecar = Sidecar {
                    score: report,
                    style: &style.name,
                    video: &shown,
                    frame: index as u64,
                    t,
                };
                let exif = PhotoExif {
                    taken_ms: crate::drone::clock::now_ms(),
                    link: "video".into(),
                    description: format!(
                        "skyframe: frame {index} of {shown}, style {}, E {:.3}",
                        style.name, report.score.e
                    ),
                    gps: None,
                };
                let image = mat::from_mat(&frame)?;
                let written = store
                    .save(&image, index as u64, &sidecar, &exif)
                    .with_runtime(|| {
                        format!(
                            "{shown}: cannot save frame {index} as a photo; check that the photos \
                             folder (--photos) can be written and has room"
                        )
                    })?;
                photos[slot] = written.display().to_string();
            }
            None => {
                if !video.skip()? {
                    break;
                }
            }
        }
        index += 1;
    }
    let best = picked
        .iter()
        .zip(photos)
        .filter(|(_, p)| !p.is_empty())
        .map(|(&i, photo)| BestFrame {
            frame: i as u64,
            t: i as f64 / fps,
            photo,
            score: reports[i].clone(),
        })
        .collect();
    Ok(VideoReport {
        video: shown,
        frames: reports.len() as u64,
        fps,
        width,
        height,
        style: style.name.clone(),
        best,
    })
}

/// The report as text.
pub fn table(r: &VideoReport) -> String {
    let mut out = format!(
        "{}: {} frames at {:.2} fps, {}x{}, style {}",
        r.video, r.frames, r.fps, r.width, r.height, r.style
    );
    if r.best.is_empty() {
        out.push_str("\n  no frame has a subject to compose: no photo kept");
    }
    for (k, b) in r.best.iter().enumerate() {
        out.push_str(&format!(
            "\n  best {}: frame {} (t {:.2} s), E {:.4}, {} subject(s) -> {}",
            k + 1,
            b.frame,
            b.t,
            b.score.score.e,
            b.score.subjects.len(),
            b.photo
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_best_frames_are_a_gap_apart_and_have_a_subject() {
        let e = [0.5, 0.9, 0.85, 0.0, 0.7, 0.2, 0.95, 0.0];
        // Gap 2: 6 (0.95), then 1 (0.9, 5 away); 2 is 1 from 1: skipped; 4 is 2 from 6
        // and 3 from 1: kept.
        assert_eq!(pick_best(&e, 3, 2), vec![6, 1, 4]);
        assert_eq!(pick_best(&e, 10, 3), vec![6, 1]);
        assert!(pick_best(&[0.0, 0.0], 3, 1).is_empty());
    }
}
