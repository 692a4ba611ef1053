//! The parameters a ground station reads and sets, and the parameter protocol
//! (PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET, each answered with PARAM_VALUE).
//!
//! Names, types, units and defaults are the firmware's own (PX4's parameter reference,
//! ArduCopter's full parameter list). Integers go on the wire as PX4 sends them (the
//! int's bytes in the float) or as ArduPilot does (the value cast to float).

use crate::proto::mavlink::common::{MavParamType, PARAM_VALUE_DATA};
use crate::proto::mavlink::Autopilot;

/// One parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Param {
    /// Its name (at most 16 characters).
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// Its type on the wire.
    pub kind: MavParamType,
}

const fn real(name: &'static str, value: f64) -> Param {
    Param {
        name,
        value,
        kind: MavParamType::MAV_PARAM_TYPE_REAL32,
    }
}

/// PX4's: take-off height (m), offboard loss timeout (s), auto-disarm after landing and
/// before take-off (s), low battery threshold (fraction).
const PX4: [Param; 5] = [
    real("MIS_TAKEOFF_ALT", 2.5),
    real("COM_OF_LOSS_T", 0.5),
    real("COM_DISARM_LAND", 2.0),
    real("COM_DISARM_PRFLT", 10.0),
    real("BAT_LOW_THR", 0.15),
];

/// ArduCopter's: pilot take-off height (cm, 0 is none), GUIDED setpoint timeout (s),
/// auto-disarm delay (s), failsafe battery capacity (percent here), land speed (cm/s).
const ARDUPILOT: [Param; 5] = [
    real("PILOT_TKOFF_ALT", 0.0),
    real("GUID_TIMEOUT", 3.0),
    Param {
        name: "DISARM_DELAY",
        value: 10.0,
        kind: MavParamType::MAV_PARAM_TYPE_INT8,
    },
    real("BATT_LOW_MAH", 0.0),
    real("LAND_SPEED", 50.0),
];

/// A vehicle's parameters.
#[derive(Debug, Clone)]
pub(crate) struct Params {
    fw: Autopilot,
    list: Vec<Param>,
}

/// Why a PARAM_SET was not taken.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SetError {
    /// No parameter has that name (the firmware stays silent).
    Unknown,
    /// The value is not a number, or does not fit the type.
    Invalid,
}

impl Params {
    /// The firmware's defaults.
    pub fn of(fw: Autopilot) -> Params {
        let list = match fw {
            Autopilot::Px4 => PX4.to_vec(),
            Autopilot::ArduPilot => ARDUPILOT.to_vec(),
        };
        Params { fw, list }
    }

    /// A parameter's value.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.list.iter().find(|p| p.name == name).map(|p| p.value)
    }

    fn index_of(&self, name: &str) -> Option<usize> {
        self.list.iter().position(|p| p.name == name)
    }

    /// PARAM_VALUE for the parameter at `index`.
    pub fn value_message(&self, index: usize) -> Option<PARAM_VALUE_DATA> {
        let p = self.list.get(index)?;
        Some(PARAM_VALUE_DATA {
            param_value: self.encode(p),
            param_count: self.list.len() as u16,
            param_index: index as u16,
            param_id: p.name.into(),
            param_type: p.kind,
        })
    }

    /// PARAM_VALUE of every parameter, for PARAM_REQUEST_LIST.
    pub fn all(&self) -> Vec<PARAM_VALUE_DATA> {
        (0..self.list.len())
            .filter_map(|i| self.value_message(i))
            .collect()
    }

    /// PARAM_VALUE for PARAM_REQUEST_READ: by name, or by index when it is not -1.
    pub fn read(&self, name: &str, index: i16) -> Option<PARAM_VALUE_DATA> {
        let i = if index >= 0 {
            index as usize
        } else {
            self.index_of(name)?
        };
        self.value_message(i)
    }

    /// PARAM_SET: the new PARAM_VALUE, or why not.
    pub fn set(&mut self, name: &str, wire: f32) -> Result<PARAM_VALUE_DATA, SetError> {
        let i = self.index_of(name).ok_or(SetError::Unknown)?;
        let v = self
            .decode(self.list[i].kind, wire)
            .ok_or(SetError::Invalid)?;
        self.list[i].value = v;
        self.value_message(i).ok_or(SetError::Unknown)
    }

    fn encode(&self, p: &Param) -> f32 {
        match (p.kind, self.fw) {
            (MavParamType::MAV_PARAM_TYPE_REAL32, _) | (_, Autopilot::ArduPilot) => p.value as f32,
            (_, Autopilot::Px4) => f32::from_bits(p.value as i32 as u32),
        }
    }

    fn decode(&self, kind: MavParamType, wire: f32) -> Option<f64> {
        let v = match (kind, self.fw) {
            (MavParamType::MAV_PARAM_TYPE_REAL32, _) | (_, Autopilot::ArduPilot) => wire as f64,
            (_, Autopilot::Px4) => wire.to_bits() as i32 as f64,
        };
        let fits = match kind {
            MavParamType::MAV_PARAM_TYPE_INT8 => (-128.0..=127.0).contains(&v) && v.fract() == 0.0,
            _ => true,
        };
        (v.is_finite() && fits).then_some(v)
    }
}

/// The name in a PARAM_* message's `param_id`: up to the first NUL.
pub(crate) fn name_of(id: &[u8]) -> String {
    let end = id.iter().position(|b| *b == 0).unwrap_or(id.len());
    String::from_utf8_lossy(&id[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_take_off_height_reads_sets_and_reads_back() {
        let mut p = Params::of(Autopilot::Px4);
        let v = p.read("MIS_TAKEOFF_ALT", -1).unwrap();
        assert_eq!(v.param_value, 2.5);
        assert_eq!(name_of(&v.param_id[..]), "MIS_TAKEOFF_ALT");
        assert_eq!(v.param_count, 5);
        let v = p.set("MIS_TAKEOFF_ALT", 4.0).unwrap();
        assert_eq!(v.param_value, 4.0);
        assert_eq!(p.get("MIS_TAKEOFF_ALT"), Some(4.0));
        assert_eq!(p.set("NO_SUCH", 1.0), Err(SetError::Unknown));
        assert_eq!(p.set("MIS_TAKEOFF_ALT", f32::NAN), Err(SetError::Invalid));
        assert_eq!(p.all().len(), 5);
    }

    #[test]
    fn integers_are_cast_on_ardupilot() {
        let mut p = Params::of(Autopilot::ArduPilot);
        let v = p.read("DISARM_DELAY", -1).unwrap();
        assert_eq!(v.param_value, 10.0);
        assert_eq!(v.param_type, MavParamType::MAV_PARAM_TYPE_INT8);
        assert_eq!(p.set("DISARM_DELAY", 5.0).unwrap().param_value, 5.0);
        assert_eq!(p.set("DISARM_DELAY", 500.0), Err(SetError::Invalid));
        assert_eq!(p.read("", 1).unwrap().param_value, 3.0, "by index");
    }
}
