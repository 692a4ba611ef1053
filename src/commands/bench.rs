//! `skyframe bench`: performance figures a user can reproduce.

use super::score::pipeline_config;
use super::Failure;
use crate::bench::{footage, paper, photos, search, ui, video, vision};
use crate::cli::BenchWhat;
use crate::vision::Detector;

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
                None => vec![Detector::Truth, Detector::Haar],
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
            let report =
                paper::run(*detector, *max_time, jobs_at_once(*jobs)?).map_err(Failure::Runtime)?;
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
            let report = photos::run(dir, pipeline_config(v)?).map_err(|e| match e {
                photos::PhotoSetError::Vision(v) => Failure::from(v),
                other => Failure::Input(other.to_string()),
            })?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(photos::table(&report))
            }
        }
        BenchWhat::Vision {
            video: Some(file),
            json,
            vision: v,
            ..
        } => {
            let report = footage::run(file, pipeline_config(v)?)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(footage::table(&report))
            }
        }
        BenchWhat::Vision {
            frames,
            json,
            vision: v,
            photos: None,
            video: None,
        } => {
            if *frames == 0 || *frames > 10_000 {
                return Err(Failure::Input(format!(
                    "--frames {frames} is out of range; use 1 to 10000"
                )));
            }
            let report = vision::run(*frames, pipeline_config(v)?)?;
            if *json {
                serde_json::to_string(&report).map_err(|e| Failure::Runtime(e.to_string()))
            } else {
                Ok(vision::table(&report))
            }
        }
    }
}

/// `--jobs`, else the number of cores; 0 is refused.
fn jobs_at_once(jobs: Option<usize>) -> Result<usize, Failure> {
    match jobs {
        Some(0) => Err(Failure::Input("--jobs 0: use 1 or more".into())),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}
