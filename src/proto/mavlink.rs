//! MAVLink as PX4 and ArduPilot speak it, on the `mavlink` crate's messages: heartbeat at 1 Hz,
//! COMMAND_LONG with COMMAND_ACK checked, body-frame velocity and yaw-rate setpoints,
//! telemetry from HEARTBEAT, SYS_STATUS, ATTITUDE, GLOBAL_POSITION_INT,
//! LOCAL_POSITION_NED and EXTENDED_SYS_STATE; video as H.264 over RTP.

pub use mavlink::dialects::common;
use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, PositionTargetTypemask, COMMAND_LONG_DATA,
};

/// The port a ground station listens on.
pub const GCS_PORT: u16 = 14550;
/// The port video arrives on.
pub const VIDEO_PORT: u16 = 5600;
/// Velocity and yaw rate only: positions, accelerations and yaw ignored (0x05C7).
pub(crate) const VELOCITY_YAW_RATE: u16 = 0x05C7;
/// `MAV_CMD_COMPONENT_ARM_DISARM` param2 that disarms even in the air.
pub const FORCE_DISARM: f32 = 21196.0;

/// Which autopilot, and so which mode numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autopilot {
    /// ArduCopter: GUIDED 4, LOITER 5, RTL 6, LAND 9.
    ArduPilot,
    /// PX4: main mode in bits 16-23 of custom_mode; OFFBOARD 6, POSCTL 3.
    Px4,
}

impl Autopilot {
    /// The autopilot a heartbeat names. ArduPilot is ArduPilot; PX4, and any other
    /// (a generic autopilot, MAVSDK's own server among them), is flown with PX4's mode
    /// numbers, which follow the common MAVLink conventions.
    pub fn of(a: MavAutopilot) -> Autopilot {
        if a == MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA {
            Autopilot::ArduPilot
        } else {
            Autopilot::Px4
        }
    }

    /// Its MAVLink id.
    pub fn mav(self) -> MavAutopilot {
        match self {
            Autopilot::ArduPilot => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            Autopilot::Px4 => MavAutopilot::MAV_AUTOPILOT_PX4,
        }
    }

    /// The custom mode that takes velocity setpoints: GUIDED, or OFFBOARD.
    pub fn velocity_mode(self) -> u32 {
        match self {
            Autopilot::ArduPilot => 4,
            Autopilot::Px4 => 6 << 16,
        }
    }

    /// Whether `custom` is the mode that takes velocity setpoints (PX4: the main mode).
    pub fn is_velocity_mode(self, custom: u32) -> bool {
        match self {
            Autopilot::ArduPilot => custom == 4,
            Autopilot::Px4 => (custom >> 16) & 0xff == 6,
        }
    }

    /// Whether `custom` is PX4's AUTO.TAKEOFF (ArduPilot has no take-off mode).
    pub fn is_takeoff_mode(self, custom: u32) -> bool {
        self == Autopilot::Px4 && custom == (4 << 16) | (2 << 24)
    }

    /// MAV_CMD_DO_SET_MODE's params 2 and 3 for `custom`: PX4 wants its main and sub
    /// mode apart, ArduPilot the mode number in param 2.
    pub fn set_mode_params(self, custom: u32) -> (f32, f32) {
        match self {
            Autopilot::ArduPilot => (custom as f32, 0.0),
            Autopilot::Px4 => (
                ((custom >> 16) & 0xff) as f32,
                ((custom >> 24) & 0xff) as f32,
            ),
        }
    }

    /// MAV_CMD_DO_SET_MODE's seven params for `custom`: the custom-mode flag, then
    /// `set_mode_params`.
    pub fn set_mode_command(self, custom: u32) -> [f32; 7] {
        let flag = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
        let (p2, p3) = self.set_mode_params(custom);
        [flag, p2, p3, 0.0, 0.0, 0.0, 0.0]
    }

    /// The custom mode that lands.
    pub fn land_mode(self) -> u32 {
        match self {
            Autopilot::ArduPilot => 9,
            // PX4: AUTO (4) main mode, LAND (6) sub mode.
            Autopilot::Px4 => (4 << 16) | (6 << 24),
        }
    }

    /// The mode's name, for the status line.
    pub fn mode_name(self, custom: u32) -> String {
        match self {
            Autopilot::ArduPilot => match custom {
                0 => "STABILIZE".into(),
                4 => "GUIDED".into(),
                5 => "LOITER".into(),
                6 => "RTL".into(),
                9 => "LAND".into(),
                n => format!("mode {n}"),
            },
            Autopilot::Px4 => match ((custom >> 16) & 0xff, (custom >> 24) & 0xff) {
                (1, _) => "MANUAL".into(),
                (2, _) => "ALTCTL".into(),
                (3, _) => "POSCTL".into(),
                (4, 2) => "TAKEOFF".into(),
                (4, 3) => "HOLD".into(),
                (4, 4) => "MISSION".into(),
                (4, 5) => "RTL".into(),
                (4, 6) => "LAND".into(),
                (4, _) => "AUTO".into(),
                (6, _) => "OFFBOARD".into(),
                (7, _) => "STABILIZED".into(),
                (n, _) => format!("main mode {n}"),
            },
        }
    }
}

/// COMMAND_LONG `command` with params 1 to 7 to `target` (system, component).
pub fn command_long(
    command: MavCmd,
    p: [f32; 7],
    target: (u8, u8),
    confirmation: u8,
) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: target.0,
        target_component: target.1,
        confirmation,
    })
}

/// The typemask of a velocity and yaw-rate setpoint.
pub fn velocity_mask() -> PositionTargetTypemask {
    PositionTargetTypemask::from_bits_truncate(VELOCITY_YAW_RATE)
}

/// A short name of a message, for the logs.
pub fn name(m: &MavMessage) -> &'static str {
    use mavlink::Message;
    m.message_name()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_numbers_of_both_autopilots() {
        assert_eq!(Autopilot::ArduPilot.velocity_mode(), 4);
        assert_eq!(Autopilot::Px4.velocity_mode(), 0x0006_0000);
        assert_eq!(Autopilot::Px4.mode_name(6 << 16), "OFFBOARD");
        assert_eq!(Autopilot::ArduPilot.mode_name(9), "LAND");
        assert_eq!(
            Autopilot::of(MavAutopilot::MAV_AUTOPILOT_PX4),
            Autopilot::Px4
        );
        assert_eq!(velocity_mask().bits(), 0x05C7);
        assert_eq!(Autopilot::Px4.set_mode_params(6 << 16), (6.0, 0.0));
        assert_eq!(
            Autopilot::Px4.set_mode_params(Autopilot::Px4.land_mode()),
            (4.0, 6.0)
        );
        assert_eq!(Autopilot::ArduPilot.set_mode_params(4), (4.0, 0.0));
        assert!(Autopilot::Px4.is_velocity_mode(6 << 16));
        assert!(!Autopilot::Px4.is_velocity_mode((4 << 16) | (3 << 24)));
        assert_eq!(Autopilot::Px4.mode_name((4 << 16) | (3 << 24)), "HOLD");
    }
}
