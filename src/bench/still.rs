//! `skyframe bench still`: the vehicle camera's still, two ways.
//! - Speed: the MAVLink emulator (in this process, on loopback) with its camera, and the
//!   station's MAVLink link, the vehicle hovering where it took off: from the trigger (`Link::trigger_still`) to the still's
//!   JPEG (the camera's 4000x2250) downloaded over MAVLink FTP and written to disk
//!   (through a temporary name, fsynced, renamed, as the photo writer does), for each
//!   of N captures: median and spread.
//! - Agreement: on every built-in scene, at the oracle's best pose (the view a search
//!   converges to), the frame the video carries and the still the camera takes of the
//!   same pose, rendered by the simulator, each scored through the station's own path
//!   (the still JPEG-encoded as the emulated camera does, decoded, analysed at the
//!   frame's size, `record::stills`): the still's E against the frame's.

use crate::bench::ui::{spread, Spread};
use crate::compose::{score, Style};
use crate::config::profiles;
use crate::drone::{Image, LinkKind};
use crate::sim::camera::Camera;
use crate::sim::emulate::mavlink::camera::still::JPEG_QUALITY;
use crate::sim::emulate::{EmulatorOptions, Protocol};
use crate::sim::render::Renderer;
use crate::sim::scene::{Scene, BUILTIN};
use crate::sim::{oracle, world::World};
use crate::vision::{image_file, FaceDetectorKind, Pipeline, PipelineConfig};
use anyhow::Context;
use opencv::core::{Mat, Size, Vector};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The still's size, px: the camera's default.
const STILL: (u32, u32) = (4000, 2250);

/// Trigger to still on disk, over N captures.
#[derive(Debug, Clone, Serialize)]
pub struct Speed {
    /// Captures timed.
    pub captures: usize,
    /// The still's size, bytes (median).
    pub bytes: usize,
    /// Trigger to downloaded, ms.
    pub download_ms: Spread,
    /// Trigger to written and fsynced, ms.
    pub on_disk_ms: Spread,
}

/// One scene's frame and still, scored.
#[derive(Debug, Clone, Serialize)]
pub struct Agreement {
    /// The scene.
    pub scene: String,
    /// The detector.
    pub detector: String,
    /// The frame's size, px.
    pub frame: (u32, u32),
    /// The frame's E.
    pub frame_e: f64,
    /// The still's E.
    pub still_e: f64,
    /// |still - frame|.
    pub diff: f64,
    /// Subjects found in the frame and in the still.
    pub subjects: (usize, usize),
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Speed through the emulator.
    pub speed: Speed,
    /// Agreement on every built-in scene.
    pub agreement: Vec<Agreement>,
}

/// Writes `bytes` to a new file in `dir` as the photo writer does; the path.
fn write_synced(dir: &std::path::Path, n: usize, bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    let part = dir.join(format!(".still-{n}.jpg.part"));
    let mut f = std::fs::File::create(&part)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(&part, dir.join(format!("still-{n}.jpg")))?;
    Ok(())
}

/// Times `n` captures through the emulator and the link.
pub fn speed(n: usize) -> anyhow::Result<Speed> {
    let opts = EmulatorOptions::loopback(Scene::builtin("portrait").context("built in")??, 1);
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = std::sync::mpsc::channel();
    let s = stop.clone();
    let emu = std::thread::spawn(move || Protocol::Mavlink.serve(&opts, s, Some(tx)));
    rx.recv()
        .context("the emulator did not start (its ports busy?)")?;
    let rates = profiles::load("mavlink-ardupilot")?.rates;
    let mut link = crate::link::connect(LinkKind::Mavlink, "127.0.0.1", rates, None)?;
    let dir = std::env::temp_dir().join(format!("skyframe-bench-still-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let (mut download, mut on_disk, mut sizes) = (Vec::new(), Vec::new(), Vec::new());
    let heard = Instant::now() + Duration::from_secs(10);
    // The camera's heartbeat first, and a frame drawn for its still's view.
    while link.trigger_still()?.is_none() {
        anyhow::ensure!(Instant::now() < heard, "no camera heard from the emulator");
        let _ = link.telemetry();
        std::thread::sleep(Duration::from_millis(50));
    }
    while link.take_still().is_some() {}
    // In the air, looking at the subject: a still with the detail of a real one.
    link.takeoff()?;
    let up = Instant::now() + Duration::from_secs(20);
    while link.telemetry().map(|t| t.state) != Some(crate::drone::FlightState::Flying) {
        anyhow::ensure!(Instant::now() < up, "the emulator did not take off");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_secs(1));
    for i in 0..n {
        let start = Instant::now();
        link.trigger_still()?.context("the camera went")?;
        let still = loop {
            let _ = link.telemetry();
            if let Some(r) = link.take_still() {
                break r.outcome?;
            }
            anyhow::ensure!(start.elapsed() < Duration::from_secs(15), "no still");
            std::thread::sleep(Duration::from_millis(1));
        };
        download.push(start.elapsed().as_secs_f64() * 1e3);
        write_synced(&dir, i, &still.jpeg)?;
        on_disk.push(start.elapsed().as_secs_f64() * 1e3);
        sizes.push(still.jpeg.len());
    }
    let _ = link.land();
    stop.store(true, Ordering::SeqCst);
    drop(link);
    let _ = emu.join();
    let _ = std::fs::remove_dir_all(&dir);
    sizes.sort_unstable();
    Ok(Speed {
        captures: n,
        bytes: sizes.get(n / 2).copied().unwrap_or_default(),
        download_ms: spread(download),
        on_disk_ms: spread(on_disk),
    })
}

/// The pipelines compared: Haar, and YuNet where its model is installed.
fn detectors() -> Vec<(String, PipelineConfig)> {
    let mut out = vec![("haar".to_string(), PipelineConfig::default())];
    let model = crate::config::paths::installed_model();
    if model.is_file() {
        out.push((
            "yunet".to_string(),
            PipelineConfig {
                detector: FaceDetectorKind::Yunet,
                model: Some(model),
                ..PipelineConfig::default()
            },
        ));
    }
    for (_, cfg) in out.iter_mut() {
        cfg.background = false;
    }
    out
}

fn mat_of(image: &Image) -> anyhow::Result<Mat> {
    Ok(crate::vision::mat::to_mat(image)?)
}

/// The still as the station gets it: JPEG at the camera's quality, decoded, scaled with
/// area averaging to the frame's width.
fn as_station_sees(still: &Image, frame_w: u32) -> anyhow::Result<Mat> {
    let mut buf = Vector::<u8>::new();
    let params = Vector::from_slice(&[imgcodecs::IMWRITE_JPEG_QUALITY, JPEG_QUALITY]);
    imgcodecs::imencode(".jpg", &mat_of(still)?, &mut buf, &params)?;
    let bgr = image_file::decode(std::path::Path::new("still.jpg"), buf.as_slice())?;
    let s = frame_w as f64 / bgr.cols() as f64;
    let mut out = Mat::default();
    imgproc::resize(&bgr, &mut out, Size::default(), s, s, imgproc::INTER_AREA)?;
    Ok(out)
}

/// Frame against still on every built-in scene, for each detector.
pub fn agreement() -> anyhow::Result<Vec<Agreement>> {
    let renderer = Renderer::new()?;
    let mut rows = Vec::new();
    let mut pipelines: Vec<(String, Pipeline)> = detectors()
        .into_iter()
        .map(|(n, c)| Ok((n, Pipeline::new(c)?)))
        .collect::<anyhow::Result<_>>()?;
    for (name, _) in BUILTIN {
        let scene = Scene::builtin(name).context("built in")??;
        let style = Style::builtin(crate::bench::search::style_for(name)).context("style")?;
        let pose = oracle::search(&scene, &style).pose;
        let world = World::at(&scene, 0.0);
        let cam = Camera::new(&scene.camera, pose);
        let mut frame = Image::new(cam.width, cam.height);
        renderer.render(&cam, &world, &mut frame);
        let big = cam.resized(STILL.0, STILL.1);
        let mut still = Image::new(big.width, big.height);
        renderer.render(&big, &world, &mut still);
        let frame_mat = mat_of(&frame)?;
        let still_mat = as_station_sees(&still, cam.width)?;
        for (detector, pipeline) in pipelines.iter_mut() {
            pipeline.set_circles(style.circles);
            let f = pipeline.still(&frame_mat)?.layout();
            let s = pipeline.still(&still_mat)?.layout();
            let (fe, se) = (score(&f, &style).e, score(&s, &style).e);
            rows.push(Agreement {
                scene: name.to_string(),
                detector: detector.clone(),
                frame: (cam.width, cam.height),
                frame_e: fe,
                still_e: se,
                diff: (se - fe).abs(),
                subjects: (f.subjects.len(), s.subjects.len()),
            });
        }
    }
    Ok(rows)
}

/// Both measurements, `n` captures for the speed.
pub fn run(n: usize) -> anyhow::Result<Report> {
    Ok(Report {
        agreement: agreement()?,
        speed: speed(n)?,
    })
}

/// The report as tables.
pub fn table(r: &Report) -> String {
    let s = &r.speed;
    let mut out = format!(
        "trigger to still on disk, {} captures of a {}x{} JPEG ({} bytes) over MAVLink FTP:\n  downloaded: median {:.0} ms, p95 {:.0} ms, max {:.0} ms\n  on disk:    median {:.0} ms, p95 {:.0} ms, max {:.0} ms\n\n",
        s.captures, STILL.0, STILL.1, s.bytes,
        s.download_ms.median, s.download_ms.p95, s.download_ms.max,
        s.on_disk_ms.median, s.on_disk_ms.p95, s.on_disk_ms.max,
    );
    out.push_str(&format!(
        "{:<12} {:<8} {:>9} {:>8} {:>8} {:>7} {:>9}\n",
        "scene", "detector", "frame", "frame E", "still E", "|diff|", "subjects"
    ));
    for a in &r.agreement {
        out.push_str(&format!(
            "{:<12} {:<8} {:>9} {:>8.3} {:>8.3} {:>7.3} {:>9}\n",
            a.scene,
            a.detector,
            format!("{}x{}", a.frame.0, a.frame.1),
            a.frame_e,
            a.still_e,
            a.diff,
            format!("{}/{}", a.subjects.0, a.subjects.1)
        ));
    }
    out.trim_end().to_string()
}
