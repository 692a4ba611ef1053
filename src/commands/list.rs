//! `skyframe list`: the names the command line accepts, and the folders skyframe uses.
//! Each list is a table for people or, with `--json`, an array (an object for `paths`)
//! for scripts.

use super::table::{Align, Table};
use super::{Context, Failure, FailureKind};
use crate::cli::{ListArgs, ListWhat};
use crate::config::styles::{self, StyleSource};
use crate::config::ConfigError;
use crate::sim::scene::{Scene, BUILTIN};
use serde_json::{json, Value};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Runs `list` and returns what to print; a broken user file is listed with its error.
pub fn run(args: &ListArgs) -> Result<String, Failure> {
    let (text, value) = match args.what {
        ListWhat::Styles => list_styles(),
        ListWhat::Scenes => list_scenes()?,
        ListWhat::Themes => list_named("theme", crate::config::themes::names(), |n| {
            crate::config::themes::load(n, false).map(|t| t.description)
        }),
        ListWhat::Profiles => list_named("profile", crate::config::profiles::names(), |n| {
            crate::config::profiles::load(n).map(|p| p.description)
        }),
        ListWhat::Photos => list_photos()?,
        ListWhat::Recordings => list_recordings()?,
        ListWhat::Paths => list_paths(),
    };
    if args.json {
        serde_json::to_string_pretty(&value).runtime("cannot write the list as JSON")
    } else {
        Ok(text)
    }
}

/// A table of names and descriptions; a broken file is listed with its error.
fn list_named(
    noun: &str,
    names: Vec<String>,
    describe: impl Fn(&str) -> Result<String, ConfigError>,
) -> (String, Value) {
    let mut table = Table::new(&[(noun, Align::Left), ("description", Align::Left)]);
    let mut rows = Vec::new();
    for name in names {
        match describe(&name) {
            Ok(d) => {
                rows.push(json!({"name": name, "description": d}));
                table.row(vec![name, d]);
            }
            Err(e) => {
                rows.push(json!({"name": name, "error": e.to_string()}));
                table.row(vec![name, format!("(broken) {e}")]);
            }
        }
    }
    (table.render(), Value::Array(rows))
}

fn list_scenes() -> Result<(String, Value), Failure> {
    let mut table = Table::new(&[
        ("scene", Align::Left),
        ("subjects", Align::Right),
        ("structures", Align::Right),
        ("description", Align::Left),
    ]);
    let mut rows = Vec::new();
    for (name, _) in BUILTIN {
        let scene = Scene::builtin(name).expect("listed")?;
        rows.push(json!({
            "name": scene.name,
            "subjects": scene.subjects.len(),
            "structures": scene.structures.len(),
            "description": scene.description,
        }));
        table.row(vec![
            scene.name.clone(),
            scene.subjects.len().to_string(),
            scene.structures.len().to_string(),
            scene.description.clone(),
        ]);
    }
    Ok((table.render(), Value::Array(rows)))
}

fn list_styles() -> (String, Value) {
    let mut table = Table::new(&[
        ("style", Align::Left),
        ("w_RT", Align::Right),
        ("w_VB", Align::Right),
        ("w_RS", Align::Right),
        ("source", Align::Left),
        ("description", Align::Left),
    ]);
    let mut rows = Vec::new();
    for entry in styles::list() {
        match entry {
            Ok(e) => {
                let w = e.style.weights;
                let (source, file) = match &e.source {
                    StyleSource::Shipped => ("shipped", None),
                    StyleSource::UserOverride(p) => ("shipped+user", Some(p)),
                    StyleSource::User(p) => ("user", Some(p)),
                };
                rows.push(json!({
                    "name": e.style.name,
                    "w_RT": w.rt, "w_VB": w.vb, "w_RS": w.rs,
                    "source": source,
                    "file": file,
                    "description": e.style.description,
                }));
                table.row(vec![
                    e.style.name.clone(),
                    format!("{:.2}", w.rt),
                    format!("{:.2}", w.vb),
                    format!("{:.2}", w.rs),
                    source.to_string(),
                    e.style.description.clone(),
                ]);
            }
            Err(err) => {
                rows.push(json!({"error": err.to_string()}));
                table.row(vec!["(broken)".into(), err.to_string()]);
            }
        }
    }
    (table.render(), Value::Array(rows))
}

/// The photo folder's photos, newest first; a broken sidecar is a warning on stderr.
fn list_photos() -> Result<(String, Value), Failure> {
    let dir = crate::record::photos::default_dir();
    let cat =
        crate::record::catalogue::list(&dir).map_err(|e| Failure::of(FailureKind::Runtime, e))?;
    for (side, why) in &cat.broken {
        // stderr may be closed (`2>&-`): a failed write must not panic.
        let _ = writeln!(
            std::io::stderr(),
            "skyframe: warning: {} is not listed: {why}",
            side.display()
        );
    }
    let mut table = Table::new(&[
        ("time (UTC)", Align::Left),
        ("E", Align::Right),
        ("E_RT", Align::Right),
        ("E_VB", Align::Right),
        ("E_RS", Align::Right),
        ("style", Align::Left),
        ("strategy", Align::Left),
        ("detector", Align::Left),
        ("photo", Align::Left),
    ]);
    let term = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    for p in &cat.photos {
        table.row(vec![
            p.time.clone(),
            format!("{:.3}", p.score.e),
            term(p.score.e_rt),
            term(p.score.e_vb),
            term(p.score.e_rs),
            p.style.clone(),
            p.strategy.clone().unwrap_or_else(|| "-".into()),
            p.detector.clone().unwrap_or_else(|| "-".into()),
            p.photo.display().to_string(),
        ]);
    }
    let value = serde_json::to_value(&cat.photos).runtime("cannot write the photos as JSON")?;
    let text = if cat.photos.is_empty() {
        format!("no photos in {} yet", dir.display())
    } else {
        table.render()
    };
    Ok((text, value))
}

/// The recordings folder's recordings, newest first; an unreadable one is a warning on
/// stderr, and one with lines skipped says so in its row.
fn list_recordings() -> Result<(String, Value), Failure> {
    let dir = crate::record::writer::default_dir();
    let shelf =
        crate::record::shelf::list(&dir).map_err(|e| Failure::of(FailureKind::Runtime, e))?;
    for (path, why) in &shelf.unreadable {
        let _ = writeln!(
            std::io::stderr(),
            "skyframe: warning: {} is not listed: {why}",
            path.display()
        );
    }
    let mut table = Table::new(&[
        ("name", Align::Left),
        ("started", Align::Left),
        ("link", Align::Left),
        ("style", Align::Left),
        ("strategy", Align::Left),
        ("length", Align::Right),
        ("frames", Align::Right),
        ("photos", Align::Right),
        ("size", Align::Right),
    ]);
    let or_dash = |v: &Option<String>| v.clone().unwrap_or_else(|| "-".into());
    for r in &shelf.recordings {
        let mut name = r.name.clone();
        if r.warning.is_some() {
            name.push_str(" (partly unreadable)");
        }
        table.row(vec![
            name,
            r.started.clone(),
            or_dash(&r.link),
            or_dash(&r.style),
            or_dash(&r.strategy),
            format!("{:.1} s", r.duration_s),
            r.frames.to_string(),
            r.photos.to_string(),
            format!("{:.1} MB", r.bytes as f64 / 1e6),
        ]);
    }
    let value =
        serde_json::to_value(&shelf.recordings).runtime("cannot write the recordings as JSON")?;
    let text = if shelf.recordings.is_empty() {
        format!(
            "no recordings in {} yet (r records in flight; fly --record)",
            dir.display()
        )
    } else {
        format!(
            "{}\n{} in {}; replay one with `skyframe replay NAME`",
            table.render().trim_end(),
            match shelf.recordings.len() {
                1 => "1 recording".to_string(),
                n => format!("{n} recordings"),
            },
            dir.display()
        )
    };
    Ok((text, value))
}

/// The folders, each with what it holds; one the platform has none for is `null`.
fn list_paths() -> (String, Value) {
    use crate::config::paths;
    let state = paths::state_dir();
    let folders: [(&str, Option<PathBuf>, &str); 7] = [
        (
            "config",
            paths::user_config_dir(),
            "your profiles/, styles/ and themes/",
        ),
        (
            "data",
            paths::data_dir(),
            "recordings/ and models/ (scripts/setup installs the face model)",
        ),
        ("state", state.clone(), "the log"),
        (
            "log",
            state.map(|d| d.join("skyframe.log")),
            "what every command that flies, scores or serves did",
        ),
        (
            "models",
            paths::models_dir(),
            "the learned face detector's model",
        ),
        (
            "photos",
            Some(crate::record::photos::default_dir()),
            "photos and their sidecars (--photos DIR)",
        ),
        (
            "recordings",
            Some(crate::record::writer::default_dir()),
            "recordings (--record-dir DIR)",
        ),
    ];
    let mut table = Table::new(&[
        ("folder", Align::Left),
        ("path", Align::Left),
        ("holds", Align::Left),
    ]);
    let mut object = serde_json::Map::new();
    for (name, path, holds) in folders {
        let shown = path
            .as_deref()
            .map_or("(none on this platform)".into(), |p: &Path| {
                p.display().to_string()
            });
        table.row(vec![name.into(), shown, holds.into()]);
        object.insert(name.into(), json!(path));
    }
    (table.render(), Value::Object(object))
}
