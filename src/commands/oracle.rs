//! `skyframe oracle`: the best composition a scene allows, for judging a search.

use super::{term, Failure};
use crate::cli::OracleArgs;
use crate::config::styles;
use crate::sim::oracle;
use crate::sim::scene::Scene;
use serde::Serialize;

#[derive(Serialize)]
struct Report<'a> {
    scene: &'a str,
    style: &'a str,
    #[serde(rename = "E_best")]
    e_best: f64,
    pose: [f64; 4],
    /// The gimbal's pitch at the best view, with `--gimbal`.
    #[serde(skip_serializing_if = "Option::is_none")]
    gimbal_pitch_deg: Option<f64>,
}

/// Runs the oracle and returns what to print.
pub fn run(args: &OracleArgs) -> Result<String, Failure> {
    let scene = Scene::load(&args.scene)?;
    let style = styles::load(&args.style)?;
    let r = if args.gimbal {
        oracle::search_tilted(&scene, &style, crate::drone::GIMBAL_PITCH_RANGE_DEG)
    } else {
        oracle::search(&scene, &style)
    };
    let tilt = r
        .gimbal_pitch_deg
        .map_or(String::new(), |p| format!(", gimbal pitch {p:+.1} deg"));
    let pose = r.pose.to_array();
    if args.json {
        super::to_json(&Report {
            scene: &scene.name,
            style: &style.name,
            e_best: r.e_best,
            pose,
            gimbal_pitch_deg: r.gimbal_pitch_deg,
        })
    } else {
        let s = r.score;
        Ok(format!(
            "scene {}, style {}: best E {:.4} at x {:.2} m, y {:.2} m, z {:.2} m, yaw {:.1} deg{}\n  \
             E_RT {}  E_point {}  E_line {}  E_VB {}  E_RS {}  ({} poses evaluated)",
            scene.name,
            style.name,
            r.e_best,
            pose[0],
            pose[1],
            pose[2],
            pose[3],
            tilt,
            term(s.e_rt),
            term(s.e_point),
            term(s.e_line),
            term(s.e_vb),
            term(s.e_rs),
            r.evaluations
        ))
    }
}
