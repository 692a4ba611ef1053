//! The Tello emulator: commands on UDP 8889 answered `ok`/`error` (take-off and landing
//! answered once done, as the Tello does), `rc` without a reply, the state string at
//! 10 Hz to the client's port 8890, and after `streamon` raw H.264 at 960x720 to its
//! port 11111 in datagrams of at most 1460 bytes (a shorter one ends a frame). Fifteen
//! seconds without a command and it lands.

use super::drone::{body_motion, Drone, EncodedFrame, FPS};
use super::serve::{bind_udp, Emulator, Threads};
use super::{Command, CommandSink, EmulatorError, EmulatorOptions};
use crate::drone::{CameraSpec, FlightState, Telemetry};
use crate::proto::tello::state::{self, TelloState};
use crate::proto::tello::{parse_rc, CAMERA, COMMAND_PORT, STATE_PORT, VIDEO_CHUNK, VIDEO_PORT};
use parking_lot::Mutex;
use std::net::{SocketAddr, UdpSocket};
use std::ops::ControlFlow;
use std::sync::Arc;

/// A reply the main loop owes once the drone gets there.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owed {
    TookOff(SocketAddr),
    Landed(SocketAddr),
}

#[derive(Default)]
struct Session {
    client: Option<SocketAddr>,
    sdk: bool,
    streaming: bool,
    owed: Vec<Owed>,
}

/// What the command thread reads off a datagram from `from`: the drone's command, and
/// the session's part of it (SDK mode, the video, replies owed).
fn command(
    text: &str,
    from: SocketAddr,
    s: &mut Session,
    battery: f64,
    reply: impl Fn(&str),
) -> Option<Command> {
    if text == "command" {
        s.sdk = true;
        reply("ok");
        return Some(Command::KeepAlive);
    }
    if !s.sdk {
        return None;
    }
    if let Some(stick) = parse_rc(text) {
        return Some(Command::Stick(stick));
    }
    Some(match text {
        "takeoff" => {
            s.owed.push(Owed::TookOff(from));
            Command::TakeOff
        }
        "land" => {
            s.owed.push(Owed::Landed(from));
            Command::Land
        }
        "emergency" => {
            reply("ok");
            Command::Emergency
        }
        "streamon" => {
            s.streaming = true;
            reply("ok");
            Command::KeepAlive
        }
        "streamoff" => {
            s.streaming = false;
            reply("ok");
            Command::KeepAlive
        }
        "battery?" => {
            reply(&format!("{battery:.0}"));
            Command::KeepAlive
        }
        _ => {
            reply("error");
            return None;
        }
    })
}

/// The Tello emulator's own part: its sockets, the session, and the motor clock.
pub struct Tello {
    cmd: UdpSocket,
    out: UdpSocket,
    session: Arc<Mutex<Session>>,
    battery: Arc<Mutex<f64>>,
    ticks: u64,
    /// Seconds the motors have run (the state's `time`): it stands still on the ground
    /// and starts from 0 when the drone is switched on, as a Tello's does.
    motor_s: f64,
}

// The trait's items, as every emulator writes them: only their values are its own.
impl Emulator for Tello {
    type Setup = ();
    const CAMERA: Option<CameraSpec> = Some(CAMERA);
    const WATCHDOG_S: f64 = 15.0;

    fn start(
        opts: &EmulatorOptions,
        _: (),
        sink: CommandSink,
        threads: &mut Threads,
    ) -> Result<Tello, EmulatorError> {
        let cmd = bind_udp(SocketAddr::new(opts.bind, COMMAND_PORT), "commands on")?;
        let out = UdpSocket::bind(SocketAddr::new(opts.bind, 0))?;
        let session: Arc<Mutex<Session>> = Arc::default();
        let battery = Arc::new(Mutex::new(100.0));
        let (sock, s, b, peers) = (
            cmd.try_clone()?,
            session.clone(),
            battery.clone(),
            opts.peers.clone(),
        );
        threads.datagrams(cmd.try_clone()?, 1024, move |datagram, from| {
            peers.heard(from);
            let text = String::from_utf8_lossy(datagram).trim().to_string();
            let mut s = s.lock();
            s.client = Some(from);
            let reply = |r: &str| {
                let _ = sock.send_to(r.as_bytes(), from);
            };
            let heard = command(&text, from, &mut s, *b.lock(), reply);
            match heard.map(|c| sink.send(c)) {
                Some(false) => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        });
        Ok(Tello {
            cmd,
            out,
            session,
            battery,
            ticks: 0,
            motor_s: 0.0,
        })
    }

    fn tick(
        &mut self,
        drone: &mut Drone,
        frame: Option<EncodedFrame>,
    ) -> Result<(), EmulatorError> {
        self.ticks += 1;
        let t = drone.telemetry();
        if !matches!(t.state, FlightState::Landed) {
            self.motor_s += 1.0 / FPS;
        }
        *self.battery.lock() = t.battery;
        if drone.watchdog_tripped && matches!(t.state, FlightState::Flying) {
            drone.land();
        }
        let session = self.session.clone();
        let mut s = session.lock();
        self.pay(&mut s.owed, t.state);
        // A Tello sends its state only once `command` has put it in SDK mode.
        let Some(client) = s.client.filter(|_| s.sdk && !drone.silent()) else {
            return Ok(());
        };
        if self.ticks.is_multiple_of(3) {
            let text = state::format(&self.state_of(&t));
            let _ = (self.out).send_to(text.as_bytes(), SocketAddr::new(client.ip(), STATE_PORT));
        }
        if let (Some(f), true) = (frame, s.streaming) {
            self.send_video(f.h264, SocketAddr::new(client.ip(), VIDEO_PORT));
        }
        Ok(())
    }
}

impl Tello {
    /// Answers the take-offs and landings the drone has now finished.
    fn pay(&self, owed: &mut Vec<Owed>, state: FlightState) {
        owed.retain(|o| match o {
            Owed::TookOff(to) if state == FlightState::Flying => {
                let _ = self.cmd.send_to(b"ok", *to);
                false
            }
            Owed::Landed(to) if state == FlightState::Landed => {
                let _ = self.cmd.send_to(b"ok", *to);
                false
            }
            _ => true,
        });
    }

    /// The state string's readings of telemetry `t`.
    fn state_of(&self, t: &Telemetry) -> TelloState {
        let (forward, right, yaw) = body_motion(t);
        TelloState {
            pitch: t.pitch_deg,
            roll: t.roll_deg,
            yaw,
            vgx: forward * 100.0,
            vgy: right * 100.0,
            vgz: t.velocity[2] * 100.0,
            h: t.altitude * 100.0,
            bat: t.battery,
            // The sensor sits about 10 cm above the ground.
            tof: t.altitude * 100.0 + 10.0,
            motor_s: self.motor_s,
        }
    }

    /// Sends one frame to `to` in datagrams of `VIDEO_CHUNK` (a shorter one ends it).
    fn send_video(&self, mut bytes: Vec<u8>, to: SocketAddr) {
        if bytes.len().is_multiple_of(VIDEO_CHUNK) {
            // A trailing zero byte is allowed after a NAL unit; it keeps the last
            // datagram short, which is how the receiver knows the frame ended.
            bytes.push(0);
        }
        for chunk in bytes.chunks(VIDEO_CHUNK) {
            let _ = self.out.send_to(chunk, to);
        }
    }
}
