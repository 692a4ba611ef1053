//! `skyframe list`: the names the command line accepts.

use super::Failure;
use crate::cli::ListWhat;
use crate::config::styles::{self, StyleSource};
use crate::sim::scene::{Scene, BUILTIN};

/// Runs `list` and returns what to print; a broken user file is listed with its error.
pub fn run(what: ListWhat) -> Result<String, Failure> {
    match what {
        ListWhat::Styles => Ok(list_styles()),
        ListWhat::Scenes => list_scenes(),
        ListWhat::Themes => Ok(list_named("theme", crate::config::themes::names(), |n| {
            crate::config::themes::load(n, false).map(|t| t.description)
        })),
        ListWhat::Profiles => Ok(list_named(
            "profile",
            crate::config::profiles::names(),
            |n| crate::config::profiles::load(n).map(|p| p.description),
        )),
    }
}

/// A table of names and descriptions; a broken file is listed with its error.
fn list_named(
    noun: &str,
    names: Vec<String>,
    describe: impl Fn(&str) -> Result<String, crate::config::ConfigError>,
) -> String {
    let mut out = format!("{noun:<12} description\n");
    for name in names {
        match describe(&name) {
            Ok(d) => out.push_str(&format!("{name:<12} {d}\n")),
            Err(e) => out.push_str(&format!("{name:<12} (broken) {e}\n")),
        }
    }
    out.trim_end().to_string()
}

fn list_scenes() -> Result<String, Failure> {
    let mut out = format!(
        "{:<12} {:>8} {:>10}  description\n",
        "scene", "subjects", "structures"
    );
    for (name, _) in BUILTIN {
        let scene = Scene::builtin(name).expect("listed")?;
        out.push_str(&format!(
            "{:<12} {:>8} {:>10}  {}\n",
            scene.name,
            scene.subjects.len(),
            scene.structures.len(),
            scene.description
        ));
    }
    Ok(out.trim_end().to_string())
}

fn list_styles() -> String {
    let mut out = format!(
        "{:<16} {:>5} {:>5} {:>5}  {:<9} description\n",
        "style", "w_RT", "w_VB", "w_RS", "source"
    );
    for entry in styles::list() {
        match entry {
            Ok(e) => {
                let w = e.style.weights;
                let source = match e.source {
                    StyleSource::Shipped => "shipped".to_string(),
                    StyleSource::UserOverride(_) => "shipped+user".to_string(),
                    StyleSource::User(_) => "user".to_string(),
                };
                out.push_str(&format!(
                    "{:<16} {:>5.2} {:>5.2} {:>5.2}  {:<9} {}\n",
                    e.style.name, w.rt, w.vb, w.rs, source, e.style.description
                ));
            }
            Err(err) => out.push_str(&format!("(broken)         {err}\n")),
        }
    }
    out.trim_end().to_string()
}
