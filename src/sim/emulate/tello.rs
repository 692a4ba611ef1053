//! The Tello emulator: commands on UDP 8889 answered `ok`/`error` (take-off and landing
//! answered once done, as the Tello does), `rc` without a reply, the state string at
//! 10 Hz to the client's port 8890, and after `streamon` raw H.264 at 960x720 to its
//! port 11111 in datagrams of at most 1460 bytes (a shorter one ends a frame). Fifteen
//! seconds without a command and it lands.

use super::drone::Drone;
use super::EmulatorError;
use super::{run_loop, Command, CommandSink, EmulatorOptions, PeerNotice};
use crate::drone::{body_velocity, FlightState};
use crate::proto::tello::state::{self, TelloState};
use crate::proto::tello::{parse_rc, CAMERA, COMMAND_PORT, STATE_PORT, VIDEO_CHUNK, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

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

fn command_thread(
    sock: UdpSocket,
    tx: CommandSink,
    session: Arc<Mutex<Session>>,
    battery: Arc<Mutex<f64>>,
    peers: PeerNotice,
    stop: Arc<AtomicBool>,
) {
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::SeqCst) {
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        peers.heard(from);
        let text = String::from_utf8_lossy(&buf[..n]).trim().to_string();
        let mut s = session.lock();
        s.client = Some(from);
        let reply = |r: &str| {
            let _ = sock.send_to(r.as_bytes(), from);
        };
        if text == "command" {
            s.sdk = true;
            reply("ok");
            tx.send(Command::KeepAlive);
            continue;
        }
        if !s.sdk {
            continue;
        }
        if let Some(stick) = parse_rc(&text) {
            tx.send(Command::Stick(stick));
            continue;
        }
        let c = match text.as_str() {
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
                reply(&format!("{:.0}", *battery.lock()));
                Command::KeepAlive
            }
            _ => {
                reply("error");
                continue;
            }
        };
        if !tx.send(c) {
            return;
        }
    }
}

/// Serves until `stop`; `ready` is told once every socket is bound.
pub fn serve(
    opts: &EmulatorOptions,
    stop: Arc<AtomicBool>,
    ready: Option<mpsc::Sender<()>>,
) -> Result<(), EmulatorError> {
    let at = SocketAddr::new(opts.bind, COMMAND_PORT);
    let cmd = UdpSocket::bind(at).map_err(|source| EmulatorError::Bind {
        what: "commands on",
        addr: at,
        source,
    })?;
    cmd.set_read_timeout(Some(Duration::from_millis(100)))?;
    let out = UdpSocket::bind(SocketAddr::new(opts.bind, 0))?;
    let session: Arc<Mutex<Session>> = Arc::default();
    let battery = Arc::new(Mutex::new(100.0));
    let (tx, rx) = mpsc::channel();
    let tx = CommandSink::new(tx, opts.command_log.clone());
    {
        let (sock, s, b, p, st) = (
            cmd.try_clone()?,
            session.clone(),
            battery.clone(),
            opts.peers.clone(),
            stop.clone(),
        );
        std::thread::spawn(move || command_thread(sock, tx, s, b, p, st));
    }
    let mut drone = Drone::new(
        opts.scene.clone(),
        Some(CAMERA),
        opts.seed,
        15.0,
        opts.faults.clone(),
    )?;
    if let Some(r) = ready {
        let _ = r.send(());
    }
    let mut ticks = 0u64;
    // Seconds the motors have run (the state's `time`): it stands still on the ground
    // and starts from 0 when the drone is switched on, as a Tello's does.
    let mut motor_s = 0.0;
    run_loop(
        &mut drone,
        &rx,
        &stop,
        opts.frame_log.as_ref(),
        |drone, frame| {
            ticks += 1;
            let t = drone.telemetry();
            if !matches!(t.state, FlightState::Landed) {
                motor_s += 1.0 / super::drone::FPS;
            }
            *battery.lock() = t.battery;
            if drone.watchdog_tripped && matches!(t.state, FlightState::Flying) {
                drone.land();
            }
            let mut s = session.lock();
            s.owed.retain(|o| match o {
                Owed::TookOff(to) if t.state == FlightState::Flying => {
                    let _ = cmd.send_to(b"ok", *to);
                    false
                }
                Owed::Landed(to) if t.state == FlightState::Landed => {
                    let _ = cmd.send_to(b"ok", *to);
                    false
                }
                _ => true,
            });
            // A Tello sends its state only once `command` has put it in SDK mode.
            let Some(client) = s.client.filter(|_| s.sdk && !drone.silent()) else {
                return Ok(());
            };
            if ticks.is_multiple_of(3) {
                let body = body_velocity(Vector2::new(t.velocity[0], t.velocity[1]), t.yaw_deg);
                let (forward, right) = (body.x, body.y);
                let yaw = if t.yaw_deg > 180.0 {
                    t.yaw_deg - 360.0
                } else {
                    t.yaw_deg
                };
                let st = TelloState {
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
                    motor_s,
                };
                let text = state::format(&st);
                let _ = out.send_to(text.as_bytes(), SocketAddr::new(client.ip(), STATE_PORT));
            }
            if let (Some(f), true) = (frame, s.streaming) {
                let to = SocketAddr::new(client.ip(), VIDEO_PORT);
                let mut bytes = f.h264;
                if bytes.len().is_multiple_of(VIDEO_CHUNK) {
                    // A trailing zero byte is allowed after a NAL unit; it keeps the last
                    // datagram short, which is how the receiver knows the frame ended.
                    bytes.push(0);
                }
                for chunk in bytes.chunks(VIDEO_CHUNK) {
                    let _ = out.send_to(chunk, to);
                }
            }
            Ok(())
        },
    )
}
