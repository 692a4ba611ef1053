//! Scene files: the simulated world a flight happens in (`cli.md`, Scene files).
//!
//! World axes: x east, y north, z up, metres; yaw in degrees, 0 = looking north (+y),
//! positive clockwise. Built-in scenes are the files in `profiles/scenes/`, compiled in;
//! `--scene` also takes a path. Unknown keys are errors naming the line and key; every
//! value is range-checked with the file, the key and the allowed range in the message.

use crate::config::paths::looks_like_path;
use crate::config::ConfigError;
use crate::drone::{CameraSpec, Pose};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The scenes shipped in `profiles/scenes/`, compiled in.
pub const BUILTIN: [(&str, &str); 6] = [
    (
        "portrait",
        include_str!("../../profiles/scenes/portrait.toml"),
    ),
    (
        "two-friends",
        include_str!("../../profiles/scenes/two-friends.toml"),
    ),
    ("group", include_str!("../../profiles/scenes/group.toml")),
    ("walker", include_str!("../../profiles/scenes/walker.toml")),
    (
        "circles",
        include_str!("../../profiles/scenes/circles.toml"),
    ),
    (
        "landscape",
        include_str!("../../profiles/scenes/landscape.toml"),
    ),
];

/// The box the drone may fly in (also the oracle's search space).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Volume {
    /// South-west-bottom corner.
    pub min: [f64; 3],
    /// North-east-top corner.
    pub max: [f64; 3],
}

impl Volume {
    /// Whether a point lies inside (edges included).
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] - 1e-9 && p[i] <= self.max[i] + 1e-9)
    }
}

/// What a subject is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SubjectKind {
    /// A standing person with a textured face.
    Person,
    /// The paper's concentric-circle board.
    Circles,
}

/// One subject of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSubject {
    /// Person or circle board.
    pub kind: SubjectKind,
    /// East, m.
    pub x: f64,
    /// North, m.
    pub y: f64,
    /// Person: standing height; circles: height of the board's centre. Metres.
    pub height: f64,
    /// Person: which face texture (`astronaut` or `hopper`).
    #[serde(default)]
    pub face: Option<String>,
    /// The way the subject faces, degrees clockwise from north (180 = south).
    #[serde(default = "default_facing")]
    pub facing_deg: f64,
    /// Velocity, m/s (east, north).
    #[serde(default)]
    pub walk: [f64; 2],
    /// Seconds after the start when the walk ends and the subject stands (`None`: it
    /// never does).
    #[serde(default)]
    pub walk_until: Option<f64>,
    /// Circles: the outer ring's radius, m.
    #[serde(default)]
    pub radius: Option<f64>,
    /// Turns, in time order: `[t, facing_deg]` begins, `t` seconds after the start, a
    /// turn the short way round to face `facing_deg`, at `TURN_RATE_DEG_S`.
    #[serde(default)]
    pub turns: Vec<[f64; 2]>,
}

/// How fast a subject turns, degrees a second.
pub(crate) const TURN_RATE_DEG_S: f64 = 90.0;

fn default_facing() -> f64 {
    180.0
}

impl SceneSubject {
    /// Where the subject stands `t` seconds after the start (east, north), m: walking
    /// at `walk` until `walk_until`.
    pub fn position_at(&self, t: f64) -> [f64; 2] {
        let walked = self.walk_until.map_or(t, |until| t.min(until)).max(0.0);
        [
            self.x + self.walk[0] * walked,
            self.y + self.walk[1] * walked,
        ]
    }

    /// The way the subject faces `t` seconds after the start, degrees clockwise from
    /// north: `facing_deg`, then each turn in order, a later turn taking over from
    /// wherever the one before had got to.
    pub fn facing_at(&self, t: f64) -> f64 {
        let mut heading = self.facing_deg;
        for (k, &[start, target]) in self.turns.iter().enumerate() {
            if t < start {
                break;
            }
            let until = self.turns.get(k + 1).map_or(t, |next| next[0].min(t));
            let left = (target - heading + 540.0).rem_euclid(360.0) - 180.0;
            let can = TURN_RATE_DEG_S * (until - start).max(0.0);
            heading += left.signum() * left.abs().min(can);
        }
        heading
    }
}

/// What a structure is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StructureKind {
    /// A building or wall: an axis-aligned box.
    Box,
    /// A post or lamp pole: a thin upright prism.
    Pole,
}

/// A static structure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Structure {
    /// Box or pole.
    pub kind: StructureKind,
    /// Centre of the box, m.
    pub center: [f64; 3],
    /// Extent along x, y, z, m (a pole: diameter, diameter, height).
    pub size: [f64; 3],
}

/// The wind.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Mean wind, m/s (east, north).
    #[serde(default)]
    pub mean: [f64; 2],
    /// Standard deviation of the gusts, m/s.
    #[serde(default)]
    pub gust: f64,
}

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The scene's name.
    pub name: String,
    /// One line about it.
    #[serde(default)]
    pub description: String,
    /// The camera.
    #[serde(default)]
    pub camera: CameraSpec,
    /// Where the drone takes off (z: the hover height after take-off).
    pub start: Pose,
    /// Where it may fly.
    pub volume: Volume,
    /// People and targets.
    #[serde(default, rename = "subject")]
    pub subjects: Vec<SceneSubject>,
    /// Buildings and poles.
    #[serde(default, rename = "structure")]
    pub structures: Vec<Structure>,
    /// The wind.
    #[serde(default)]
    pub wind: Wind,
}

/// The face textures a person may wear.
pub(crate) const FACES: [&str; 2] = ["astronaut", "hopper"];

struct Check<'a> {
    file: &'a str,
}

impl Check<'_> {
    fn range(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(ConfigError::Value {
                file: self.file.to_string(),
                key: key.to_string(),
                value: v.to_string(),
                allowed: format!("a number from {lo} to {hi}{unit}"),
            })
        }
    }

    fn fail(&self, key: &str, value: impl ToString, allowed: &str) -> ConfigError {
        ConfigError::Value {
            file: self.file.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// The largest extent of a scene's flight volume on each axis (x, y, z), m.
pub(crate) const MAX_EXTENT_M: [f64; 3] = [200.0, 200.0, 120.0];

impl Scene {
    /// Parses and checks a scene; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Scene, ConfigError> {
        let scene: Scene = crate::config::parse_toml(file, text)?;
        scene.validate(file)?;
        Ok(scene)
    }

    fn validate(&self, file: &str) -> Result<(), ConfigError> {
        let c = Check { file };
        let cam = &self.camera;
        c.range("camera.width", cam.width as f64, 64.0, 4096.0, " pixels")?;
        c.range("camera.height", cam.height as f64, 48.0, 4096.0, " pixels")?;
        c.range("camera.hfov_deg", cam.hfov_deg, 20.0, 150.0, " degrees")?;
        let max = crate::config::profiles::STILL_MAX_PX as f64;
        c.range(
            "camera.still_width",
            cam.still_width as f64,
            64.0,
            max,
            " pixels",
        )?;
        c.range(
            "camera.still_height",
            cam.still_height as f64,
            48.0,
            max,
            " pixels",
        )?;
        c.range("camera.tilt_deg", cam.tilt_deg, -45.0, 45.0, " degrees")?;
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            c.range(
                &format!("volume.min[{i}]"),
                self.volume.min[i],
                -1000.0,
                1000.0,
                " m",
            )?;
            let extent = self.volume.max[i] - self.volume.min[i];
            if extent > MAX_EXTENT_M[i] {
                return Err(c.fail(
                    &format!("volume.max[{i}]"),
                    self.volume.max[i],
                    &format!(
                        "at most {} m beyond volume.min[{i}] (a scene is a photo shoot, not a survey: the {axis} extent may be up to {} m)",
                        MAX_EXTENT_M[i], MAX_EXTENT_M[i]
                    ),
                ));
            }
            if self.volume.max[i] <= self.volume.min[i] || !self.volume.max[i].is_finite() {
                return Err(c.fail(
                    &format!("volume.max[{i}]"),
                    self.volume.max[i],
                    &format!(
                        "a value greater than volume.min[{i}] (the {axis} extent must be positive)"
                    ),
                ));
            }
        }
        if self.volume.min[2] < 0.2 {
            return Err(c.fail(
                "volume.min[2]",
                self.volume.min[2],
                "at least 0.2 m above the ground",
            ));
        }
        let s = &self.start;
        c.range("start.yaw_deg", s.yaw_deg, -360.0, 360.0, " degrees")?;
        if !self.volume.contains([s.x, s.y, s.z]) {
            return Err(c.fail(
                "start",
                format!("({}, {}, {})", s.x, s.y, s.z),
                "a point inside [volume] (min to max on every axis)",
            ));
        }
        for (i, sub) in self.subjects.iter().enumerate() {
            let k = |f: &str| format!("subject[{i}].{f}");
            c.range(&k("x"), sub.x, -1000.0, 1000.0, " m")?;
            c.range(&k("y"), sub.y, -1000.0, 1000.0, " m")?;
            c.range(&k("facing_deg"), sub.facing_deg, -360.0, 360.0, " degrees")?;
            c.range(&k("walk[0]"), sub.walk[0], -3.0, 3.0, " m/s")?;
            c.range(&k("walk[1]"), sub.walk[1], -3.0, 3.0, " m/s")?;
            if let Some(until) = sub.walk_until {
                c.range(&k("walk_until"), until, 0.0, 3600.0, " s after the start")?;
            }
            let mut after = 0.0;
            for (j, &[t, facing]) in sub.turns.iter().enumerate() {
                let at = |f: &str| format!("subject[{i}].turns[{j}]{f}");
                if !(t.is_finite() && t >= after && t <= 3600.0) {
                    let want = if j == 0 {
                        "a time from 0 to 3600 s after the start".to_string()
                    } else {
                        format!("a time from {after} (the turn before) to 3600 s: turns go in time order")
                    };
                    return Err(c.fail(&at("[0]"), t, &want));
                }
                c.range(&at("[1]"), facing, -360.0, 360.0, " degrees")?;
                after = t;
            }
            match sub.kind {
                SubjectKind::Person => {
                    c.range(&k("height"), sub.height, 0.5, 2.5, " m")?;
                    match sub.face.as_deref() {
                        Some(f) if FACES.contains(&f) => {}
                        other => {
                            let found = other.map_or("missing".to_string(), |f| format!("\"{f}\""));
                            return Err(c.fail(&k("face"), found, "\"astronaut\" or \"hopper\""));
                        }
                    }
                    if sub.radius.is_some() {
                        return Err(c.fail(
                            &k("radius"),
                            "set",
                            "no radius for a person (circles only)",
                        ));
                    }
                }
                SubjectKind::Circles => {
                    c.range(&k("height"), sub.height, 0.2, 10.0, " m")?;
                    let r = sub.radius.ok_or_else(|| {
                        c.fail(
                            &k("radius"),
                            "missing",
                            "the outer ring's radius, 0.1 to 3 m",
                        )
                    })?;
                    c.range(&k("radius"), r, 0.1, 3.0, " m")?;
                    if sub.face.is_some() {
                        return Err(c.fail(&k("face"), "set", "no face for circles (people only)"));
                    }
                }
            }
        }
        for (i, st) in self.structures.iter().enumerate() {
            for j in 0..3 {
                c.range(
                    &format!("structure[{i}].center[{j}]"),
                    st.center[j],
                    -1000.0,
                    1000.0,
                    " m",
                )?;
                c.range(
                    &format!("structure[{i}].size[{j}]"),
                    st.size[j],
                    0.01,
                    500.0,
                    " m",
                )?;
            }
        }
        c.range("wind.mean[0]", self.wind.mean[0], -15.0, 15.0, " m/s")?;
        c.range("wind.mean[1]", self.wind.mean[1], -15.0, 15.0, " m/s")?;
        c.range("wind.gust", self.wind.gust, 0.0, 10.0, " m/s")?;
        Ok(())
    }

    /// A built-in scene by name.
    pub fn builtin(name: &str) -> Option<Result<Scene, ConfigError>> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| Scene::parse(&format!("profiles/scenes/{n}.toml"), text))
    }

    /// Loads `--scene NAME|FILE`.
    pub fn load(arg: &str) -> Result<Scene, ConfigError> {
        if looks_like_path(arg) {
            let path = Path::new(arg);
            let text = crate::config::toml_file::read(path)?;
            Scene::parse(arg, &text)
        } else {
            Scene::builtin(arg).unwrap_or_else(|| {
                Err(ConfigError::Unknown {
                    kind: "scene",
                    name: arg.to_string(),
                    known: BUILTIN
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", "),
                })
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_scene_loads() {
        for (name, _) in BUILTIN {
            let s = Scene::builtin(name).unwrap().unwrap();
            assert_eq!(s.name, name);
        }
    }
}
