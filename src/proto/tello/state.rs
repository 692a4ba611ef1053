//! The Tello's state string: `key:value;` pairs ending in `\r\n`. EDU firmware puts
//! mission-pad fields first; unknown keys are skipped. A datagram is taken only whole:
//! every field SDK 2.0 sends must be there, the last pair must be closed by its `;`
//! (a datagram cut short is not), and each value used must be a number inside the
//! physical range a Tello can report. Anything else is refused with the reason.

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
    /// Distance to the ground below from the time-of-flight sensor, cm.
    pub tof: f64,
    /// Seconds the motors have run since the drone was switched on.
    pub motor_s: f64,
}

/// Why a state string was dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// Not text.
    #[error("the state is not text")]
    NotText,
    /// The datagram ends inside a pair: it was cut short.
    #[error("the state is cut short (it does not end with `;`)")]
    Truncated,
    /// A field SDK 2.0 always sends is missing.
    #[error("the state has no `{0}`")]
    Missing(&'static str),
    /// A value is not a number.
    #[error("the state's `{0}` is not a number")]
    NotNumber(&'static str),
    /// A value is outside what a Tello can report.
    #[error("the state's `{key}` is {value}, outside {lo}..{hi}")]
    OutOfRange {
        /// The field.
        key: &'static str,
        /// What it said.
        value: f64,
        /// The lowest believable value.
        lo: f64,
        /// The highest.
        hi: f64,
    },
}

/// Every field of the SDK 2.0 state string, with the range a Tello can report in the
/// field's own unit (degrees, cm/s, degrees C, cm, percent, m, s, thousandths of g).
/// Speeds allow 10 m/s (a Tello tops out near 8), heights 100 m (its firmware stops
/// near 30), the time-of-flight sensor's 6553 "out of range" and accelerations 16 g.
const FIELDS: [(&str, f64, f64); 16] = [
    ("pitch", -180.0, 180.0),
    ("roll", -180.0, 180.0),
    ("yaw", -180.0, 180.0),
    ("vgx", -1000.0, 1000.0),
    ("vgy", -1000.0, 1000.0),
    ("vgz", -1000.0, 1000.0),
    ("templ", -40.0, 150.0),
    ("temph", -40.0, 150.0),
    ("tof", 0.0, 10000.0),
    ("h", -1000.0, 10000.0),
    ("bat", 0.0, 100.0),
    ("baro", -1000.0, 10000.0),
    ("time", 0.0, 1.0e6),
    ("agx", -16000.0, 16000.0),
    ("agy", -16000.0, 16000.0),
    ("agz", -16000.0, 16000.0),
];

/// Parses one state datagram.
pub fn parse(bytes: &[u8]) -> Result<TelloState, StateError> {
    let text = std::str::from_utf8(bytes).map_err(|_| StateError::NotText)?;
    let text = text.trim_end_matches(['\r', '\n']);
    if !text.ends_with(';') {
        return Err(StateError::Truncated);
    }
    let pairs: HashMap<&str, &str> = text
        .split(';')
        .filter_map(|kv| kv.split_once(':'))
        .map(|(k, v)| (k.trim(), v.trim()))
        .collect();
    let mut v = [0.0; FIELDS.len()];
    for (slot, (key, lo, hi)) in v.iter_mut().zip(FIELDS) {
        let text = pairs.get(key).ok_or(StateError::Missing(key))?;
        let value = text
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or(StateError::NotNumber(key))?;
        if !(lo..=hi).contains(&value) {
            return Err(StateError::OutOfRange { key, value, lo, hi });
        }
        *slot = value;
    }
    Ok(TelloState {
        pitch: v[0],
        roll: v[1],
        yaw: v[2],
        vgx: v[3],
        vgy: v[4],
        vgz: v[5],
        tof: v[8],
        h: v[9],
        bat: v[10],
        motor_s: v[12],
    })
}

/// The state string of `s` (the emulator's side).
pub fn format(s: &TelloState) -> String {
    format!(
        "pitch:{:.0};roll:{:.0};yaw:{:.0};vgx:{:.0};vgy:{:.0};vgz:{:.0};templ:60;temph:63;tof:{:.0};h:{:.0};bat:{:.0};baro:{:.2};time:{:.0};agx:0.00;agy:0.00;agz:-1000.00;\r\n",
        s.pitch, s.roll, s.yaw, s.vgx, s.vgy, s.vgz, s.tof, s.h, s.bat, s.h / 100.0, s.motor_s.floor()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const EDU: &str = "mid:-1;x:0;y:0;z:0;mpry:0,0,0;pitch:2;roll:-1;yaw:45;vgx:10;vgy:0;vgz:-3;templ:60;temph:63;tof:120;h:110;bat:87;baro:12.34;time:17;agx:1.00;agy:2.00;agz:-998.00;\r\n";

    #[test]
    fn the_documented_string_parses_and_edu_fields_are_skipped() {
        let st = parse(EDU.as_bytes()).unwrap();
        assert_eq!((st.pitch, st.roll, st.yaw), (2.0, -1.0, 45.0));
        assert_eq!((st.vgx, st.vgz, st.h, st.bat), (10.0, -3.0, 110.0, 87.0));
        assert_eq!((st.tof, st.motor_s), (120.0, 17.0));
        let again = parse(format(&st).as_bytes()).unwrap();
        assert_eq!(again, st);
    }

    #[test]
    fn broken_strings_say_what_is_wrong() {
        assert_eq!(parse(b"pitch:1;roll:2;"), Err(StateError::Missing("yaw")));
        let bad_pitch = EDU.replace("pitch:2", "pitch:x");
        assert_eq!(
            parse(bad_pitch.as_bytes()),
            Err(StateError::NotNumber("pitch"))
        );
        assert_eq!(parse(&[0xff, 0xfe]), Err(StateError::NotText));
        assert!(parse(b"").is_err());
    }

    #[test]
    fn a_datagram_cut_short_is_refused_wherever_it_is_cut() {
        // The field report: a datagram ending `...;tof:140;h:140;bat:9` forced a landing.
        let whole = "pitch:0;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;tof:140;h:140;bat:98;baro:1.40;time:12;agx:0.00;agy:0.00;agz:-1000.00;\r\n";
        assert!(parse(whole.as_bytes()).is_ok());
        let cut = whole.find("bat:9").unwrap() + "bat:9".len();
        assert_eq!(parse(&whole.as_bytes()[..cut]), Err(StateError::Truncated));
        for end in 0..whole.len() - 2 {
            let part = &whole.as_bytes()[..end];
            assert!(parse(part).is_err(), "cut at {end}: {:?}", parse(part));
        }
    }

    #[test]
    fn values_beyond_what_a_tello_can_report_are_refused() {
        for (field, value) in [
            ("vgx:0", "vgx:1e308"),
            ("vgx:0", "vgx:100000"),
            ("bat:98", "bat:250"),
            ("h:140", "h:-50000"),
            ("yaw:0", "yaw:720"),
        ] {
            let whole = "pitch:0;roll:0;yaw:0;vgx:0;vgy:0;vgz:0;templ:60;temph:63;tof:140;h:140;bat:98;baro:1.40;time:12;agx:0.00;agy:0.00;agz:-1000.00;\r\n";
            let text = whole.replace(field, value);
            assert!(
                matches!(parse(text.as_bytes()), Err(StateError::OutOfRange { .. })),
                "{value}: {:?}",
                parse(text.as_bytes())
            );
        }
    }
}
