//! `skyframe bench search`: every built-in scene x strategy x detector, flown headless
//! with a fixed seed, beside the oracle's best E for the scene and style; then every
//! scene again with the servo and a camera fixed to the airframe (the AR.Drone's and the
//! Tello's), on the simulator's AR.Drone airframe.

use crate::compose::Style;
use crate::config::settings::StrategyKind;
use crate::drone::{Mount, Pose};
use crate::flight::headless::{self, HeadlessOptions};
use crate::record::photos::PhotoStore;
use crate::setup::{self, SimFlight};
use crate::sim::oracle;
use crate::sim::scene::{Scene, BUILTIN};
use crate::vision::Detector;
use crate::vision::PipelineConfig;
use anyhow::Context;
use serde::Serialize;

/// The style each built-in scene is flown with.
pub fn style_for(scene: &str) -> &'static str {
    match scene {
        "two-friends" | "group" => "group",
        "circles" => "validation",
        _ => "single-thirds",
    }
}

/// One flight.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Scene.
    pub scene: String,
    /// Style.
    pub style: String,
    /// Strategy.
    pub strategy: String,
    /// Detector.
    pub detector: String,
    /// The camera's mount.
    pub mount: String,
    /// Whether the simulator flew a pitch gimbal the servo tilts.
    pub gimbal: bool,
    /// Whether the flight starts off the best view's height (a scene whose best view
    /// needs a vertical move: `-low` and `-high`, and `-best-low` and `-best-high`).
    pub vertical: bool,
    /// Whether it starts at the oracle's best pose moved up or down, so that the
    /// vertical move is the only one the view needs (`-best-low`, `-best-high`).
    pub from_best: bool,
    /// Height changed from the start of the search to the capture, m.
    pub climb_m: f64,
    /// Seed.
    pub seed: u64,
    /// Whether it captured.
    pub captured: bool,
    /// Flight seconds from auto start to capture.
    pub time_to_capture_s: Option<f64>,
    /// E at capture (or at the end).
    #[serde(rename = "final_E")]
    pub final_e: f64,
    /// The oracle's best E for the scene and style.
    #[serde(rename = "oracle_E")]
    pub oracle_e: f64,
    /// Most sign changes on one axis after E first exceeded tau.
    pub max_sign_changes: u32,
    /// Path flown, m.
    pub path_m: f64,
}

/// A strategy's summary.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Strategy.
    pub strategy: String,
    /// The camera's mount.
    pub mount: String,
    /// Whether the simulator flew a pitch gimbal the servo tilts.
    pub gimbal: bool,
    /// Flights that captured.
    pub captured: usize,
    /// Flights.
    pub runs: usize,
    /// Median time to capture over the captured flights.
    pub median_time_to_capture_s: Option<f64>,
    /// Median of final E / oracle E.
    pub median_final_over_oracle: f64,
}

/// The servo with the gimbal against the servo by throttle alone, on one set of scenes.
#[derive(Debug, Clone, Serialize)]
pub struct TiltSummary {
    /// The scenes: `vertical` (started off the scene's start height), `vertical, from
    /// the best view` (the best pose, moved up or down) or `rest`.
    pub scenes: String,
    /// Flights of each.
    pub runs: usize,
    /// Median time to capture by throttle alone, s.
    pub throttle_s: Option<f64>,
    /// Median time to capture with the gimbal, s.
    pub tilt_s: Option<f64>,
    /// Their ratio (the target: at most 0.7 on the vertical scenes, at most 1 on the rest).
    pub ratio: Option<f64>,
    /// Median |height change| to capture by throttle alone, m.
    pub throttle_climb_m: f64,
    /// Median |height change| to capture with the gimbal, m.
    pub tilt_climb_m: f64,
    /// The lowest final E / oracle E (the oracle with the tilt) with the gimbal.
    pub tilt_min_final_over_oracle: f64,
    /// Flights with the gimbal that captured.
    pub tilt_captured: usize,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct SearchReport {
    /// Every flight.
    pub rows: Vec<Row>,
    /// Per strategy.
    pub summary: Vec<Summary>,
    /// The servo with the gimbal against the servo by throttle alone.
    pub tilt: Vec<TiltSummary>,
}

/// The servo's rows with the camera stabilised (no body mount), by throttle alone and
/// with the gimbal, on the `vertical` scenes (those `from_best` or not) or the rest.
fn tilt_summary(rows: &[Row], vertical: bool, from_best: bool) -> TiltSummary {
    let servo = |gimbal: bool| -> Vec<&Row> {
        rows.iter()
            .filter(|r| {
                r.strategy == StrategyKind::Servo.name()
                    && r.mount == Mount::Gimbal.name()
                    && r.gimbal == gimbal
                    && r.vertical == vertical
                    && r.from_best == from_best
            })
            .collect()
    };
    let (throttle, tilt) = (servo(false), servo(true));
    let time = |v: &[&Row]| median(v.iter().filter_map(|r| r.time_to_capture_s).collect());
    let climb = |v: &[&Row]| median(v.iter().map(|r| r.climb_m.abs()).collect()).unwrap_or(0.0);
    let (throttle_s, tilt_s) = (time(&throttle), time(&tilt));
    TiltSummary {
        scenes: match (vertical, from_best) {
            (false, _) => "rest",
            (true, false) => "vertical",
            (true, true) => "vertical, from the best view",
        }
        .into(),
        runs: tilt.len(),
        throttle_s,
        tilt_s,
        ratio: throttle_s.zip(tilt_s).map(|(a, b)| b / a.max(1e-9)),
        throttle_climb_m: climb(&throttle),
        tilt_climb_m: climb(&tilt),
        tilt_min_final_over_oracle: tilt
            .iter()
            .map(|r| r.final_e / r.oracle_e.max(1e-9))
            .fold(f64::INFINITY, f64::min),
        tilt_captured: tilt.iter().filter(|r| r.captured).count(),
    }
}

/// Runs `f` on every item of `work`, `at_once` at a time, and returns the results in
/// the order of `work` (each gets its index too).
pub fn parallel<T: Sync, R: Send>(
    work: &[T],
    at_once: usize,
    f: impl Fn(usize, &T) -> anyhow::Result<R> + Sync,
) -> Vec<anyhow::Result<R>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: Vec<std::sync::Mutex<Option<anyhow::Result<R>>>> =
        work.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..at_once.clamp(1, work.len().max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(item) = work.get(i) else { break };
                let r = f(i, item);
                *done[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
    });
    done.into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| Err(anyhow::anyhow!("a flight did not finish")))
        })
        .collect()
}

/// The median, `None` of nothing.
pub fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

/// One headless flight of `scene` with `strategy` and `detector`.
pub fn fly(
    scene: &Scene,
    strategy: StrategyKind,
    detector: Detector,
    seed: u64,
    max_time: f64,
    photos: &PhotoStore,
) -> anyhow::Result<headless::FlightReport> {
    let style = style_for(&scene.name);
    fly_with(
        scene, style, strategy, detector, seed, max_time, photos, false,
    )
}

/// One headless flight, on a simulator with a pitch gimbal (the profile's default rate,
/// the emulators' model) when `gimbal`.
#[allow(clippy::too_many_arguments)]
pub fn fly_with(
    scene: &Scene,
    style_name: &str,
    strategy: StrategyKind,
    detector: Detector,
    seed: u64,
    max_time: f64,
    photos: &PhotoStore,
    gimbal: bool,
) -> anyhow::Result<headless::FlightReport> {
    let mut tuning = crate::setup::Tuning::default();
    tuning.gimbal.simulated = gimbal;
    let style = Style::builtin(style_name).context("unknown style")?;
    let flight = SimFlight {
        scene: scene.clone(),
        style,
        strategy,
        detector,
        seed,
        start: None,
        vision: PipelineConfig::default(),
        realtime: false,
        tuning,
        faults: Default::default(),
    };
    Ok(setup::fly(
        &flight,
        Some(photos.clone()),
        &HeadlessOptions {
            max_time,
            trace: None,
            captures: 1,
            look_while_landing: false,
        },
    )?)
}

/// One flight of the bench: what it flies, and the oracle's E beside it.
struct Job {
    scene: Scene,
    strategy: StrategyKind,
    mount: Mount,
    gimbal: bool,
    vertical: bool,
    from_best: bool,
    style: &'static str,
    detector: Detector,
    oracle_e: f64,
}

/// How far the `-low` and `-high` variants start below and above the scene's start,
/// and the `-best-low` and `-best-high` ones below and above the oracle's best pose, m.
const VERTICAL_OFFSETS: [(&str, f64); 2] = [("low", -0.6), ("high", 0.9)];

/// The scene started `dz` off its own start height (kept inside its volume), named
/// `NAME-WHICH`.
fn started_off(scene: &Scene, which: &str, dz: f64) -> Scene {
    let mut s = scene.clone();
    let v = s.volume;
    s.start.z = (s.start.z + dz).clamp(v.min[2] + 0.3, v.max[2] - 0.3);
    s.name = format!("{}-{which}", scene.name);
    s
}

/// The scene started at `best` (the oracle's pose) moved `dz` up or down (kept inside
/// its volume), named `NAME-best-WHICH`: a view whose only move to its best is vertical.
fn started_off_best(scene: &Scene, best: Pose, which: &str, dz: f64) -> Scene {
    let mut s = scene.clone();
    let v = s.volume;
    s.start = Pose {
        z: (best.z + dz).clamp(v.min[2] + 0.3, v.max[2] - 0.3),
        ..best
    };
    s.name = format!("{}-best-{which}", scene.name);
    s
}

/// Each strategy with the mount it is flown with, and whether the simulator has a
/// pitch gimbal.
type Runs = Vec<(StrategyKind, Mount, bool)>;

/// The flights, in the order the report lists them.
fn jobs(detectors: &[Detector]) -> anyhow::Result<(Vec<Job>, Runs)> {
    let runs = StrategyKind::ALL
        .into_iter()
        .map(|k| (k, Mount::Gimbal, false))
        .chain([
            (StrategyKind::Servo, Mount::Body, false),
            (StrategyKind::Servo, Mount::Gimbal, true),
        ]);
    let runs: Runs = runs.collect();
    let mut jobs = Vec::new();
    for (name, _) in BUILTIN {
        let mut scene = Scene::builtin(name).context("missing scene")??;
        let style = Style::builtin(style_for(name)).context("unknown style")?;
        let best = oracle::search(&scene, &style);
        let oracle_e = best.e_best;
        let oracle_tilted =
            oracle::search_tilted(&scene, &style, crate::drone::GIMBAL_PITCH_RANGE_DEG).e_best;
        for &(strategy, mount, gimbal) in &runs {
            scene.camera.mount = mount;
            for &detector in detectors {
                jobs.push(Job {
                    scene: scene.clone(),
                    strategy,
                    mount,
                    gimbal,
                    vertical: false,
                    from_best: false,
                    style: style_for(name),
                    detector,
                    oracle_e: if gimbal { oracle_tilted } else { oracle_e },
                });
            }
        }
        // Started too low or too high: the best view needs a vertical move (from the
        // scene's start, with the moves it needs besides; from the best pose, alone).
        // Flown by the servo by throttle alone and with the gimbal.
        scene.camera.mount = Mount::Gimbal;
        let offsets = VERTICAL_OFFSETS.iter().flat_map(|&(which, dz)| {
            [
                (false, started_off(&scene, which, dz)),
                (true, started_off_best(&scene, best.pose, which, dz)),
            ]
        });
        for (from_best, off) in offsets.collect::<Vec<_>>() {
            for gimbal in [false, true] {
                for &detector in detectors {
                    jobs.push(Job {
                        scene: off.clone(),
                        strategy: StrategyKind::Servo,
                        mount: Mount::Gimbal,
                        gimbal,
                        vertical: true,
                        from_best,
                        style: style_for(name),
                        detector,
                        oracle_e: if gimbal { oracle_tilted } else { oracle_e },
                    });
                }
            }
        }
    }
    Ok((jobs, runs))
}

/// A rough rank of how long a flight takes: the cascade's are the slow ones, and of
/// those the searches that fly a minute or more (simplex, and Algorithm 1 where it never
/// converges) the slowest.
fn expected_cost(job: &Job) -> u32 {
    let detector = match job.detector {
        Detector::Haar => 10,
        Detector::Yunet => 6,
        Detector::Truth => 1,
    };
    let strategy = match job.strategy {
        StrategyKind::Servo => 1,
        _ => 8,
    };
    detector * strategy
}

fn row(job: &Job, photos: &std::path::Path, max_time: f64) -> anyhow::Result<Row> {
    let store = PhotoStore::open(photos)?;
    let r = fly_with(
        &job.scene,
        job.style,
        job.strategy,
        job.detector,
        1,
        max_time,
        &store,
        job.gimbal,
    )?;
    Ok(Row {
        scene: r.scene,
        style: r.style,
        strategy: r.strategy,
        detector: r.detector,
        mount: job.mount.name().into(),
        gimbal: job.gimbal,
        vertical: job.vertical,
        from_best: job.from_best,
        climb_m: r.end[2] - r.start[2],
        seed: 1,
        captured: r.captured,
        time_to_capture_s: r.time_to_capture_s,
        final_e: r.final_score.map_or(0.0, |s| s.score.e),
        oracle_e: job.oracle_e,
        max_sign_changes: r.sign_changes_after_tau.into_iter().max().unwrap_or(0),
        path_m: r.path_m,
    })
}

/// Flies everything, `jobs` flights at a time (each is seeded and waits for its own
/// vision, so the rows are the same whatever `jobs` is); photos go to a temporary
/// folder, one subfolder a flight, removed afterwards.
pub fn run(
    max_time: f64,
    jobs_at_once: usize,
    detectors: &[Detector],
) -> anyhow::Result<SearchReport> {
    let tmp = std::env::temp_dir().join(format!("skyframe-bench-search-{}", std::process::id()));
    let (jobs, runs) = jobs(detectors)?;
    // The longest flights go first, so that no core is left idle at the end while one
    // long flight finishes; each row still goes back to its place in the report.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(expected_cost(&jobs[i])));
    let flown = parallel(&order, jobs_at_once, |_, &i| {
        row(&jobs[i], &tmp.join(format!("{i:03}")), max_time)
    });
    let mut placed: Vec<Option<anyhow::Result<Row>>> = jobs.iter().map(|_| None).collect();
    for (&i, r) in order.iter().zip(flown) {
        placed[i] = Some(r);
    }
    let rows = placed
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(anyhow::anyhow!("a flight did not finish"))))
        .collect::<anyhow::Result<Vec<Row>>>();
    let _ = std::fs::remove_dir_all(&tmp);
    let rows = rows?;
    let summary = runs
        .iter()
        .map(|(k, m, g)| {
            let mine: Vec<&Row> = rows
                .iter()
                .filter(|r| {
                    !r.vertical && r.strategy == k.name() && r.mount == m.name() && r.gimbal == *g
                })
                .collect();
            Summary {
                strategy: k.name().into(),
                mount: m.name().into(),
                gimbal: *g,
                captured: mine.iter().filter(|r| r.captured).count(),
                runs: mine.len(),
                median_time_to_capture_s: median(
                    mine.iter().filter_map(|r| r.time_to_capture_s).collect(),
                ),
                median_final_over_oracle: median(
                    mine.iter()
                        .map(|r| r.final_e / r.oracle_e.max(1e-9))
                        .collect(),
                )
                .unwrap_or(0.0),
            }
        })
        .collect();
    let tilt = vec![
        tilt_summary(&rows, true, false),
        tilt_summary(&rows, true, true),
        tilt_summary(&rows, false, false),
    ];
    Ok(SearchReport {
        rows,
        summary,
        tilt,
    })
}

/// The mount as the tables write it: `tilt` for a gimbal the servo tilts.
fn mount_label(mount: &str, gimbal: bool) -> &str {
    if gimbal {
        "tilt"
    } else {
        mount
    }
}

/// The report as tables.
pub fn table(r: &SearchReport) -> String {
    let mut out = format!(
        "{:<12} {:<14} {:<11} {:<6} {:<6} {:>8} {:>8} {:>7} {:>7} {:>6} {:>6}\n",
        "scene",
        "style",
        "strategy",
        "det",
        "mount",
        "captured",
        "time_s",
        "final_E",
        "oracle",
        "ratio",
        "flips"
    );
    for row in &r.rows {
        out.push_str(&format!(
            "{:<12} {:<14} {:<11} {:<6} {:<6} {:>8} {:>8} {:>7.4} {:>7.4} {:>6.3} {:>6}\n",
            row.scene,
            row.style,
            row.strategy,
            row.detector,
            mount_label(&row.mount, row.gimbal),
            if row.captured { "yes" } else { "no" },
            row.time_to_capture_s
                .map_or("-".into(), |t| format!("{t:.1}")),
            row.final_e,
            row.oracle_e,
            row.final_e / row.oracle_e.max(1e-9),
            row.max_sign_changes
        ));
    }
    // The summary's table: its own columns, formatted as the rows' above are.
    out.push_str("\nstrategy    mount   captured  median time_s  median final/oracle\n");
    for s in &r.summary {
        out.push_str(&format!(
            "{:<11} {:<6} {:>4}/{:<4} {:>13} {:>20.3}\n",
            s.strategy,
            mount_label(&s.mount, s.gimbal),
            s.captured,
            s.runs,
            s.median_time_to_capture_s
                .map_or("-".into(), |t| format!("{t:.1}")),
            s.median_final_over_oracle
        ));
    }
    out.push_str(
        "\nservo with the gimbal (tilt) against by throttle alone (the camera stabilised)\n\
         scenes                        runs  throttle_s  tilt_s  ratio  climb_m throttle/tilt  tilt captured  tilt min final/oracle\n",
    );
    let secs = |t: Option<f64>| t.map_or("-".into(), |t| format!("{t:.2}"));
    for t in &r.tilt {
        out.push_str(&format!(
            "{:<29} {:>4} {:>11} {:>7} {:>6} {:>8.2}/{:<11.2} {:>7}/{:<5} {:>22.3}\n",
            t.scenes,
            t.runs,
            secs(t.throttle_s),
            secs(t.tilt_s),
            t.ratio.map_or("-".into(), |x| format!("{x:.2}")),
            t.throttle_climb_m,
            t.tilt_climb_m,
            t.tilt_captured,
            t.runs,
            t.tilt_min_final_over_oracle
        ));
    }
    out.trim_end().to_string()
}
