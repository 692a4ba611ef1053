//! `skyframe bench ui`: what the ground station costs. The time to draw one screen at
//! 200x60 (preview encoding excluded), the bytes sent to the terminal per second with
//! the halfblocks preview at 160x48 at the default preview rate, and the latency from
//! the abort key to the hover command leaving the flight core.

use crate::drone::{Frame, Stick, Telemetry};
use crate::flight::headless::TICK_HZ;
use crate::flight::live::LiveFlight;
use crate::flight::{Intent, Mode, Phase, Snapshot};
use crate::link::{Link, LinkError};
use crate::setup::{core_on, sim_core, sim_options, SimFlight};
use crate::sim::scene::Scene;
use crate::ui::app::App;
use crate::ui::keymap::KeyMap;
use crate::ui::preview::{Painter, PreviewMode, Rendered, Request};
use crate::ui::styles::Palette;
use crate::ui::view;
use crate::vision::Detector;
use anyhow::Context;
use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use parking_lot::Mutex;
use ratatui::backend::CrosstermBackend;
use ratatui::Terminal;
use serde::Serialize;
use std::io::Write;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Milliseconds: median, 95th percentile, largest.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The spread of a list of milliseconds.
pub fn spread(mut v: Vec<f64>) -> Spread {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    Spread {
        median: at(0.5),
        p95: at(0.95),
        max: at(1.0),
    }
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Screens drawn for the draw timing.
    pub draws: usize,
    /// One screen at 200x60, preview encoding excluded, ms.
    pub draw_ms_200x60: Spread,
    /// Simulated seconds of the byte count.
    pub seconds: f64,
    /// Preview frames per second.
    pub preview_rate_hz: f64,
    /// Bytes to the terminal per second, halfblocks preview, 160x48.
    pub bytes_per_s_halfblocks_160x48: f64,
    /// The same with the ASCII preview.
    pub bytes_per_s_ascii_160x48: f64,
    /// Abort trials.
    pub aborts: usize,
    /// Abort key to hover command at the link, ms.
    pub abort_to_hover_ms: Spread,
}

/// Counts bytes written.
#[derive(Clone, Default)]
struct Counter(Arc<Mutex<u64>>);

impl Write for Counter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        *self.0.lock() += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn flight() -> anyhow::Result<SimFlight> {
    Ok(SimFlight::new(
        Scene::builtin("portrait").expect("built in")?,
        crate::compose::Style::builtin("single-thirds").expect("built in"),
        crate::config::settings::StrategyKind::Servo,
        Detector::Haar,
    ))
}

/// Flies the portrait scene headless for `seconds` and keeps every tick's snapshot.
fn snapshots(seconds: f64) -> anyhow::Result<Vec<Snapshot>> {
    let mut core = sim_core(&flight()?)?;
    let rx = core.subscribe();
    // The screen's log panel: the events read from the stream so far, as the UI keeps.
    let mut log = core.event_log().reader();
    let mut events = Vec::new();
    core.handle(Intent::Arm);
    core.handle(Intent::TakeOff);
    let dt = 1.0 / TICK_HZ;
    let mut out = Vec::new();
    let mut auto = false;
    while out.len() < (seconds * TICK_HZ) as usize {
        core.link_mut().advance(dt)?;
        core.tick(dt);
        if !auto && core.mode() == Mode::Manual {
            core.handle(Intent::StartAuto);
            auto = true;
        }
        if core.phase() == Phase::Holding {
            // Keep the screen busy: search again.
            core.handle(Intent::StopAuto);
            core.handle(Intent::StartAuto);
        }
        events.extend(log.read());
        out.push(Snapshot {
            events: events.clone(),
            ..Snapshot::clone(&rx.borrow())
        });
    }
    Ok(out)
}

fn app(first: &Snapshot, mode: PreviewMode) -> App {
    App::new(KeyMap::default(), first.clone(), vec![mode])
}

fn palette() -> anyhow::Result<Palette> {
    crate::config::themes::load("dark", false)
        .map(Palette::new)
        .context("the shipped theme `dark` does not load")
}

fn painter(p: &Palette) -> Painter {
    Painter {
        picker: ratatui_image::picker::Picker::halfblocks(),
        sixel_max: None,
        colors: p.theme.overlay,
    }
}

fn request(app: &App, area: ratatui::layout::Rect) -> Option<Request> {
    app.preview_request(area.width, area.height)
}

/// Draw time per screen at 200x60 with a halfblocks preview made beforehand.
fn draw_times(snaps: &[Snapshot]) -> anyhow::Result<Vec<f64>> {
    let p = palette()?;
    let painter = painter(&p);
    let backend = CrosstermBackend::new(std::io::sink());
    let mut term = Terminal::with_options(
        backend,
        ratatui::TerminalOptions {
            viewport: ratatui::Viewport::Fixed(ratatui::layout::Rect::new(0, 0, 200, 60)),
        },
    )?;
    let mut app = app(&snaps[0], PreviewMode::Halfblocks);
    let mut rendered: Option<Rendered> = None;
    let mut area = None;
    let mut times = Vec::new();
    for (i, s) in snaps.iter().enumerate() {
        app.on_snapshot(s.clone());
        if i % 6 == 0 {
            // A new preview every 6 ticks (5 per second), made outside the timing.
            rendered = area
                .and_then(|a| request(&app, a))
                .and_then(|r| painter.render(&r));
        }
        let t0 = Instant::now();
        term.draw(|f| area = view::draw(f, &app, rendered.as_ref(), &p))?;
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(times)
}

/// Bytes written per simulated second at 160x48, drawing at most every 33 ms and a new
/// preview at `rate_hz`, as the live loop does.
fn bytes_per_second(snaps: &[Snapshot], mode: PreviewMode, rate_hz: f64) -> anyhow::Result<f64> {
    let p = palette()?;
    let painter = painter(&p);
    let counter = Counter::default();
    let mut term = Terminal::with_options(
        CrosstermBackend::new(counter.clone()),
        ratatui::TerminalOptions {
            viewport: ratatui::Viewport::Fixed(ratatui::layout::Rect::new(0, 0, 160, 48)),
        },
    )?;
    let mut app = app(&snaps[0], mode);
    let mut rendered = None;
    let mut area = None;
    let (mut next_draw, mut next_preview) = (0.0, 0.0);
    for s in snaps {
        let t = s.t;
        app.on_snapshot(s.clone());
        if t >= next_preview {
            rendered = area
                .and_then(|a| request(&app, a))
                .and_then(|r| painter.render(&r));
            next_preview = t + 1.0 / rate_hz;
        }
        if t >= next_draw {
            term.draw(|f| area = view::draw(f, &app, rendered.as_ref(), &p))?;
            next_draw = t + 0.033;
        }
    }
    let secs = snaps.last().map_or(1.0, |s| s.t) - snaps[0].t;
    let bytes = *counter.0.lock() as f64;
    Ok(bytes / secs.max(1e-9))
}

/// A link that notes the time of every stick sent through it.
struct Probe {
    inner: Box<dyn Link>,
    sent: Arc<Mutex<Vec<(Instant, Stick)>>>,
}

impl Link for Probe {
    fn describe(&self) -> String {
        self.inner.describe()
    }
    fn takeoff(&mut self) -> Result<(), LinkError> {
        self.inner.takeoff()
    }
    fn land(&mut self) -> Result<(), LinkError> {
        self.inner.land()
    }
    fn emergency(&mut self) -> Result<(), LinkError> {
        self.inner.emergency()
    }
    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        self.sent.lock().push((Instant::now(), stick));
        self.inner.send(stick)
    }
    fn telemetry(&mut self) -> Option<Telemetry> {
        self.inner.telemetry()
    }
    fn frame(&mut self) -> Option<Frame> {
        self.inner.frame()
    }
    fn advance(&mut self, dt: f64) -> Result<(), LinkError> {
        self.inner.advance(dt)
    }
    fn now(&self) -> f64 {
        self.inner.now()
    }
}

/// Abort key to hover at the link, on the live flight thread in real time.
fn abort_latencies(trials: usize) -> anyhow::Result<Vec<f64>> {
    let mut f = flight()?;
    f.realtime = true;
    let sim = crate::sim::link::SimLink::new(f.scene.clone(), sim_options(&f))?;
    let truth = sim.truth_source();
    let sent = Arc::new(Mutex::new(Vec::new()));
    let probe = Probe {
        inner: Box::new(sim),
        sent: sent.clone(),
    };
    let core = core_on(&f, Box::new(probe), truth)?;
    let live = LiveFlight::spawn(core);
    let rx = live.snapshots();
    let mut app = App::new(
        KeyMap::default(),
        Snapshot::clone(&rx.borrow()),
        vec![PreviewMode::Off],
    );
    let wait_mode = |m: Mode, secs: f64| {
        let until = Instant::now() + Duration::from_secs_f64(secs);
        while Instant::now() < until {
            if rx.borrow().mode == m {
                return true;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        false
    };
    live.send(Intent::Arm);
    live.send(Intent::TakeOff);
    if !wait_mode(Mode::Manual, 20.0) {
        return Err(anyhow::anyhow!("the simulated drone did not take off"));
    }
    let space = KeyEvent::new(KeyCode::Char(' '), KeyModifiers::NONE);
    let mut out = Vec::new();
    let mut rng = crate::sim::rng::Rng::new(7);
    for _ in 0..trials {
        live.send(Intent::StartAuto);
        wait_mode(Mode::Auto, 2.0);
        // Abort at a random moment within a tick.
        std::thread::sleep(Duration::from_secs_f64(0.4 + rng.unit() * 0.1));
        app.on_snapshot(Snapshot::clone(&rx.borrow()));
        let t0 = Instant::now();
        for intent in app.on_key(&space) {
            live.send(intent);
        }
        let until = t0 + Duration::from_secs(1);
        let mut seen = None;
        while Instant::now() < until && seen.is_none() {
            seen = sent
                .lock()
                .iter()
                .find(|(t, s)| *t >= t0 && s.is_hover())
                .map(|(t, _)| *t);
            std::thread::sleep(Duration::from_micros(200));
        }
        let t = seen.context("no hover within 1 s of the abort key")?;
        out.push((t - t0).as_secs_f64() * 1e3);
    }
    live.send(Intent::Land);
    live.finish();
    Ok(out)
}

/// Runs every measurement.
pub fn run(seconds: f64) -> anyhow::Result<Report> {
    crate::vision::use_single_threaded_opencv()?;
    let snaps = snapshots(seconds)?;
    let draws = draw_times(&snaps)?;
    let rate = crate::config::profiles::load("sim")?.preview.rate_hz;
    let hb = bytes_per_second(&snaps, PreviewMode::Halfblocks, rate)?;
    let ascii = bytes_per_second(&snaps, PreviewMode::Ascii, rate)?;
    let aborts = abort_latencies(20)?;
    Ok(Report {
        draws: draws.len(),
        draw_ms_200x60: spread(draws),
        seconds,
        preview_rate_hz: rate,
        bytes_per_s_halfblocks_160x48: hb,
        bytes_per_s_ascii_160x48: ascii,
        aborts: aborts.len(),
        abort_to_hover_ms: spread(aborts),
    })
}

/// The report as a table.
pub fn table(r: &Report) -> String {
    format!(
        "draw one screen 200x60 (preview encoding excluded), {} draws: median {:.2} ms, p95 {:.2} ms, max {:.2} ms\n\
         bytes to the terminal at 160x48, preview {:.1} Hz, {:.0} s of flight: halfblocks {:.0} KB/s, ascii {:.0} KB/s\n\
         abort key to hover at the link, {} trials: median {:.2} ms, p95 {:.2} ms, max {:.2} ms",
        r.draws,
        r.draw_ms_200x60.median,
        r.draw_ms_200x60.p95,
        r.draw_ms_200x60.max,
        r.preview_rate_hz,
        r.seconds,
        r.bytes_per_s_halfblocks_160x48 / 1000.0,
        r.bytes_per_s_ascii_160x48 / 1000.0,
        r.aborts,
        r.abort_to_hover_ms.median,
        r.abort_to_hover_ms.p95,
        r.abort_to_hover_ms.max,
    )
}
