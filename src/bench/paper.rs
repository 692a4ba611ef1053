//! `skyframe bench paper`: the experiments of Xiong et al. 2017's Fig. 6, start to end,
//! each flown by `paper` (Algorithm 1 as printed), `paper-tuned` and `servo`, beside
//! the figures the paper reports. Every style uses the paper's printed region-size
//! peaks (0.10, 0.56, 0.8).

use super::search::median;
use crate::compose::{Style, PAPER_SIZE_PEAKS};
use crate::config::settings::StrategyKind;
use crate::drone::Pose;
use crate::flight::headless::{FlightReport, HeadlessOptions};
use crate::flight::trace::Trace;
use crate::plot::{self, PaperFigure};
use crate::record::photos::PhotoStore;
use crate::setup::{self, SimFlight};
use crate::sim::faults::{Fault, FaultPlan};
use crate::sim::scene::Scene;
use crate::vision::Detector;
use anyhow::Context;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The group scene with a third person who walks in.
const FIG6_GROUP: &str = include_str!("../../profiles/scenes/paper/fig6-group.toml");
/// The group as the paper flew it: two people framed, a third at the left edge of the
/// frame, not yet found.
const FIG6_GROUP_STAGED: &str = include_str!("../../profiles/scenes/paper/fig6-group-staged.toml");

/// The strategies compared, in column order.
pub const STRATEGIES: [StrategyKind; 4] = [
    StrategyKind::Paper,
    StrategyKind::PaperAlg1,
    StrategyKind::PaperTuned,
    StrategyKind::Servo,
];

/// What the paper reports for one experiment: E at the start (when it says), at the
/// first convergence, and after the scene changed (when it does).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Reported {
    /// E where the search started.
    pub start: Option<f64>,
    /// E at convergence.
    pub end: Option<f64>,
    /// E at the second convergence (the group, once the third person is found).
    pub second: Option<f64>,
    /// Whether our flight starts where the paper's did (a row staged otherwise, or
    /// compared with another row of the paper, does not).
    pub same_start: bool,
}

/// One experiment of Fig. 6.
pub struct Experiment {
    /// Its name in the table.
    pub name: &'static str,
    /// Its name in file names (the figures of `--plots`).
    pub slug: &'static str,
    scene: Scene,
    style: &'static str,
    start: Pose,
    faults: &'static [&'static str],
    captures: u32,
    /// The paper's figures.
    pub paper: Reported,
}

/// One flight's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// Experiment.
    pub experiment: String,
    /// Strategy.
    pub strategy: String,
    /// E when auto view finding started.
    #[serde(rename = "start_E")]
    pub start_e: f64,
    /// E of each photo, in order.
    #[serde(rename = "captures_E")]
    pub captures_e: Vec<f64>,
    /// Seconds from auto start to each photo.
    pub captures_s: Vec<f64>,
    /// The subjects each photo shows.
    pub captures_subjects: Vec<usize>,
    /// Whether it took as many photos as the experiment asks.
    pub complete: bool,
    /// E at the end when it did not.
    #[serde(rename = "end_E")]
    pub end_e: f64,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct PaperReport {
    /// The detector.
    pub detector: String,
    /// Seconds each flight was given.
    pub max_time_s: f64,
    /// Every flight.
    pub rows: Vec<Outcome>,
}

fn builtin(name: &str) -> anyhow::Result<Scene> {
    Scene::builtin(name)
        .with_context(|| format!("no scene {name} is built in"))?
        .with_context(|| format!("the built-in scene {name} does not load"))
}

/// The experiments, with the starts that put E where the paper's searches began.
pub fn experiments() -> anyhow::Result<Vec<Experiment>> {
    let circles = builtin("circles")?;
    let portrait = builtin("portrait")?;
    let group = Scene::parse("fig6-group.toml", FIG6_GROUP)?;
    let staged = Scene::parse("fig6-group-staged.toml", FIG6_GROUP_STAGED)?;
    let at = |s: &Scene, yaw_deg: f64| Pose { yaw_deg, ..s.start };
    Ok(vec![
        Experiment {
            name: "circles, pushed mid-search",
            slug: "circles-pushed",
            start: at(&circles, 2.5),
            scene: circles,
            style: "validation",
            faults: &["push@3"],
            captures: 1,
            paper: Reported {
                start: Some(0.486),
                end: Some(0.975),
                second: None,
                same_start: true,
            },
        },
        Experiment {
            name: "one person, single-thirds",
            slug: "one-person-thirds",
            start: at(&portrait, 21.0),
            scene: portrait.clone(),
            style: "single-thirds",
            faults: &[],
            captures: 1,
            paper: Reported {
                start: Some(0.739),
                end: Some(0.952),
                second: None,
                same_start: true,
            },
        },
        Experiment {
            name: "one person, single-center",
            slug: "one-person-center",
            start: at(&portrait, 14.5),
            scene: portrait,
            style: "single-center",
            faults: &[],
            captures: 1,
            // Centring (lambda_point = 0) is the style of Fig. 6's first row, the
            // validation run.
            paper: Reported {
                start: Some(0.486),
                end: Some(0.975),
                second: None,
                same_start: false,
            },
        },
        // The experiments are rows of data: the two group stagings differ in their scene
        // and start, not in code.
        Experiment {
            name: "two people, a third at the left edge",
            slug: "group-staged",
            start: staged.start,
            scene: staged,
            style: "group",
            faults: &[],
            captures: 2,
            paper: Reported {
                start: Some(0.952),
                end: Some(0.952),
                second: Some(0.958),
                same_start: true,
            },
        },
        Experiment {
            name: "two people, a third walks in",
            slug: "group-walk-in",
            start: at(&group, 20.0),
            scene: group,
            style: "group",
            faults: &[],
            captures: 2,
            paper: Reported {
                start: Some(0.952),
                end: Some(0.952),
                second: Some(0.958),
                same_start: false,
            },
        },
    ])
}

/// The experiment's style with the paper's size peaks.
fn style_of(e: &Experiment) -> anyhow::Result<Style> {
    let mut s = Style::builtin(e.style).context("unknown style")?;
    s.size_peaks = PAPER_SIZE_PEAKS.to_vec();
    Ok(s)
}

/// Flies one experiment with one strategy (seed 1), keeping its photos in `photos` and,
/// when asked, its trace in `trace`.
pub fn fly(
    e: &Experiment,
    strategy: StrategyKind,
    detector: Detector,
    max_time: f64,
    photos: &std::path::Path,
    trace: Option<PathBuf>,
) -> anyhow::Result<FlightReport> {
    let faults = e
        .faults
        .iter()
        .map(|f| f.parse::<Fault>())
        .collect::<Result<Vec<_>, _>>()?;
    let flight = SimFlight {
        start: Some(e.start),
        faults: FaultPlan(faults),
        ..SimFlight::new(e.scene.clone(), style_of(e)?, strategy, detector)
    };
    let store = PhotoStore::open(photos)?;
    Ok(setup::fly(
        &flight,
        Some(store),
        &HeadlessOptions {
            max_time,
            trace,
            captures: e.captures,
            look_while_landing: false,
        },
    )?)
}

/// The file a flight's figure goes to in the `--plots` folder.
pub fn figure_path(dir: &Path, e: &Experiment, s: StrategyKind) -> PathBuf {
    dir.join(format!("{}-{}.png", e.slug, s.name()))
}

/// Draws one flight's trace in the paper's layout.
fn draw(
    trace: &Path,
    out: &Path,
    e: &Experiment,
    s: StrategyKind,
    detector: Detector,
) -> anyhow::Result<()> {
    let trace = Trace::read(trace)?;
    let title = format!("{}: {} ({})", e.name, s.name(), detector.name());
    let figure = PaperFigure::of(&trace, title)?;
    Ok(plot::render(&figure, out)?)
}

/// Flies every experiment with every strategy, `jobs` flights at a time; with `plots`,
/// draws each flight into that folder (`figure_path`).
pub fn run(
    detector: Detector,
    max_time: f64,
    jobs: usize,
    plots: Option<&Path>,
) -> anyhow::Result<PaperReport> {
    let tmp = std::env::temp_dir().join(format!("skyframe-bench-paper-{}", std::process::id()));
    let exps = experiments()?;
    let work: Vec<(usize, StrategyKind)> = (0..exps.len())
        .flat_map(|i| STRATEGIES.map(|s| (i, s)))
        .collect();
    let reports = super::search::parallel(&work, jobs, |k, &(i, s)| {
        let e = &exps[i];
        let trace = plots.map(|_| tmp.join(format!("{k:03}.jsonl")));
        let report = fly(
            e,
            s,
            detector,
            max_time,
            &tmp.join(format!("{k:03}")),
            trace.clone(),
        )?;
        if let (Some(dir), Some(trace)) = (plots, trace) {
            draw(&trace, &figure_path(dir, e, s), e, s, detector)?;
        }
        Ok(report)
    });
    let _ = std::fs::remove_dir_all(&tmp);
    let rows = work
        .iter()
        .zip(reports)
        .map(|(&(i, s), r)| {
            let r = r?;
            let e = &exps[i];
            Ok(Outcome {
                experiment: e.name.to_string(),
                strategy: s.name().to_string(),
                start_e: r.start_score.as_ref().map_or(0.0, |x| x.score.e),
                captures_e: r.captures.iter().map(|c| c.e).collect(),
                captures_s: r.captures.iter().map(|c| c.t_s).collect(),
                captures_subjects: r.captures.iter().map(|c| c.subjects).collect(),
                complete: r.captures.len() >= e.captures as usize,
                end_e: r.final_score.as_ref().map_or(0.0, |x| x.score.e),
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(PaperReport {
        detector: detector.name().to_string(),
        max_time_s: max_time,
        rows,
    })
}

fn pair(r: &Reported) -> String {
    let f = |v: Option<f64>| v.map_or("?".to_string(), |x| format!("{x:.3}"));
    let text = match (r.start, r.end, r.second) {
        (None, None, None) => "not reported".into(),
        (s, e, None) => format!("{} -> {}", f(s), f(e)),
        // The paper's group began at its optimum for the two people it had found.
        (Some(s), Some(e), Some(t)) if s == e => {
            format!("{} at the start, then {}", f(Some(s)), f(Some(t)))
        }
        (s, e, Some(t)) => format!("{} -> {}, then {}", f(s), f(e), f(Some(t))),
    };
    if r.same_start {
        text
    } else {
        format!("{text} (started elsewhere here)")
    }
}

/// One flight as the table shows it: start -> each photo's E (and when), or where it
/// ended without one.
fn cell(o: &Outcome, max_time: f64) -> String {
    let mut s = format!("{:.3} ->", o.start_e);
    for ((e, t), n) in o
        .captures_e
        .iter()
        .zip(&o.captures_s)
        .zip(&o.captures_subjects)
    {
        let who = if *n == 1 {
            "1 subject".into()
        } else {
            format!("{n} subjects")
        };
        s.push_str(&format!(" {e:.3} ({t:.1} s, {who})"));
    }
    if !o.complete {
        s.push_str(&format!(
            " no photo, E {:.3} at the end ({max_time:.0} s)",
            o.end_e
        ));
    }
    s
}

/// The seconds to the first photo of `a` and `b` on the experiments where both took
/// one, in experiment order.
pub(crate) fn both_captured(r: &PaperReport, a: StrategyKind, b: StrategyKind) -> Vec<(f64, f64)> {
    let first = |exp: &str, k: StrategyKind| {
        r.rows
            .iter()
            .find(|o| o.experiment == exp && o.strategy == k.name())
            .and_then(|o| o.captures_s.first().copied())
    };
    let mut seen: Vec<&str> = vec![];
    let mut out = vec![];
    for o in &r.rows {
        if seen.contains(&o.experiment.as_str()) {
            continue;
        }
        seen.push(&o.experiment);
        if let (Some(x), Some(y)) = (first(&o.experiment, a), first(&o.experiment, b)) {
            out.push((x, y));
        }
    }
    out
}

/// The report as a Markdown table.
pub fn table(r: &PaperReport, exps: &[Experiment]) -> String {
    let mut out = format!(
        "detector: {}; E start -> E at each photo (seconds from auto start)\n\n| experiment | paper (Fig. 6) | {} |\n| --- | --- |{}\n",
        r.detector,
        STRATEGIES.map(|s| format!("`{}`", s.name())).join(" | "),
        " --- |".repeat(STRATEGIES.len())
    );
    for e in exps {
        let cells: Vec<String> = STRATEGIES
            .iter()
            .map(|s| {
                r.rows
                    .iter()
                    .find(|o| o.experiment == e.name && o.strategy == s.name())
                    .map_or("-".into(), |o| cell(o, r.max_time_s))
            })
            .collect();
        out.push_str(&format!(
            "| {} | {} | {} |\n",
            e.name,
            pair(&e.paper),
            cells.join(" | ")
        ));
    }
    let both = both_captured(r, StrategyKind::Paper, StrategyKind::Servo);
    let paper = median(both.iter().map(|b| b.0).collect());
    let servo = median(both.iter().map(|b| b.1).collect());
    if let (Some(p), Some(s)) = (paper, servo) {
        out.push_str(&format!(
            "\nmedian time to the first photo on the {} rows where both took one: `paper` {p:.1} s, `servo` {s:.1} s ({:.2}x)\n",
            both.len(),
            s / p
        ));
    }
    out
}
