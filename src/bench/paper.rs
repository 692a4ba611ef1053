//! `skyframe bench paper`: the experiments of Xiong et al. 2017's Fig. 6, start to end,
//! each flown by `paper` (Algorithm 1 as printed), `paper-tuned` and `servo`, beside
//! the figures the paper reports. Every style uses the paper's printed region-size
//! peaks (0.10, 0.56, 0.8).

use super::search::median;
use crate::commands::setup::{self, SimFlight};
use crate::compose::{Style, PAPER_SIZE_PEAKS};
use crate::config::settings::StrategyKind;
use crate::drone::Pose;
use crate::flight::headless::{FlightReport, HeadlessOptions};
use crate::record::photos::PhotoStore;
use crate::sim::faults::{Fault, FaultPlan};
use crate::sim::scene::Scene;
use crate::vision::Detector;
use crate::vision::PipelineConfig;
use serde::Serialize;

/// The group scene with a third person who walks in.
const FIG6_GROUP: &str = include_str!("../../profiles/scenes/paper/fig6-group.toml");

/// The strategies compared, in column order.
pub const STRATEGIES: [StrategyKind; 3] = [
    StrategyKind::Paper,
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
}

/// One experiment of Fig. 6.
pub struct Experiment {
    /// Its name in the table.
    pub name: &'static str,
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
    /// Every flight.
    pub rows: Vec<Outcome>,
}

fn builtin(name: &str) -> Result<Scene, String> {
    Scene::builtin(name)
        .ok_or_else(|| format!("no scene {name}"))?
        .map_err(|e| e.to_string())
}

/// The experiments, with the starts that put E where the paper's searches began.
pub fn experiments() -> Result<Vec<Experiment>, String> {
    let circles = builtin("circles")?;
    let portrait = builtin("portrait")?;
    let group = Scene::parse("fig6-group.toml", FIG6_GROUP).map_err(|e| e.to_string())?;
    let at = |s: &Scene, yaw_deg: f64| Pose { yaw_deg, ..s.start };
    Ok(vec![
        Experiment {
            name: "circles, pushed mid-search",
            start: at(&circles, 2.5),
            scene: circles,
            style: "validation",
            faults: &["push@3"],
            captures: 1,
            paper: Reported {
                start: Some(0.486),
                end: Some(0.975),
                second: None,
            },
        },
        Experiment {
            name: "one person, single-thirds",
            start: at(&portrait, 21.0),
            scene: portrait.clone(),
            style: "single-thirds",
            faults: &[],
            captures: 1,
            paper: Reported {
                start: Some(0.739),
                end: Some(0.952),
                second: None,
            },
        },
        Experiment {
            name: "one person, single-center",
            start: at(&portrait, 14.5),
            scene: portrait,
            style: "single-center",
            faults: &[],
            captures: 1,
            paper: Reported {
                start: None,
                end: None,
                second: None,
            },
        },
        Experiment {
            name: "two people, a third walks in",
            start: at(&group, 20.0),
            scene: group,
            style: "group",
            faults: &[],
            captures: 2,
            paper: Reported {
                start: None,
                end: Some(0.952),
                second: Some(0.958),
            },
        },
    ])
}

/// The experiment's style with the paper's size peaks.
fn style_of(e: &Experiment) -> Result<Style, String> {
    let mut s = Style::builtin(e.style).ok_or("unknown style")?;
    s.size_peaks = PAPER_SIZE_PEAKS.to_vec();
    Ok(s)
}

fn fly(
    e: &Experiment,
    strategy: StrategyKind,
    detector: Detector,
    max_time: f64,
    photos: &std::path::Path,
) -> Result<FlightReport, String> {
    let faults = e
        .faults
        .iter()
        .map(|f| f.parse::<Fault>().map_err(|x| x.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let flight = SimFlight {
        scene: e.scene.clone(),
        style: style_of(e)?,
        strategy,
        detector,
        seed: 1,
        start: Some(e.start),
        vision: PipelineConfig::default(),
        realtime: false,
        tuning: Default::default(),
        faults: FaultPlan(faults),
    };
    let store = PhotoStore::open(photos).map_err(|x| x.to_string())?;
    setup::fly(
        &flight,
        Some(store),
        &HeadlessOptions {
            max_time,
            trace: None,
            captures: e.captures,
            look_while_landing: false,
        },
    )
}

/// Flies every experiment with every strategy, `jobs` flights at a time.
pub fn run(detector: Detector, max_time: f64, jobs: usize) -> Result<PaperReport, String> {
    let tmp = std::env::temp_dir().join(format!("skyframe-bench-paper-{}", std::process::id()));
    let exps = experiments()?;
    let work: Vec<(usize, StrategyKind)> = (0..exps.len())
        .flat_map(|i| STRATEGIES.map(|s| (i, s)))
        .collect();
    let reports = super::search::parallel(&work, jobs, |k, &(i, s)| {
        fly(
            &exps[i],
            s,
            detector,
            max_time,
            &tmp.join(format!("{k:03}")),
        )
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
                complete: r.captures.len() >= e.captures as usize,
                end_e: r.final_score.as_ref().map_or(0.0, |x| x.score.e),
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok(PaperReport {
        detector: detector.name().to_string(),
        rows,
    })
}

fn pair(start: Option<f64>, end: Option<f64>, second: Option<f64>) -> String {
    let f = |v: Option<f64>| v.map_or("?".to_string(), |x| format!("{x:.3}"));
    match (start, end, second) {
        (None, None, None) => "not reported".into(),
        (s, e, None) => format!("{} -> {}", f(s), f(e)),
        (s, e, Some(t)) => format!("{} -> {}, then {}", f(s), f(e), f(Some(t))),
    }
}

/// One flight as the table shows it: start -> each photo's E (and when), or where it
/// ended without one.
fn cell(o: &Outcome) -> String {
    let mut s = format!("{:.3} ->", o.start_e);
    for (e, t) in o.captures_e.iter().zip(&o.captures_s) {
        s.push_str(&format!(" {e:.3} ({t:.1} s)"));
    }
    if !o.complete {
        s.push_str(&format!(" no photo, E {:.3} at the end", o.end_e));
    }
    s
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
                    .map_or("-".into(), cell)
            })
            .collect();
        out.push_str(&format!(
            "| {} | {} | {} |\n",
            e.name,
            pair(e.paper.start, e.paper.end, e.paper.second),
            cells.join(" | ")
        ));
    }
    let times: Vec<f64> = r
        .rows
        .iter()
        .filter(|o| o.strategy == StrategyKind::Paper.name())
        .filter_map(|o| o.captures_s.first().copied())
        .collect();
    if let Some(m) = median(times) {
        out.push_str(&format!(
            "\nmedian time to the first photo, `paper`: {m:.1} s\n"
        ));
    }
    out
}
