//! Profiles: what an operator picks per drone. Shipped in `profiles/*.toml` (compiled
//! in), the user's `<config>/profiles/`, or a path; a file only needs the keys it
//! changes over its `base` (`sim` when it names none). Every value is range-checked in
//! the layer that set it, so the error names that file.

use super::check::Check;
use super::error::ConfigError;
use super::layers::{self, Bottom, Kind, Layered};
use super::paths::user_config_dir;
use crate::config::settings::{
    FailsafeSettings, FenceLimits, GimbalSettings, Limits, PreviewChoice, SaveFailure,
    SearchParams, StrategyKind,
};
use crate::drone::{LinkKind, Mount};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The profiles shipped in `profiles/`, compiled in.
pub(crate) const SHIPPED: [(&str, &str); 5] = [
    ("sim", include_str!("../../profiles/sim.toml")),
    ("ardrone", include_str!("../../profiles/ardrone.toml")),
    ("tello", include_str!("../../profiles/tello.toml")),
    (
        "mavlink-px4",
        include_str!("../../profiles/mavlink-px4.toml"),
    ),
    (
        "mavlink-ardupilot",
        include_str!("../../profiles/mavlink-ardupilot.toml"),
    ),
];

/// The profile used when none is named and no link is chosen.
pub const DEFAULT: &str = "sim";

/// The shipped profile of a kind of drone: what `--link KIND` flies with when no
/// `--profile` is given (its fence, camera and rates, not the simulator's).
pub fn shipped_for(kind: LinkKind) -> &'static str {
    match kind {
        LinkKind::Sim => "sim",
        LinkKind::Ardrone => "ardrone",
        LinkKind::Tello => "tello",
        LinkKind::Mavlink => "mavlink-px4",
    }
}

/// How the preview starts.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewSettings {
    /// The mode asked for (`auto`: ask the terminal).
    pub mode: PreviewChoice,
    /// Preview frames per second.
    pub rate_hz: f64,
}

/// Keyboard settings.
#[derive(Debug, Clone, PartialEq)]
pub struct KeySettings {
    /// How far one press moves its axis.
    pub press_stick: f64,
    /// How long one press holds, s.
    pub press_hold_s: f64,
    /// Remapped bindings: action name, its keys, and the file that set them.
    pub bindings: BTreeMap<String, (Vec<String>, String)>,
}

/// The drone link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkSettings {
    /// Which kind of drone.
    pub protocol: LinkKind,
    /// The drone's address (None: the protocol's usual one).
    pub address: Option<String>,
    /// MAVLink only: the vehicle's MAVLink 2 signing key (`link.signing_key`, 64 hex
    /// digits); never shown.
    pub signing_key: Option<crate::drone::SigningKey>,
}

/// The airframe as the search needs to know it: how fast a full stick moves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rates {
    /// Top horizontal speed at full stick, m/s.
    pub speed_m_s: f64,
    /// Top climb rate at full throttle, m/s.
    pub climb_m_s: f64,
    /// Top yaw rate at full stick, degrees/s.
    pub yaw_rate_deg_s: f64,
}

/// The largest still a profile or scene may give, pixels a side.
pub const STILL_MAX_PX: u32 = 8192;

/// A resolved profile.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Its name.
    pub name: String,
    /// One line about it.
    pub description: String,
    /// The link.
    pub link: LinkSettings,
    /// The camera, where the link does not report it.
    pub camera: crate::drone::CameraSpec,
    /// Stick limits.
    pub limits: Limits,
    /// Full-stick rates.
    pub rates: Rates,
    /// The starting style (a name or a path).
    pub style: String,
    /// The starting strategy.
    pub strategy: StrategyKind,
    /// The search's settings.
    pub search: SearchParams,
    /// Failsafe thresholds.
    pub failsafe: FailsafeSettings,
    /// The geofence: maximum altitude and distance from take-off.
    pub fence: FenceLimits,
    /// Keyboard settings.
    pub keys: KeySettings,
    /// Preview settings.
    pub preview: PreviewSettings,
    /// What happens when a photo cannot be saved.
    pub on_save_failure: SaveFailure,
    /// Vision settings.
    pub vision: VisionSettings,
    /// The camera's pitch gimbal.
    pub gimbal: GimbalSettings,
}

/// What a profile says of vision.
#[derive(Debug, Clone, PartialEq)]
pub struct VisionSettings {
    /// The face detector (`--detector` overrides it).
    pub detector: crate::config::settings::DetectorChoice,
    /// Another copy of the YuNet model (`--model` overrides it).
    pub model: Option<std::path::PathBuf>,
}

/// One profile file, as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileFile {
    base: Option<String>,
    name: Option<String>,
    description: Option<String>,
    #[serde(default)]
    link: LinkFile,
    #[serde(default)]
    camera: CameraFile,
    #[serde(default)]
    limits: LimitsFile,
    #[serde(default)]
    search: SearchFile,
    #[serde(default)]
    failsafe: FailsafeFile,
    #[serde(default)]
    keys: KeysFile,
    #[serde(default)]
    preview: PreviewFile,
    #[serde(default)]
    vision: VisionFile,
    #[serde(default)]
    capture: CaptureFile,
    #[serde(default)]
    gimbal: GimbalFile,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GimbalFile {
    rate_deg_s: Option<f64>,
    simulated: Option<toml::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaptureFile {
    on_save_failure: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkFile {
    protocol: Option<String>,
    address: Option<String>,
    signing_key: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    width: Option<u32>,
    height: Option<u32>,
    hfov_deg: Option<f64>,
    tilt_deg: Option<f64>,
    mount: Option<String>,
    still_width: Option<u32>,
    still_height: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    #[serde(default)]
    stick: StickFile,
    speed_m_s: Option<f64>,
    climb_m_s: Option<f64>,
    yaw_rate_deg_s: Option<f64>,
    max_altitude_m: Option<f64>,
    max_distance_m: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StickFile {
    throttle: Option<f64>,
    roll: Option<f64>,
    yaw: Option<f64>,
    pitch: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SearchFile {
    style: Option<String>,
    strategy: Option<String>,
    tau: Option<f64>,
    delta: Option<f64>,
    chi_y: Option<f64>,
    intervals: Option<Vec<f64>>,
    e_tolerance: Option<f64>,
    pose_tolerance: Option<f64>,
    detilt: Option<toml::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FailsafeFile {
    link_lost_s: Option<f64>,
    battery_warn_pct: Option<f64>,
    battery_land_pct: Option<f64>,
    battery_confirm_s: Option<f64>,
    vision_stall_s: Option<f64>,
    operator_heartbeat_s: Option<f64>,
    operator_lost_grace_s: Option<f64>,
    landing_give_up_s: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct KeysFile {
    press_stick: Option<f64>,
    press_hold_s: Option<f64>,
    #[serde(default)]
    bindings: BTreeMap<String, Vec<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct VisionFile {
    detector: Option<String>,
    model: Option<std::path::PathBuf>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PreviewFile {
    mode: Option<String>,
    rate_hz: Option<f64>,
}

fn kind() -> Kind<'static> {
    Kind {
        noun: "profile",
        shipped_dir: "profiles",
        shipped: &SHIPPED,
        user_dir: user_config_dir().map(|d| d.join("profiles")),
    }
}

/// The names of every profile: shipped, then the user's.
pub fn names() -> Vec<String> {
    kind().names()
}

/// Loads a profile by name or path.
pub fn load(arg: &str) -> Result<Profile, ConfigError> {
    layers::resolve(&kind(), arg)
}

impl Layered for Profile {
    type File = ProfileFile;

    fn base(file: &ProfileFile) -> Option<&str> {
        file.base.as_deref()
    }

    fn bottom(arg: &str) -> Bottom<Profile> {
        Bottom::over_default(arg, DEFAULT, defaults)
    }

    fn apply(&mut self, file: &ProfileFile, check: Check) -> Result<(), ConfigError> {
        file.apply(check, self)
    }

    fn settle(&mut self, arg: &str, files: &[&ProfileFile]) {
        // A file that names no profile is named after itself, not after its base: the
        // status bar says which profile flies.
        if files.iter().all(|f| f.name.is_none()) {
            self.name = std::path::Path::new(arg)
                .file_stem()
                .map_or(arg.to_string(), |s| s.to_string_lossy().into_owned());
        }
    }
}

fn defaults() -> Profile {
    let air = crate::config::settings::Airframe::default();
    Profile {
        name: String::new(),
        description: String::new(),
        link: LinkSettings {
            protocol: LinkKind::Sim,
            address: None,
            signing_key: None,
        },
        camera: crate::drone::CameraSpec {
            width: 1280,
            height: 720,
            hfov_deg: 80.0,
            tilt_deg: 8.0,
            mount: crate::drone::Mount::Gimbal,
            still_width: 4000,
            still_height: 2250,
        },
        limits: Limits::default(),
        rates: Rates {
            speed_m_s: air.top_speed(),
            climb_m_s: air.max_climb,
            yaw_rate_deg_s: air.max_yaw_rate_deg,
        },
        style: "single-thirds".into(),
        strategy: StrategyKind::Servo,
        search: SearchParams::default(),
        failsafe: FailsafeSettings::default(),
        fence: FenceLimits::default(),
        keys: KeySettings {
            press_stick: 0.5,
            press_hold_s: 0.3,
            bindings: BTreeMap::new(),
        },
        preview: PreviewSettings {
            mode: PreviewChoice::Auto,
            rate_hz: 5.0,
        },
        on_save_failure: SaveFailure::default(),
        vision: VisionSettings {
            detector: crate::config::settings::DetectorChoice::Auto,
            model: None,
        },
        gimbal: GimbalSettings::default(),
    }
}

impl ProfileFile {
    fn apply_failsafe(&self, c: &Check, s: &mut FailsafeSettings) -> Result<(), ConfigError> {
        let f = &self.failsafe;
        c.num(
            "failsafe.link_lost_s",
            f.link_lost_s,
            0.2,
            10.0,
            false,
            &mut s.link_lost_s,
        )?;
        c.num(
            "failsafe.battery_warn_pct",
            f.battery_warn_pct,
            0.0,
            90.0,
            false,
            &mut s.battery_warn_pct,
        )?;
        c.num(
            "failsafe.battery_land_pct",
            f.battery_land_pct,
            0.0,
            80.0,
            false,
            &mut s.battery_land_pct,
        )?;
        if s.battery_land_pct >= s.battery_warn_pct {
            let key = if f.battery_land_pct.is_some() {
                "failsafe.battery_land_pct"
            } else {
                "failsafe.battery_warn_pct"
            };
            let v = if f.battery_land_pct.is_some() {
                s.battery_land_pct
            } else {
                s.battery_warn_pct
            };
            return Err(c.err(
                key,
                v,
                "a landing threshold below the warning (battery_land_pct < battery_warn_pct)",
            ));
        }
        c.num(
            "failsafe.battery_confirm_s",
            f.battery_confirm_s,
            0.0,
            60.0,
            false,
            &mut s.battery_confirm_s,
        )?;
        c.num(
            "failsafe.vision_stall_s",
            f.vision_stall_s,
            0.2,
            10.0,
            false,
            &mut s.vision_stall_s,
        )?;
        c.num(
            "failsafe.operator_heartbeat_s",
            f.operator_heartbeat_s,
            0.2,
            30.0,
            false,
            &mut s.operator_heartbeat_s,
        )?;
        c.num(
            "failsafe.operator_lost_grace_s",
            f.operator_lost_grace_s,
            0.0,
            600.0,
            false,
            &mut s.operator_lost_grace_s,
        )?;
        c.num(
            "failsafe.landing_give_up_s",
            f.landing_give_up_s,
            5.0,
            600.0,
            false,
            &mut s.landing_give_up_s,
        )
    }

    fn apply(&self, c: Check, p: &mut Profile) -> Result<(), ConfigError> {
        let file = c.file();
        if let Some(n) = &self.name {
            p.name = n.clone();
        }
        if let Some(d) = &self.description {
            p.description = d.clone();
        }
        if let Some(proto) = &self.link.protocol {
            p.link.protocol = LinkKind::from_name(proto).ok_or_else(|| {
                let names: Vec<&str> = LinkKind::ALL.iter().map(|k| k.name()).collect();
                c.err("link.protocol", format!("{proto:?}"), &names.join(", "))
            })?;
        }
        if let Some(a) = &self.link.address {
            if a.trim().is_empty() {
                return Err(c.err(
                    "link.address",
                    "\"\"",
                    "a host, host:port or connection string",
                ));
            }
            p.link.address = Some(a.clone());
        }
        if let Some(k) = &self.link.signing_key {
            // The value is a secret: the error never repeats it.
            let key = crate::drone::SigningKey::from_hex(k)
                .map_err(|why| c.err("link.signing_key", "(not shown)", &why.to_string()))?;
            if p.link.protocol != LinkKind::Mavlink {
                return Err(c.err(
                    "link.signing_key",
                    "(not shown)",
                    "only with protocol = \"mavlink\": the AR.Drone and the Tello cannot sign",
                ));
            }
            p.link.signing_key = Some(key);
        }
        let cam = &self.camera;
        for (key, v) in [("camera.width", cam.width), ("camera.height", cam.height)] {
            if let Some(v) = v {
                if !(16..=8192).contains(&v) {
                    return Err(c.err(key, v, "a whole number of pixels from 16 to 8192"));
                }
            }
        }
        for (key, v) in [
            ("camera.still_width", cam.still_width),
            ("camera.still_height", cam.still_height),
        ] {
            if let Some(v) = v {
                if !(16..=STILL_MAX_PX).contains(&v) {
                    return Err(c.err(key, v, "a whole number of pixels from 16 to 8192"));
                }
            }
        }
        p.camera.width = cam.width.unwrap_or(p.camera.width);
        p.camera.height = cam.height.unwrap_or(p.camera.height);
        p.camera.still_width = cam.still_width.unwrap_or(p.camera.still_width);
        p.camera.still_height = cam.still_height.unwrap_or(p.camera.still_height);
        c.num(
            "camera.hfov_deg",
            cam.hfov_deg,
            10.0,
            170.0,
            false,
            &mut p.camera.hfov_deg,
        )?;
        c.num(
            "camera.tilt_deg",
            cam.tilt_deg,
            -45.0,
            45.0,
            false,
            &mut p.camera.tilt_deg,
        )?;
        if let Some(m) = &cam.mount {
            p.camera.mount = Mount::from_name(m).ok_or_else(|| {
                c.err(
                    "camera.mount",
                    format!("{m:?}"),
                    "\"body\" (fixed to the airframe) or \"gimbal\" (stabilised)",
                )
            })?;
        }
        let l = &self.limits;
        c.num(
            "limits.speed_m_s",
            l.speed_m_s,
            0.0,
            30.0,
            true,
            &mut p.rates.speed_m_s,
        )?;
        c.num(
            "limits.climb_m_s",
            l.climb_m_s,
            0.0,
            10.0,
            true,
            &mut p.rates.climb_m_s,
        )?;
        c.num(
            "limits.yaw_rate_deg_s",
            l.yaw_rate_deg_s,
            0.0,
            720.0,
            true,
            &mut p.rates.yaw_rate_deg_s,
        )?;
        let s = &self.limits.stick;
        let m = &mut p.limits.max_stick;
        c.num(
            "limits.stick.throttle",
            s.throttle,
            0.0,
            1.0,
            true,
            &mut m[0],
        )?;
        c.num("limits.stick.roll", s.roll, 0.0, 1.0, true, &mut m[1])?;
        c.num("limits.stick.yaw", s.yaw, 0.0, 1.0, true, &mut m[2])?;
        c.num("limits.stick.pitch", s.pitch, 0.0, 1.0, true, &mut m[3])?;
        let f = &self.search;
        if let Some(style) = &f.style {
            p.style = style.clone();
        }
        if let Some(name) = &f.strategy {
            p.strategy = StrategyKind::from_name(name).ok_or_else(|| {
                c.err(
                    "search.strategy",
                    format!("{name:?}"),
                    "servo, simplex, paper, paper-alg1 or paper-tuned",
                )
            })?;
        }
        let q = &mut p.search;
        c.num("search.tau", f.tau, 0.0, 1.0, true, &mut q.tau)?;
        c.num("search.delta", f.delta, 0.0, 10.0, true, &mut q.delta)?;
        c.num("search.chi_y", f.chi_y, 0.0, 1.0, true, &mut q.chi_y)?;
        c.num(
            "search.e_tolerance",
            f.e_tolerance,
            0.0,
            1.0,
            true,
            &mut q.e_tol,
        )?;
        c.num(
            "search.pose_tolerance",
            f.pose_tolerance,
            0.0,
            1.0,
            true,
            &mut q.pose_tol,
        )?;
        if let Some(iv) = &f.intervals {
            let ok = iv.len() == 4 && iv.iter().all(|v| v.is_finite() && *v > 0.0 && *v <= 90.0);
            if !ok {
                return Err(c.err(
                    "search.intervals",
                    format!("{iv:?}"),
                    "four positive steps [dz m, lateral m, yaw deg, forward m], each at most 90",
                ));
            }
            q.intervals = [iv[0], iv[1], iv[2], iv[3]];
        }
        let g = &self.gimbal;
        c.num(
            "gimbal.rate_deg_s",
            g.rate_deg_s,
            1.0,
            720.0,
            false,
            &mut p.gimbal.rate_deg_s,
        )?;
        if let Some(v) = &g.simulated {
            p.gimbal.simulated = v.as_bool().ok_or_else(|| {
                c.err(
                    "gimbal.simulated",
                    v,
                    "true (the simulator flies a pitch gimbal the station points) or false",
                )
            })?;
        }
        if let Some(d) = &f.detilt {
            q.detilt = d.as_bool().ok_or_else(|| {
                c.err(
                    "search.detilt",
                    d,
                    "true (undo a body-mounted camera's tilt before scoring) or false",
                )
            })?;
        }
        c.num(
            "limits.max_altitude_m",
            l.max_altitude_m,
            0.5,
            500.0,
            false,
            &mut p.fence.max_altitude_m,
        )?;
        c.num(
            "limits.max_distance_m",
            l.max_distance_m,
            0.0,
            5000.0,
            true,
            &mut p.fence.max_distance_m,
        )?;
        self.apply_failsafe(&c, &mut p.failsafe)?;
        let k = &self.keys;
        c.num(
            "keys.press_stick",
            k.press_stick,
            0.0,
            1.0,
            true,
            &mut p.keys.press_stick,
        )?;
        c.num(
            "keys.press_hold_s",
            k.press_hold_s,
            0.05,
            2.0,
            false,
            &mut p.keys.press_hold_s,
        )?;
        for (action, keys) in &k.bindings {
            p.keys
                .bindings
                .insert(action.clone(), (keys.clone(), file.to_string()));
        }
        if let Some(mode) = &self.preview.mode {
            p.preview.mode = PreviewChoice::from_name(mode).ok_or_else(|| {
                c.err(
                    "preview.mode",
                    format!("{mode:?}"),
                    &PreviewChoice::names().join(", "),
                )
            })?;
        }
        c.num(
            "preview.rate_hz",
            self.preview.rate_hz,
            0.5,
            30.0,
            false,
            &mut p.preview.rate_hz,
        )?;
        if let Some(name) = &self.capture.on_save_failure {
            p.on_save_failure = SaveFailure::from_name(name).ok_or_else(|| {
                c.err(
                    "capture.on_save_failure",
                    format!("{name:?}"),
                    "\"retry\" (keep the photo in memory and save it again until it is saved) or \"land\"",
                )
            })?;
        }
        if let Some(d) = &self.vision.detector {
            use crate::config::settings::DetectorChoice;
            p.vision.detector = DetectorChoice::from_name(d).ok_or_else(|| {
                c.err(
                    "vision.detector",
                    format!("{d:?}"),
                    &DetectorChoice::names().join(", "),
                )
            })?;
        }
        if let Some(m) = &self.vision.model {
            p.vision.model = Some(m.clone());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_link_has_a_shipped_profile_that_names_that_link() {
        for kind in LinkKind::ALL {
            let p = load(shipped_for(kind)).unwrap();
            assert_eq!(p.link.protocol, kind, "{}", p.name);
        }
    }

    #[test]
    fn the_shipped_profile_is_the_defaults() {
        let p = load("sim").unwrap();
        assert_eq!(p.name, "sim");
        assert_eq!(p.search, SearchParams::default());
        assert_eq!(p.limits, Limits::default());
        assert_eq!(p.preview.mode, PreviewChoice::Auto);
        assert_eq!(p.keys.press_hold_s, 0.3);
    }
}
