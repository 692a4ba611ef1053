//! What a vehicle with an autopilot says of itself besides its motion: its own flight
//! mode, and its satellite receiver's fix (MAVLink HEARTBEAT and GPS_RAW_INT). Copy, like
//! the telemetry sample it rides in.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The vehicle's own report.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VehicleReport {
    /// Its autopilot's flight mode (`OFFBOARD`, `GUIDED`, `POSCTL`, ...).
    pub mode: Option<ModeName>,
    /// Its satellite fix.
    pub fix: Option<GpsFix>,
    /// Satellites it sees.
    pub satellites: Option<u8>,
    /// Its gimbal, where it has one (MAVLink gimbal protocol v2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gimbal: Option<GimbalReport>,
    /// Its camera's component id, where a camera has been heard.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<u8>,
}

/// How fast a simulated gimbal turns unless the profile says otherwise, degrees/s.
pub const GIMBAL_RATE_DEG_S: f64 = 60.0;
/// A simulated gimbal's pitch range, degrees (positive up): straight down to 30 degrees
/// up, as most camera gimbals.
pub const GIMBAL_PITCH_RANGE_DEG: (f64, f64) = (-90.0, 30.0);
/// A gimbal whose attitude has not been heard for this long, s, is not answering.
pub const GIMBAL_SILENT_AFTER_S: f64 = 1.0;

impl GimbalReport {
    /// `pitch_deg` within the reported range (`None` if it is not a number).
    pub fn clamp(&self, pitch_deg: f64) -> Option<f64> {
        pitch_deg
            .is_finite()
            .then(|| pitch_deg.clamp(self.pitch_min_deg, self.pitch_max_deg))
    }
}

/// A vehicle's gimbal as the station knows it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GimbalReport {
    /// Pitch now, degrees, positive up (none until its attitude is heard).
    pub pitch_deg: Option<f64>,
    /// Yaw now in the vehicle's frame, degrees, positive right.
    pub yaw_deg: Option<f64>,
    /// Its lowest pitch, degrees.
    pub pitch_min_deg: f64,
    /// Its highest pitch, degrees.
    pub pitch_max_deg: f64,
    /// Whether the station holds its primary control.
    pub ours: bool,
    /// Whether anybody holds it.
    pub controlled: bool,
    /// Seconds since its attitude was last heard (none before it was): a gimbal that
    /// stops reporting is taken as not answering.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_age_s: Option<f64>,
}

/// A satellite receiver's fix, as MAVLink's GPS_FIX_TYPE names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GpsFix {
    /// No receiver.
    NoGps,
    /// A receiver, no fix.
    NoFix,
    /// A 2D fix.
    Fix2d,
    /// A 3D fix.
    Fix3d,
    /// A 3D fix with differential corrections.
    Dgps,
    /// RTK, float solution.
    RtkFloat,
    /// RTK, fixed solution.
    RtkFixed,
    /// A static fix (a base station).
    Static,
    /// Precise point positioning.
    Ppp,
}

impl GpsFix {
    /// As the telemetry panel says it.
    pub fn name(self) -> &'static str {
        match self {
            GpsFix::NoGps => "no GPS",
            GpsFix::NoFix => "no fix",
            GpsFix::Fix2d => "2D fix",
            GpsFix::Fix3d => "3D fix",
            GpsFix::Dgps => "DGPS",
            GpsFix::RtkFloat => "RTK float",
            GpsFix::RtkFixed => "RTK fixed",
            GpsFix::Static => "static",
            GpsFix::Ppp => "PPP",
        }
    }

    /// Whether the position can be believed (a 3D fix or better).
    pub fn has_position(self) -> bool {
        !matches!(self, GpsFix::NoGps | GpsFix::NoFix | GpsFix::Fix2d)
    }
}

/// A flight mode's name, at most `ModeName::MAX` bytes (longer names are cut at a
/// character boundary), kept inline so that the telemetry sample stays `Copy`.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct ModeName {
    bytes: [u8; ModeName::MAX],
    len: u8,
}

impl ModeName {
    /// The longest name kept, bytes.
    pub const MAX: usize = 23;

    /// `text`, cut to `MAX` bytes.
    pub fn new(text: &str) -> ModeName {
        let mut end = text.len().min(Self::MAX);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        let mut bytes = [0u8; Self::MAX];
        bytes[..end].copy_from_slice(&text.as_bytes()[..end]);
        ModeName {
            bytes,
            len: end as u8,
        }
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        // Built from a `&str` cut at a character boundary: always UTF-8.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or_default()
    }
}

impl std::fmt::Debug for ModeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl Serialize for ModeName {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for ModeName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<ModeName, D::Error> {
        let text = String::deserialize(d)?;
        Ok(ModeName::new(&text))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mode_name_is_kept_whole_or_cut_at_a_character_boundary_and_round_trips() {
        assert_eq!(ModeName::new("OFFBOARD").as_str(), "OFFBOARD");
        let long = "é".repeat(20); // 40 bytes: cut to 22, a whole number of é
        assert_eq!(ModeName::new(&long).as_str(), "é".repeat(11));
        let r = VehicleReport {
            mode: Some(ModeName::new("GUIDED")),
            fix: Some(GpsFix::RtkFixed),
            satellites: Some(17),
            ..Default::default()
        };
        let json = serde_json::to_string(&r).unwrap();
        assert_eq!(
            json,
            r#"{"mode":"GUIDED","fix":"rtk_fixed","satellites":17}"#
        );
        assert_eq!(serde_json::from_str::<VehicleReport>(&json).unwrap(), r);
        assert!(GpsFix::Fix3d.has_position() && !GpsFix::Fix2d.has_position());
    }
}
