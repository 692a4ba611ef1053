//! The `fly --trace` file: one JSON line per control tick, written by the headless runner
//! and read back by `skyframe plot` and `bench paper --plots`.
//!
//! A line holds t, mode, phase, pose, stick, E, subjects and, since the figures were
//! added, E's three terms (E_RT, E_VB, E_RS: null where the style does not score them),
//! tau, the strategy's step (its iteration count) and the events of that tick. A trace
//! from before then has none of these: it is still read (`Trace::has_terms` says so),
//! and a figure of it shows E and the sticks alone.

use super::{EventKind, Mode, Phase, Snapshot};
use crate::drone::Stick;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceLine {
    /// Flight seconds.
    pub t: f64,
    /// The mode.
    pub mode: Mode,
    /// The view finder's phase.
    pub phase: Phase,
    /// x, y, z, yaw_deg.
    pub pose: [f64; 4],
    /// The stick sent.
    pub stick: Stick,
    /// The gimbal's pitch, degrees, positive up: as it reports it, else as last asked;
    /// absent where the vehicle has no tilt axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt: Option<f64>,
    /// E.
    #[serde(rename = "E")]
    pub e: f64,
    /// E_RT, null when the style does not score it (absent in an old trace).
    #[serde(rename = "E_RT", default)]
    pub e_rt: Option<f64>,
    /// E_VB.
    #[serde(rename = "E_VB", default)]
    pub e_vb: Option<f64>,
    /// E_RS.
    #[serde(rename = "E_RS", default)]
    pub e_rs: Option<f64>,
    /// Subjects in the newest observation.
    pub subjects: usize,
    /// The convergence threshold on E (absent in an old trace).
    #[serde(default)]
    pub tau: Option<f64>,
    /// The strategy's iteration count (absent in an old trace).
    #[serde(default)]
    pub step: Option<u32>,
    /// The events logged at this tick.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventKind>,
}

impl TraceLine {
    /// The line for a tick's Snapshot, with the kinds of the events logged in it.
    pub fn of(snap: &Snapshot, events: Vec<EventKind>) -> TraceLine {
        let terms = (snap.layout.is_some() && snap.score.e > 0.0).then_some(snap.score);
        TraceLine {
            t: snap.t,
            mode: snap.mode,
            phase: snap.phase,
            pose: snap.pose.to_array(),
            stick: snap.stick,
            tilt: snap.tilt.and_then(|g| g.pitch_deg.or(g.asked_deg)),
            e: snap.score.e,
            e_rt: terms.and_then(|s| s.e_rt),
            e_vb: terms.and_then(|s| s.e_vb),
            e_rs: terms.and_then(|s| s.e_rs),
            subjects: snap.layout.as_ref().map_or(0, |l| l.subjects.len()),
            tau: Some(snap.tau),
            step: Some(snap.display.iteration),
            events,
        }
    }
}

/// Why a trace could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The file could not be opened or read.
    #[error("cannot read the trace {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line is not a trace line (cut short, or not from `fly --trace`).
    #[error("{path}, line {line}: not a trace line ({reason}); a trace is what `skyframe fly --headless --auto --trace FILE` writes")]
    Line {
        /// The file.
        path: PathBuf,
        /// Its 1-based line number.
        line: usize,
        /// What was wrong.
        reason: String,
    },
    /// The file has no lines.
    #[error(
        "{path} is empty: a trace is what `skyframe fly --headless --auto --trace FILE` writes"
    )]
    Empty {
        /// The file.
        path: PathBuf,
    },
}

/// A whole trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Every tick, in order.
    pub lines: Vec<TraceLine>,
}

impl Trace {
    /// Reads `path`; every line must be a trace line.
    pub fn read(path: &Path) -> Result<Trace, TraceError> {
        let text = std::fs::read_to_string(path).map_err(|source| TraceError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Trace::parse(path, &text)
    }

    /// Parses the text of a trace; `path` only names it in errors.
    pub fn parse(path: &Path, text: &str) -> Result<Trace, TraceError> {
        let mut lines = Vec::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let parsed: TraceLine = serde_json::from_str(line).map_err(|e| TraceError::Line {
                path: path.to_path_buf(),
                line: i + 1,
                reason: e.to_string(),
            })?;
            if !(parsed.t.is_finite() && parsed.e.is_finite()) {
                return Err(TraceError::Line {
                    path: path.to_path_buf(),
                    line: i + 1,
                    reason: "t and E must be numbers".into(),
                });
            }
            lines.push(parsed);
        }
        if lines.is_empty() {
            return Err(TraceError::Empty {
                path: path.to_path_buf(),
            });
        }
        Ok(Trace { lines })
    }

    /// Whether the trace carries the terms, tau, steps and events (a trace written
    /// before they were added does not).
    pub fn has_terms(&self) -> bool {
        self.lines.iter().any(|l| l.tau.is_some())
    }

    /// The convergence threshold, when the trace records it.
    pub fn tau(&self) -> Option<f64> {
        self.lines.iter().find_map(|l| l.tau)
    }

    /// The lines of auto view finding (the search, its photos and holding).
    pub fn auto(&self) -> impl Iterator<Item = &TraceLine> {
        self.lines.iter().filter(|l| l.mode == Mode::Auto)
    }

    /// Flight seconds at which the search converged (entered `converged`).
    pub fn convergences(&self) -> Vec<f64> {
        self.lines
            .windows(2)
            .filter(|w| w[1].phase == Phase::Converged && w[0].phase != Phase::Converged)
            .map(|w| w[1].t)
            .collect()
    }

    /// Flight seconds at which a photo was captured.
    pub fn captures(&self) -> Vec<f64> {
        self.lines
            .iter()
            .filter(|l| l.events.contains(&EventKind::Captured))
            .map(|l| l.t)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OLD: &str = r#"{"t":0.1,"mode":"auto","phase":"searching","pose":[0.0,0.0,1.5,0.0],"stick":{"throttle":0.0,"roll":0.1,"yaw":0.2,"pitch":0.0},"E":0.5,"subjects":1}"#;

    #[test]
    fn a_line_round_trips_and_an_old_line_reads_without_terms() {
        let old = Trace::parse(Path::new("old.jsonl"), OLD).unwrap();
        assert!(!old.has_terms());
        assert_eq!(old.lines[0].stick.yaw, 0.2);
        let mut line = old.lines[0].clone();
        line.e_vb = Some(0.7);
        line.tau = Some(0.95);
        line.step = Some(3);
        line.events = vec![EventKind::Captured];
        let text = serde_json::to_string(&line).unwrap();
        assert!(text.contains(r#""E_RT":null"#), "{text}");
        assert!(!text.contains("tilt"), "no tilt axis, no tilt: {text}");
        let back = Trace::parse(Path::new("new.jsonl"), &text).unwrap();
        assert_eq!(back.lines[0], line);
        assert!(back.has_terms());
        assert_eq!(back.captures(), vec![0.1]);
    }

    #[test]
    fn a_bad_line_is_named_by_file_and_number() {
        let cut = format!("{OLD}\n{}", &OLD[..40]);
        let e = Trace::parse(Path::new("t.jsonl"), &cut).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("t.jsonl, line 2: not a trace line"),
            "{e}"
        );
        let e = Trace::parse(Path::new("t.jsonl"), "\n\n").unwrap_err();
        assert!(matches!(e, TraceError::Empty { .. }), "{e}");
    }

    #[test]
    fn convergence_is_where_the_phase_turns_converged() {
        let mut a = Trace::parse(Path::new("t"), OLD).unwrap().lines[0].clone();
        let mut lines = vec![a.clone()];
        a.t = 0.2;
        a.phase = Phase::Converged;
        lines.push(a.clone());
        a.t = 0.3;
        lines.push(a);
        assert_eq!(Trace { lines }.convergences(), vec![0.2]);
    }
}
