//! The detection range of `skyframe bench vision`: how far away the searching pipeline
//! still finds a person, on the simulator's renders at the portrait scene's 1280x720
//! and 80 degrees.
//!
//! At each distance, twelve views: the person (with each of the two faces) straight
//! ahead and 1.2 m to either side, the drone at 1.4 m or 1.8 m, heading at the person.
//! Each view is given to a fresh pipeline (nothing tracked: the search) for `FRAMES`
//! frames, one second of the camera, with the schedule a simulated flight runs (full
//! passes in line: Haar's frontal pass every third frame, its far pass every third pass
//! that found nobody; YuNet's global pass and its tiles in turn), and counts as found
//! when, on any of those frames, a reported face's centre lies inside the true face box
//! grown by half on each side. The range is the largest distance up to which every
//! distance has recall at least `RECALL`.

use crate::compose::Rect;
use crate::drone::{Image, Pose};
use crate::sim::camera::Camera;
use crate::sim::render::Renderer;
use crate::sim::scene::Scene;
use crate::sim::truth;
use crate::sim::world::World;
use crate::vision::{mat, Pipeline, PipelineConfig, VisionError};
use serde::Serialize;

/// Frames each view is searched for: one second at 30 frames a second, as a searching
/// flight sees a person come into view.
pub(crate) const FRAMES: usize = 30;
/// The recall a distance needs to be within range.
pub(crate) const RECALL: f64 = 0.9;
/// The distances measured, m.
pub(crate) const DISTANCES: [f64; 12] = [
    3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0,
];

/// One distance.
#[derive(Debug, Clone, Serialize)]
pub struct RangeRow {
    /// Drone to person, m.
    pub distance_m: f64,
    /// The true face's height, px (the mean over the views).
    pub face_px: f64,
    /// Views.
    pub views: usize,
    /// Views where the face was found.
    pub found: usize,
    /// found / views.
    pub recall: f64,
}

/// The range figures.
#[derive(Debug, Clone, Serialize)]
pub struct RangeReport {
    /// Each distance.
    pub rows: Vec<RangeRow>,
    /// The largest distance up to which every distance has recall >= `RECALL`, m.
    pub range_m: f64,
}

fn found(faces: &[Rect], t: &Rect) -> bool {
    let grown = Rect::new(t.x - 0.5 * t.w, t.y - 0.5 * t.h, 2.0 * t.w, 2.0 * t.h);
    faces.iter().any(|f| {
        let c = f.center();
        c.x >= grown.x && c.x <= grown.x + grown.w && c.y >= grown.y && c.y <= grown.y + grown.h
    })
}

/// Measures the range of the pipeline `cfg` describes (run in line).
pub fn run(mut cfg: PipelineConfig) -> Result<RangeReport, VisionError> {
    cfg.background = false;
    let renderer = Renderer::new()?;
    let mut scene = Scene::builtin("portrait")
        .expect("the portrait scene is built in")
        .expect("the portrait scene parses");
    let mut pipeline = Pipeline::new(cfg)?;
    let mut rows = Vec::with_capacity(DISTANCES.len());
    for d in DISTANCES {
        let (mut views, mut hits, mut px) = (0, 0, 0.0);
        for face in ["astronaut", "hopper"] {
            scene.subjects[0].face = Some(face.into());
            let world = World::at(&scene, 0.0);
            for lateral in [-1.2, 0.0, 1.2] {
                for z in [1.4, 1.8] {
                    // Heading at the person, at the origin: clockwise from north.
                    let heading = (-lateral / d).atan().to_degrees();
                    let cam = Camera::new(&scene.camera, Pose::new(lateral, -d, z, heading));
                    let Some(t) = truth::subjects(&cam, &world).first().and_then(|s| s.face) else {
                        continue;
                    };
                    let mut img = Image::new(cam.width, cam.height);
                    renderer.render(&cam, &world, &mut img);
                    let frame = mat::to_mat(&img)?;
                    pipeline.reset();
                    let mut seen = false;
                    for _ in 0..FRAMES {
                        let o = pipeline.process(&frame)?;
                        let faces: Vec<Rect> = o.subjects.iter().filter_map(|s| s.face).collect();
                        seen |= found(&faces, &t);
                    }
                    views += 1;
                    hits += usize::from(seen);
                    px += t.h;
                }
            }
        }
        rows.push(RangeRow {
            distance_m: d,
            face_px: px / views.max(1) as f64,
            views,
            found: hits,
            recall: hits as f64 / views.max(1) as f64,
        });
    }
    let range_m = rows
        .iter()
        .take_while(|r| r.recall >= RECALL)
        .last()
        .map_or(0.0, |r| r.distance_m);
    Ok(RangeReport { rows, range_m })
}

/// The range as table lines.
pub fn table(r: &RangeReport) -> String {
    let mut out = format!(
        "detection range: {:.0} m (recall >= {RECALL} at every distance up to it)\n{:>6} {:>8} {:>6} {:>6} {:>7}",
        r.range_m, "m", "face px", "views", "found", "recall"
    );
    for row in &r.rows {
        out.push_str(&format!(
            "\n{:>6.1} {:>8.1} {:>6} {:>6} {:>7.3}",
            row.distance_m, row.face_px, row.views, row.found, row.recall
        ));
    }
    out
}
