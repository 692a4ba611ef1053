//! The oracle: the highest E reachable from any pose in the scene's flight volume,
//! found from the geometry alone (no rendering): a coarse grid over position and a fan
//! of headings toward the subjects, then a pattern search that halves its steps around
//! the best few grid points.

use super::camera::Camera;
use super::scene::Scene;
use super::truth;
use super::world::World;
use crate::compose::{score, Layout, Score, Style};
use crate::drone::Pose;
use serde::Serialize;

/// The oracle's answer.
#[derive(Debug, Clone, Serialize)]
pub struct OracleResult {
    /// The highest E found.
    #[serde(rename = "E_best")]
    pub e_best: f64,
    /// Where it was found.
    pub pose: Pose,
    /// Its breakdown.
    pub score: Score,
    /// Poses evaluated.
    pub evaluations: usize,
    /// With a gimbal: its pitch at the best view, degrees, positive up.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gimbal_pitch_deg: Option<f64>,
}

/// Scores the view from `pose` on geometry: truth subjects and lines.
pub fn evaluate(scene: &Scene, world: &World, style: &Style, pose: Pose) -> Score {
    let cam = Camera::new(&scene.camera, pose);
    let layout = Layout {
        width: cam.width as f64,
        height: cam.height as f64,
        subjects: truth::subjects(&cam, world),
        lines: truth::lines(&cam, world),
    };
    score(&layout, style)
}

/// Grid poses evaluated at most: a volume larger than the built-in scenes' (the
/// largest takes 128,000) gets a coarser grid, so the oracle's cost is bounded whatever
/// the volume (a scene's volume is bounded too: `scene` checks it).
pub(crate) const GRID_BUDGET: usize = 200_000;
/// Pattern-search evaluations at most from each of the best grid points.
const REFINE_BUDGET: usize = 4_000;
/// Headings tried at each grid point.
const FAN: i32 = 9;

fn steps(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).floor() as usize;
    (0..=n).map(|i| lo + i as f64 * step).collect()
}

/// Searches the scene's volume for the best-scoring pose under `style`.
pub fn search(scene: &Scene, style: &Style) -> OracleResult {
    search_with(scene, style, None)
}

/// The oracle with a pitch gimbal whose range is `range_deg` (positive up): the
/// pattern search turns the tilt as a fifth axis, from the scene's tilt, 4 degrees a
/// step at first. Never below the oracle without the gimbal (it starts from the same
/// grid).
pub fn search_tilted(scene: &Scene, style: &Style, range_deg: (f64, f64)) -> OracleResult {
    search_with(scene, style, Some(range_deg))
}

/// The scene with its camera tilted `tilt_deg` below the horizon.
fn tilted(scene: &Scene, tilt_deg: f64) -> Scene {
    let mut s = scene.clone();
    s.camera.tilt_deg = tilt_deg;
    s
}

fn search_with(scene: &Scene, style: &Style, gimbal: Option<(f64, f64)>) -> OracleResult {
    let world = World::at(scene, 0.0);
    let v = scene.volume;
    let targets: Vec<[f64; 2]> = scene.subjects.iter().map(|s| [s.x, s.y]).collect();
    let centroid = if targets.is_empty() {
        [scene.start.x, scene.start.y + 1.0]
    } else {
        let n = targets.len() as f64;
        [
            targets.iter().map(|t| t[0]).sum::<f64>() / n,
            targets.iter().map(|t| t[1]).sum::<f64>() / n,
        ]
    };
    let evaluations = std::cell::Cell::new(0usize);
    let eval = |p: Pose| {
        evaluations.set(evaluations.get() + 1);
        evaluate(scene, &world, style, p).e
    };
    // The grid: 0.5 m across and 0.25 m up, coarser where that would pass the budget.
    let (mut across, mut up) = (0.5, 0.25);
    let count = |a: f64, u: f64| {
        steps(v.min[0], v.max[0], a).len()
            * steps(v.min[1], v.max[1], a).len()
            * steps(v.min[2], v.max[2], u).len()
            * (2 * FAN as usize + 1)
    };
    while count(across, up) > GRID_BUDGET {
        across *= 1.25;
        up *= 1.25;
    }
    let mut grid: Vec<(f64, Pose)> = Vec::new();
    for x in steps(v.min[0], v.max[0], across) {
        for y in steps(v.min[1], v.max[1], across) {
            let bearing = (centroid[0] - x).atan2(centroid[1] - y).to_degrees();
            for z in steps(v.min[2], v.max[2], up) {
                for k in -FAN..=FAN {
                    let p = Pose {
                        x,
                        y,
                        z,
                        yaw_deg: bearing + 4.0 * k as f64,
                    };
                    let e = eval(p);
                    if e > 0.0 {
                        grid.push((e, p));
                    }
                }
            }
        }
    }
    grid.sort_by(|a, b| b.0.total_cmp(&a.0));
    grid.truncate(6);
    let mut best = grid.first().copied().unwrap_or((0.0, scene.start));
    let mut best_tilt = scene.camera.tilt_deg;
    // The tilt below the horizon a gimbal may take: the pitch range, sign turned.
    let tilt_range = gimbal.map(|(lo, hi)| (-hi, -lo));
    let tilted_eval = |p: Pose, tilt: f64| {
        evaluations.set(evaluations.get() + 1);
        evaluate(&tilted(scene, tilt), &world, style, p).e
    };
    for (mut e, mut p) in grid {
        let mut step = [0.25, 0.25, 0.125, 2.0];
        let mut tilt = scene.camera.tilt_deg;
        let mut tilt_step = 4.0;
        let refine_until = evaluations.get() + REFINE_BUDGET;
        while step[0] > 0.005 && evaluations.get() < refine_until {
            let mut improved = false;
            for axis in 0..4 {
                for sign in [-1.0, 1.0] {
                    let mut q = p;
                    match axis {
                        0 => q.x += sign * step[0],
                        1 => q.y += sign * step[1],
                        2 => q.z += sign * step[2],
                        _ => q.yaw_deg += sign * step[3],
                    }
                    if !v.contains([q.x, q.y, q.z]) {
                        continue;
                    }
                    let eq = match tilt_range {
                        Some(_) => tilted_eval(q, tilt),
                        None => eval(q),
                    };
                    if eq > e {
                        (e, p) = (eq, q);
                        improved = true;
                    }
                }
            }
            if let Some((lo, hi)) = tilt_range {
                for sign in [-1.0, 1.0] {
                    let t = (tilt + sign * tilt_step).clamp(lo, hi);
                    let et = tilted_eval(p, t);
                    if et > e {
                        (e, tilt) = (et, t);
                        improved = true;
                    }
                }
            }
            if !improved {
                step = step.map(|s| s / 2.0);
                tilt_step /= 2.0;
            }
        }
        if e > best.0 {
            best = (e, p);
            best_tilt = tilt;
        }
    }
    let mut pose = best.1;
    pose.yaw_deg = pose.yaw_deg.rem_euclid(360.0);
    OracleResult {
        e_best: best.0,
        pose,
        score: evaluate(&tilted(scene, best_tilt), &world, style, pose),
        evaluations: evaluations.get(),
        gimbal_pitch_deg: gimbal.map(|_| -best_tilt),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene_with(volume: &str) -> Result<Scene, crate::config::ConfigError> {
        let text = include_str!("../../profiles/scenes/portrait.toml")
            .replace("min = [-4.0, -6.0, 0.5]\nmax = [4.0, -1.2, 3.0]", volume);
        Scene::parse("big.toml", &text)
    }

    #[test]
    fn the_largest_volume_a_scene_may_have_is_searched_within_the_budget() {
        let style = Style::builtin("single-thirds").unwrap();
        let r = search(&scene("portrait"), &style);
        assert!(
            r.evaluations < 60_000,
            "the built-in grid is unchanged: {}",
            r.evaluations
        );
        let big = scene_with("min = [-100.0, -100.0, 0.5]\nmax = [100.0, 100.0, 120.0]").unwrap();
        let r = search(&big, &style);
        assert!(
            r.evaluations <= GRID_BUDGET + 6 * REFINE_BUDGET + 8,
            "{}",
            r.evaluations
        );
        assert!(r.e_best > 0.5, "still finds a view: {}", r.e_best);
        let e = scene_with("min = [-1000.0, -1000.0, 0.5]\nmax = [1000.0, 1000.0, 3.0]")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("volume.max[0]") && e.contains("up to 200 m"),
            "{e}"
        );
    }

    #[test]
    fn the_oracle_with_a_gimbal_is_never_below_the_oracle_without() {
        let style = Style::builtin("single-thirds").unwrap();
        let s = scene("portrait");
        let fixed = search(&s, &style);
        let tilted = search_tilted(&s, &style, crate::drone::GIMBAL_PITCH_RANGE_DEG);
        assert!(fixed.gimbal_pitch_deg.is_none());
        let pitch = tilted.gimbal_pitch_deg.unwrap();
        assert!((-90.0..=30.0).contains(&pitch), "{pitch}");
        assert!(
            tilted.e_best >= fixed.e_best,
            "{} vs {}",
            tilted.e_best,
            fixed.e_best
        );
        assert!(
            (tilted.score.e - tilted.e_best).abs() < 1e-9,
            "scored as found"
        );
    }

    fn scene(name: &str) -> Scene {
        Scene::builtin(name).unwrap().unwrap()
    }
}
