//! Flight modes as each firmware numbers them, and the heartbeat flags that go with
//! them.
//!
//! PX4 packs its mode into `custom_mode` as main mode << 16 | sub mode << 24
//! (`px4_custom_mode.h`); ArduCopter's `custom_mode` is its mode number (`mode.h`).

use crate::proto::mavlink::common::MavModeFlag;
use crate::proto::mavlink::Autopilot;

/// What a mode does, as far as the emulator models it. Missions and return-to-launch
/// are not flown: asking for them is refused as a mode the vehicle does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Sticks straight to attitude (PX4 MANUAL or STABILIZED; ArduCopter STABILIZE).
    Manual,
    /// Holds height, the sticks move it (PX4 ALTCTL, POSCTL; ArduCopter ALT_HOLD, POSHOLD).
    Position,
    /// Holds where it is (PX4 AUTO.LOITER, "Hold"; ArduCopter LOITER, BRAKE).
    Hold,
    /// Climbs to the take-off height, then holds (PX4 AUTO.TAKEOFF).
    Takeoff,
    /// Lands where it is (PX4 AUTO.LAND; ArduCopter LAND).
    Land,
    /// Flies the ground station's setpoints (PX4 OFFBOARD; ArduCopter GUIDED).
    External,
}

/// PX4's main modes.
mod px4 {
    pub const MANUAL: u32 = 1;
    pub const ALTCTL: u32 = 2;
    pub const POSCTL: u32 = 3;
    pub const AUTO: u32 = 4;
    pub const OFFBOARD: u32 = 6;
    pub const STABILIZED: u32 = 7;
    /// AUTO's sub modes.
    pub const TAKEOFF: u32 = 2;
    pub const LOITER: u32 = 3;
    #[cfg(test)]
    pub const RTL: u32 = 5;
    pub const LAND: u32 = 6;

    pub const fn pack(main: u32, sub: u32) -> u32 {
        (main << 16) | (sub << 24)
    }
}

/// ArduCopter's mode numbers.
mod copter {
    pub const STABILIZE: u32 = 0;
    pub const ALT_HOLD: u32 = 2;
    pub const GUIDED: u32 = 4;
    pub const LOITER: u32 = 5;
    #[cfg(test)]
    pub const RTL: u32 = 6;
    pub const LAND: u32 = 9;
    pub const POSHOLD: u32 = 16;
    pub const BRAKE: u32 = 17;
}

impl Mode {
    /// The `custom_mode` a heartbeat carries for this mode.
    pub fn custom(self, fw: Autopilot) -> u32 {
        match fw {
            Autopilot::Px4 => match self {
                Mode::Manual => px4::pack(px4::MANUAL, 0),
                Mode::Position => px4::pack(px4::POSCTL, 0),
                Mode::Hold => px4::pack(px4::AUTO, px4::LOITER),
                Mode::Takeoff => px4::pack(px4::AUTO, px4::TAKEOFF),
                Mode::Land => px4::pack(px4::AUTO, px4::LAND),
                Mode::External => px4::pack(px4::OFFBOARD, 0),
            },
            Autopilot::ArduPilot => match self {
                Mode::Manual => copter::STABILIZE,
                Mode::Position => copter::POSHOLD,
                Mode::Hold => copter::LOITER,
                // ArduCopter has no take-off mode: it takes off in GUIDED.
                Mode::Takeoff | Mode::External => copter::GUIDED,
                Mode::Land => copter::LAND,
            },
        }
    }

    /// The mode a `custom_mode` names, `None` for one this vehicle does not fly.
    pub fn of(fw: Autopilot, custom: u32) -> Option<Mode> {
        match fw {
            Autopilot::Px4 => {
                let (main, sub) = ((custom >> 16) & 0xff, (custom >> 24) & 0xff);
                match (main, sub) {
                    (px4::MANUAL | px4::STABILIZED, _) => Some(Mode::Manual),
                    (px4::ALTCTL | px4::POSCTL, _) => Some(Mode::Position),
                    (px4::OFFBOARD, _) => Some(Mode::External),
                    (px4::AUTO, px4::LOITER) => Some(Mode::Hold),
                    (px4::AUTO, px4::TAKEOFF) => Some(Mode::Takeoff),
                    (px4::AUTO, px4::LAND) => Some(Mode::Land),
                    _ => None,
                }
            }
            Autopilot::ArduPilot => match custom {
                copter::STABILIZE => Some(Mode::Manual),
                copter::ALT_HOLD | copter::POSHOLD => Some(Mode::Position),
                copter::LOITER | copter::BRAKE => Some(Mode::Hold),
                copter::GUIDED => Some(Mode::External),
                copter::LAND => Some(Mode::Land),
                _ => None,
            },
        }
    }

    /// The `custom_mode` a DO_SET_MODE's params 2 and 3 ask for: PX4 takes the main and
    /// sub mode apart, ArduPilot the mode number in param 2.
    pub fn requested(fw: Autopilot, param2: f32, param3: f32) -> u32 {
        let n = |p: f32| {
            if p.is_finite() && p >= 0.0 {
                p as u32
            } else {
                u32::MAX
            }
        };
        match fw {
            Autopilot::Px4 => {
                let (main, sub) = (n(param2), n(param3));
                if main > 0xff || sub > 0xff {
                    u32::MAX
                } else {
                    px4::pack(main, sub)
                }
            }
            Autopilot::ArduPilot => n(param2),
        }
    }

    /// The heartbeat's `base_mode` in this mode.
    pub fn base_mode(self, armed: bool) -> MavModeFlag {
        let mut f = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
        match self {
            Mode::Manual | Mode::Position => f |= MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
            Mode::External => f |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
            Mode::Hold | Mode::Takeoff | Mode::Land => {
                f |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
                    | MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED
            }
        }
        if armed {
            f |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        f
    }

    /// The mode a vehicle of `fw` is in after boot: PX4 holds, ArduCopter stabilizes.
    pub fn at_boot(fw: Autopilot) -> Mode {
        match fw {
            Autopilot::Px4 => Mode::Hold,
            Autopilot::ArduPilot => Mode::Manual,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Mode; 6] = [
        Mode::Manual,
        Mode::Position,
        Mode::Hold,
        Mode::Takeoff,
        Mode::Land,
        Mode::External,
    ];

    #[test]
    fn px4_modes_round_trip_through_custom_mode() {
        for m in ALL {
            assert_eq!(Mode::of(Autopilot::Px4, m.custom(Autopilot::Px4)), Some(m));
        }
        assert_eq!(Mode::External.custom(Autopilot::Px4), 0x0006_0000);
        assert_eq!(Mode::Hold.custom(Autopilot::Px4), 0x0304_0000);
        // AUTO.MISSION and AUTO.RTL are real PX4 modes this vehicle does not fly.
        assert_eq!(Mode::of(Autopilot::Px4, px4::pack(px4::AUTO, 4)), None);
        assert_eq!(
            Mode::of(Autopilot::Px4, px4::pack(px4::AUTO, px4::RTL)),
            None
        );
        assert_eq!(
            Mode::requested(Autopilot::Px4, 4.0, 6.0),
            Mode::Land.custom(Autopilot::Px4)
        );
        assert_eq!(Mode::requested(Autopilot::Px4, f32::NAN, 0.0), u32::MAX);
    }

    #[test]
    fn arducopter_modes_round_trip_except_takeoff_which_is_guided() {
        for m in ALL {
            let back = Mode::of(Autopilot::ArduPilot, m.custom(Autopilot::ArduPilot));
            let want = if m == Mode::Takeoff {
                Mode::External
            } else {
                m
            };
            assert_eq!(back, Some(want));
        }
        assert_eq!(Mode::requested(Autopilot::ArduPilot, 4.0, 0.0), 4);
        assert_eq!(Mode::of(Autopilot::ArduPilot, 3), None, "AUTO is not flown");
        assert_eq!(Mode::of(Autopilot::ArduPilot, copter::RTL), None, "nor RTL");
    }

    #[test]
    fn the_armed_flag_follows_arming() {
        assert!(Mode::Hold
            .base_mode(true)
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        assert!(!Mode::Hold
            .base_mode(false)
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        assert!(Mode::External
            .base_mode(false)
            .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    }
}
