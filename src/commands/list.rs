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
    }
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
