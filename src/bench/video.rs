//! `skyframe bench video`: each emulator's video over loopback into its link, as the
//! ground station receives it. Latency is from the moment the simulator rendered a frame
//! to the moment the link handed it over decoded; frames are matched by order from the
//! first key frame the link decoded, and any frame sent but not decoded counts as lost.

use crate::config::profiles::{self, Rates};
use crate::drone::LinkKind;
use crate::sim::emulate::{EmulatorOptions, FrameLog, Protocol};
use crate::sim::scene::Scene;
use anyhow::Context;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One protocol's figures.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// The protocol.
    pub protocol: String,
    /// Frame size.
    pub width: u32,
    /// Frame size.
    pub height: u32,
    /// Seconds measured.
    pub seconds: f64,
    /// Frames the emulator sent in that time.
    pub sent: usize,
    /// Frames the link decoded of those.
    pub decoded: usize,
    /// Sent but never decoded.
    pub lost: usize,
    /// Decoded frames per second.
    pub fps: f64,
    /// Render to decoded, ms.
    pub latency_ms: crate::bench::ui::Spread,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// One row per protocol.
    pub rows: Vec<Row>,
}

fn measure(protocol: Protocol, kind: LinkKind, rates: Rates, seconds: f64) -> anyhow::Result<Row> {
    let log: FrameLog = Arc::default();
    let opts = EmulatorOptions {
        frame_log: Some(log.clone()),
        ..EmulatorOptions::loopback(Scene::builtin("portrait").expect("built in")?, 1)
    };
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = std::sync::mpsc::channel();
    let s = stop.clone();
    let emu = std::thread::spawn(move || protocol.serve(&opts, s, Some(tx)));
    rx.recv()
        .context("the emulator did not start (its ports busy?)")?;
    let mut link = crate::link::connect(kind, "127.0.0.1", rates, None)?;
    // (decoded frame number, when the link had it, width, height)
    let mut got: Vec<(u64, Instant, u32, u32)> = Vec::new();
    let warm = Instant::now() + Duration::from_secs(2);
    let end = warm + Duration::from_secs_f64(seconds);
    while Instant::now() < end {
        if let Some(f) = link.frame() {
            got.push((f.index, Instant::now(), f.image.width(), f.image.height()));
        }
        // Telemetry keeps the links' keep-alives honest; not measured.
        let _ = link.telemetry();
        std::thread::sleep(Duration::from_micros(500));
    }
    stop.store(true, Ordering::SeqCst);
    let _ = emu.join();
    let sent = log.lock().clone();
    let (first_index, first_at, w, h) = *got.first().context("no frame was decoded")?;
    // The first decoded frame is the newest key frame sent before it arrived.
    let start = sent
        .iter()
        .rposition(|s| s.key && s.sent <= first_at)
        .context("no key frame before the first decoded frame")?;
    let window: Vec<_> = sent[start..]
        .iter()
        .filter(|s| s.taken >= warm && s.taken < end)
        .collect();
    let mut lat = Vec::new();
    let mut decoded_n = 0;
    for (idx, at, _, _) in &got {
        let k = start + (*idx - first_index) as usize;
        let Some(s) = sent.get(k) else { continue };
        if s.taken >= warm && s.taken < end {
            decoded_n += 1;
            lat.push(at.duration_since(s.taken).as_secs_f64() * 1e3);
        }
    }
    // Frames polled away between two polls are decoded but unseen: count them by index.
    let seen_max = got.iter().map(|g| g.0).max().unwrap_or(0);
    let in_window_decoded = window
        .iter()
        .filter(|s| {
            (s.index as usize) < sent[start].index as usize + (seen_max - first_index + 1) as usize
        })
        .count();
    if lat.is_empty() {
        return Err(anyhow::anyhow!(
            "no decoded frame fell in the measured window"
        ));
    }
    Ok(Row {
        protocol: format!("{protocol:?}").to_lowercase(),
        width: w,
        height: h,
        seconds,
        sent: window.len(),
        decoded: in_window_decoded,
        lost: window.len().saturating_sub(in_window_decoded),
        fps: decoded_n as f64 / seconds,
        latency_ms: crate::bench::ui::spread(lat),
    })
}

/// Measures every protocol for `seconds` each.
pub fn run(seconds: f64) -> anyhow::Result<Report> {
    let rates = |p: &str| {
        profiles::load(p)
            .map(|p| p.rates)
            .map_err(anyhow::Error::from)
    };
    Ok(Report {
        rows: vec![
            measure(
                Protocol::Ardrone,
                LinkKind::Ardrone,
                rates("ardrone")?,
                seconds,
            )?,
            measure(Protocol::Tello, LinkKind::Tello, rates("tello")?, seconds)?,
            measure(
                Protocol::Mavlink,
                LinkKind::Mavlink,
                rates("mavlink-ardupilot")?,
                seconds,
            )?,
        ],
    })
}

/// The report as a table.
pub fn table(r: &Report) -> String {
    let mut out = format!(
        "{:<9} {:>9} {:>6} {:>6} {:>7} {:>5} {:>6} {:>8} {:>8} {:>8}\n",
        "protocol", "size", "secs", "sent", "decoded", "lost", "fps", "median", "p95", "max"
    );
    for row in &r.rows {
        out.push_str(&format!(
            "{:<9} {:>9} {:>6.0} {:>6} {:>7} {:>5} {:>6.1} {:>6.1}ms {:>6.1}ms {:>6.1}ms\n",
            row.protocol,
            format!("{}x{}", row.width, row.height),
            row.seconds,
            row.sent,
            row.decoded,
            row.lost,
            row.fps,
            row.latency_ms.median,
            row.latency_ms.p95,
            row.latency_ms.max
        ));
    }
    out.trim_end().to_string()
}
