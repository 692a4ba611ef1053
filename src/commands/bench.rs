//! `skyframe bench`: performance figures a user can reproduce.

use super::score::choose_vision;
use super::{to_json, Context, Failure, FailureKind};
use crate::bench::{footage, paper, photos, search, still, ui, video, vision};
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
            crate::vision::use_single_threaded_opencv()?;
            let report = search::run(*max_time, jobs_at_once(*jobs)?, &detectors)
                .runtime("`skyframe bench search` could not finish")?;
            if *json {
                to_json(&report)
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
                return Err(Failure::input(format!(
                    "--max-time {max_time} is out of range; use 1 to 600"
                )));
            }
            crate::vision::use_single_threaded_opencv()?;
            let jobs = jobs_at_once(*jobs)?;
            if let Some(dir) = plots {
                std::fs::create_dir_all(dir).with_input(|| {
                    format!(
                        "--plots {}: cannot make the folder; name one that can be written",
                        dir.display()
                    )
                })?;
            }
            let report = paper::run(*detector, *max_time, jobs, plots.as_deref())
                .runtime("`skyframe bench paper` could not finish")?;
            if *json {
                to_json(&report)
            } else {
                let exps =
                    paper::experiments().runtime("the paper's experiments cannot be set up")?;
                Ok(paper::table(&report, &exps))
            }
        }
        BenchWhat::Video { json, seconds } => {
            if !(seconds.is_finite() && (2.0..=600.0).contains(seconds)) {
                return Err(Failure::input(format!(
                    "--seconds {seconds} is out of range; use 2 to 600"
                )));
            }
            crate::vision::use_single_threaded_opencv()?;
            let report = video::run(*seconds).runtime("`skyframe bench video` could not finish")?;
            if *json {
                to_json(&report)
            } else {
                Ok(video::table(&report))
            }
        }
        BenchWhat::Still { json, captures } => {
            if !(1..=1000).contains(captures) {
                return Err(Failure::input(format!(
                    "--captures {captures} is out of range; use 1 to 1000"
                )));
            }
            crate::vision::use_single_threaded_opencv()?;
            let report =
                still::run(*captures).runtime("`skyframe bench still` could not finish")?;
            if *json {
                to_json(&report)
            } else {
                Ok(still::table(&report))
            }
        }
        BenchWhat::Ui { json, seconds } => {
            if !(seconds.is_finite() && (2.0..=600.0).contains(seconds)) {
                return Err(Failure::input(format!(
                    "--seconds {seconds} is out of range; use 2 to 600"
                )));
            }
            let report = ui::run(*seconds).runtime("`skyframe bench ui` could not finish")?;
            if *json {
                to_json(&report)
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
                    other => Failure::of(FailureKind::Input, other),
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
                other => Failure::of(FailureKind::Input, other),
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
                return Err(Failure::input(format!(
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
            return Err(Failure::input(
                "bench vision measures detectors on pixels: use --detector yunet or haar \
                 (the truth has no pixels to measure)",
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
        Some(0) => Err(Failure::input("--jobs 0: use 1 or more")),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}
