//! The Parrot AR.Drone 2.0's wire formats: AT commands over UDP 5556, navdata over
//! UDP 5554, PaVE-framed H.264 video over TCP 5555 (facts in `spec/protocols.md`).

pub mod at;
pub mod navdata;
pub mod pave;

/// AT commands: the drone's UDP port.
pub const AT_PORT: u16 = 5556;
/// Navdata: the drone's UDP port.
pub const NAVDATA_PORT: u16 = 5554;
/// Video: the drone's TCP port.
pub const VIDEO_PORT: u16 = 5555;

/// The AR.Drone 2.0's front camera: 1280x720, about 92 degrees across, fixed to the
/// airframe (the emulator renders with it; the `ardrone` profile says the same).
pub const CAMERA: crate::drone::CameraSpec = crate::drone::CameraSpec {
    width: 1280,
    height: 720,
    hfov_deg: 92.0,
    tilt_deg: 8.0,
    mount: crate::drone::Mount::Body,
    // No MAVLink camera to take them on the link: its stills are frames of the same camera.
    still_width: 1280,
    still_height: 720,
};
