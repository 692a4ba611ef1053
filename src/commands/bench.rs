//! `skyframe bench`: performance figures a user can reproduce.

use super::score::choose_vision;
use super::Failure;
use crate::bench::{footage, paper, photos, search, ui, video, vision};
use crate::cli::{BenchWhat, VisionArgs};
use crate::vision::Detector;
use crate::vision::PipelineConfig;

/// Runs a benchmark and returns its report.
pub fn run(what: &BenchWhat) -> Result<String, Failure> {
    match what {
        BenchWhat::Search {
            json,
            max_time,
            jobs,
            detector,
        } => {
            let detectors = match detector {
                Some(d) => vec![*d],
                None => vec![Detector::Truth, Detector::Haar, Detector::Yunet],
            };
            // One core per flight: OpenCV's own pool would have the flights fight.
            crate::vision::use_single_threaded_opencv()
                .map_err(|e| Failure::Runtime(e.to_string()))?;
            let report = search::run(*max_time, jobs_at_once(*jobs)?, &detectors)
                .map_err(Failure::Runtime)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(search::table(&report))
            }
        }
        BenchWhat::Paper {
            plots,
            json,
            detector,
            max_time,
            jobs,
        } => {
            if !(max_time.is_finite() && (1.0..=600.0).contains(max_time)) {
                return Err(Failure::Input(format!(
                    "--max-time {max_time} is out of range; use 1 to 600"
                )));
            }
            crate::vision::use_single_threaded_opencv()
                .map_err(|e| Failure::Runtime(e.to_string()))?;
            let jobs = jobs_at_once(*jobs)?;
            if let Some(dir) = plots {
                std::fs::create_dir_all(dir).map_err(|e| {
                    Failure::Input(format!(
                        "--plots {}: cannot make the folder ({e}); name one that can be written",
                        dir.display()
                    ))
                })?;
            }
            let report = paper::run(*detector, *max_time, jobs, plots.as_deref())
                .map_err(Failure::Runtime)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                let exps = paper::experiments().map_err(Failure::Runtime)?;
                Ok(paper::table(&report, &exps))
            }
        }
        BenchWhat::Video { json, seconds } => {
            if !(seconds.is_finite() && (2.0..=600.0).contains(seconds)) {
                return Err(Failure::Input(format!(
                    "--seconds {seconds} is out of range; use 2 to 600"
                )));
            }
            crate::vision::use_single_threaded_opencv()
                .map_err(|e| Failure::Runtime(e.to_string()))?;
            let report = video::run(*seconds).map_err(Failure::Runtime)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(video::table(&report))
            }
        }
        BenchWhat::Ui { json, seconds } => {
            if !(seconds.is_finite() && (2.0..=600.0).contains(seconds)) {
                return Err(Failure::Input(format!(
                    "--seconds {seconds} is out of range; use 2 to 600"
                )));
            }
            let report = ui::run(*seconds).map_err(Failure::Runtime)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(ui::table(&report))
            }
        }
        BenchWhat::Vision {
            photos: Some(dir),
            json,
            vision: v,
            ..
        } => {
            let (cfgs, missing) = side_by_side(v)?;
            let mut reports = Vec::with_capacity(cfgs.len());
            for cfg in cfgs {
                reports.push(photos::run(dir, cfg).map_err(|e| match e {
                    photos::PhotoSetError::Vision(v) => Failure::from(v),
                    other => Failure::Input(other.to_string()),
                })?);
            }
            if *json {
                to_json(&SideBySide { detectors: reports })
            } else {
                let tables: Vec<String> = reports.iter().map(photos::table).collect();
                Ok(with_note(tables.join("\n\n"), missing))
            }
        }
        BenchWhat::Vision {
            video: Some(file),
            labels,
            json,
            vision: v,
            ..
        } => {
            let (cfgs, missing) = side_by_side(v)?;
            let reports = footage::run(file, labels.as_deref(), &cfgs).map_err(|e| match e {
                footage::FootageError::Vision(v) => Failure::from(v),
                other => Failure::Input(other.to_string()),
            })?;
            if *json {
                to_json(&SideBySide { detectors: reports })
            } else {
                Ok(with_note(footage::table(&reports), missing))
            }
        }
        BenchWhat::Vision {
            frames,
            json,
            vision: v,
            photos: None,
            video: None,
            ..
        } => {
            if *frames == 0 || *frames > 10_000 {
                return Err(Failure::Input(format!(
                    "--frames {frames} is out of range; use 1 to 10000"
                )));
            }
            let (cfgs, missing) = side_by_side(v)?;
            let report = vision::run(*frames, &cfgs)?;
            if *json {
                to_json(&report)
            } else {
                Ok(with_note(vision::table(&report), missing))
            }
        }
    }
}

/// Reports of several detectors, side by side.
#[derive(serde::Serialize)]
struct SideBySide<T> {
    detectors: Vec<T>,
}

fn to_json(v: &impl serde::Serialize) -> Result<String, Failure> {
    serde_json::to_string(v).map_err(|e| Failure::Runtime(e.to_string()))
}

fn with_note(table: String, note: Option<String>) -> String {
    match note {
        Some(n) => format!("{table}\n\n{n}"),
        None => table,
    }
}

/// The pipelines `bench vision` runs: the detector `--detector` names, else YuNet and
/// Haar side by side (YuNet, `auto`'s choice, first; left out, with a note saying why,
/// when its model is not installed).
fn side_by_side(v: &VisionArgs) -> Result<(Vec<PipelineConfig>, Option<String>), Failure> {
    use crate::config::settings::DetectorChoice;
    let given = v.detector.filter(|d| *d != DetectorChoice::Auto);
    let choices = match given {
        Some(DetectorChoice::Truth) => {
            return Err(Failure::Input(
                "bench vision measures detectors on pixels: use --detector yunet or haar \
                 (the truth has no pixels to measure)"
                    .into(),
            ))
        }
        Some(d) => vec![d],
        None => vec![DetectorChoice::Yunet, DetectorChoice::Haar],
    };
    let mut cfgs = Vec::with_capacity(choices.len());
    let mut note = None;
    for choice in choices {
        let args = VisionArgs {
            detector: Some(choice),
            ..v.clone()
        };
        let chosen = choose_vision(&args, None)?;
        let model = chosen.pipeline.model.clone().unwrap_or_default();
        if given.is_none() && choice == DetectorChoice::Yunet && !model.is_file() {
            note = Some(format!(
                "yunet: not run, its model {} is not installed (scripts/setup installs it; \
                 --model FILE gives another copy)",
                model.display()
            ));
            continue;
        }
        cfgs.push(chosen.pipeline);
    }
    Ok((cfgs, note))
}

/// `--jobs`, else the number of cores; 0 is refused.
fn jobs_at_once(jobs: Option<usize>) -> Result<usize, Failure> {
    match jobs {
        Some(0) => Err(Failure::Input("--jobs 0: use 1 or more".into())),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}
