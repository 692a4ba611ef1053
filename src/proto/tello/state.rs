//! The Tello's state string: `key:value;` pairs ending in `\r\n`. EDU firmware puts
//! mission-pad fields first; unknown keys are skipped, missing ones are an error.

use std::collections::HashMap;

/// The fields the ground station uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TelloState {
    /// Degrees.
    pub pitch: f64,
    /// Degrees.
    pub roll: f64,
    /// Degrees, -180..180, clockwise.
    pub yaw: f64,
    /// Forward speed, cm/s.
    pub vgx: f64,
    /// Rightward speed, cm/s.
    pub vgy: f64,
    /// Upward speed, cm/s.
    pub vgz: f64,
    /// Height above take-off, cm.
    pub h: f64,
    /// Battery, percent.
    pub bat: f64,
}

/// Why a state string was dropped.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateError {
    /// Not text.
    #[error("the state is not text")]
    NotText,
    /// A required key is missing.
    #[error("the state has no `{0}`")]
    Missing(&'static str),
    /// A value is not a number.
    #[error("the state's `{0}` is not a number")]
    NotNumber(&'static str),
}

const KEYS: [&str; 8] = ["pitch", "roll", "yaw", "vgx", "vgy", "vgz", "h", "bat"];

/// Parses one state datagram.
pub fn parse(bytes: &[u8]) -> Result<TelloState, StateError> {
    let text = std::str::from_utf8(bytes).map_err(|_| StateError::NotText)?;
    let pairs: HashMap<&str, &str> = text
        .trim()
        .split(';')
        .filter_map(|kv| kv.split_once(':'))
        .map(|(k, v)| (k.trim(), v.trim()))
        .collect();
    let mut v = [0.0; 8];
    for (i, k) in KEYS.iter().enumerate() {
        let s = pairs.get(k).ok_or(StateError::Missing(k))?;
        v[i] = s
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or(StateError::NotNumber(k))?;
    }
    Ok(TelloState {
        pitch: v[0],
        roll: v[1],
        yaw: v[2],
        vgx: v[3],
        vgy: v[4],
        vgz: v[5],
        h: v[6],
        bat: v[7],
    })
}

/// The state string of `s` (the emulator's side).
pub fn format(s: &TelloState, tof_cm: f64, time_s: u64) -> String {
    format!(
        "pitch:{:.0};roll:{:.0};yaw:{:.0};vgx:{:.0};vgy:{:.0};vgz:{:.0};templ:60;temph:63;tof:{:.0};h:{:.0};bat:{:.0};baro:{:.2};time:{};agx:0.00;agy:0.00;agz:-1000.00;\r\n",
        s.pitch, s.roll, s.yaw, s.vgx, s.vgy, s.vgz, tof_cm, s.h, s.bat, s.h / 100.0, time_s
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_documented_string_parses_and_edu_fields_are_skipped() {
        let s = "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:2;roll:-1;yaw:45;vgx:10;vgy:0;vgz:-3;templ:60;temph:63;tof:120;h:110;bat:87;baro:12.34;time:17;agx:1.00;agy:2.00;agz:-998.00;\r\n";
        let st = parse(s.as_bytes()).unwrap();
        assert_eq!((st.pitch, st.roll, st.yaw), (2.0, -1.0, 45.0));
        assert_eq!((st.vgx, st.vgz, st.h, st.bat), (10.0, -3.0, 110.0, 87.0));
        let again = parse(format(&st, 120.0, 17).as_bytes()).unwrap();
        assert_eq!(again, st);
    }

    #[test]
    fn broken_strings_say_what_is_wrong() {
        assert_eq!(parse(b"pitch:1;roll:2;"), Err(StateError::Missing("yaw")));
        assert_eq!(
            parse(b"pitch:x;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;h:0;bat:50;"),
            Err(StateError::NotNumber("pitch"))
        );
        assert_eq!(parse(&[0xff, 0xfe]), Err(StateError::NotText));
        assert!(parse(b"").is_err());
    }
}
