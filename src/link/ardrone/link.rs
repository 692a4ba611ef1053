//! The AR.Drone 2.0 link: AT commands resent every 30 ms from an ephemeral port, navdata
//! read and checked on another, PaVE video over TCP decoded with OpenH264. Each is a task
//! on the links' runtime, ended when the link is dropped. Ground-station sockets never
//! bind the drone's own port numbers, so an emulator on this machine can.

use crate::drone::{FlightState, LinkHealth, Telemetry};
use crate::link::net::{local_for, resolve, Health, SharedHealth, Wake};
use crate::link::net_link::{DroneProtocol, Kit, NetLink, Order};
use crate::link::runtime::udp;
use crate::link::LinkError;
use crate::proto::ardrone::at::{At, Sequencer};
use crate::proto::ardrone::navdata::{self, CtrlState, Navdata};
use crate::proto::ardrone::{pave, AT_PORT, NAVDATA_PORT, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::AsyncReadExt;
use tokio::net::{TcpStream, UdpSocket};
use tokio::sync::mpsc;

/// The drone's usual address.
pub(crate) const DEFAULT_HOST: &str = "192.168.1.1";
/// How often the current command is resent.
const RESEND: Duration = Duration::from_millis(30);
/// How long navdata may be silent before the wake-up packet is sent again.
const HELLO_EVERY: Duration = Duration::from_millis(500);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Want {
    Landed,
    Flying,
    Emergency(u8),
}

/// The AR.Drone's own part of what its tasks and the link share.
pub struct State {
    want: Want,
    telemetry: Option<Telemetry>,
    last_sequence: Option<u32>,
    watchdog: bool,
}

type Shared = crate::link::net_link::Shared<State>;

/// The AR.Drone's own part of the link: its address.
pub struct Ardrone {
    peer: SocketAddr,
}

/// An AR.Drone 2.0 over Wi-Fi.
pub type ArdroneLink = NetLink<Ardrone>;

impl ArdroneLink {
    /// Connects to `addr` (host or host:port of the AT port; navdata and video on the
    /// drone's usual ports of that host).
    pub fn connect(addr: &str) -> Result<ArdroneLink, LinkError> {
        let at_peer = resolve(addr, AT_PORT)?;
        let host = at_peer.ip();
        let nav_peer = SocketAddr::new(host, NAVDATA_PORT);
        let video_peer = SocketAddr::new(host, VIDEO_PORT);
        let (kit, units) = Kit::new()?;
        let tasks = &kit.tasks;
        let at_sock = udp(tasks, std::net::UdpSocket::bind(local_for(&at_peer, 0))?)?;
        tasks.block_on(at_sock.connect(at_peer))?;
        let nav_sock = udp(tasks, std::net::UdpSocket::bind(local_for(&nav_peer, 0))?)?;
        let shared = Arc::new(Mutex::new(Shared::new(State {
            want: Want::Landed,
            telemetry: None,
            last_sequence: None,
            watchdog: false,
        })));
        let health = kit.health.clone();
        tasks.spawn(commands(at_sock, shared.clone(), kit.wake.clone()));
        tasks.spawn(navdata_in(
            nav_sock,
            nav_peer,
            shared.clone(),
            health.clone(),
            kit.started,
        ));
        tasks.spawn(video_in(video_peer, units, health));
        Ok(kit.link(Ardrone { peer: at_peer }, shared))
    }
}

/// The AT commands for this moment: the reference (take off, land or the emergency
/// toggle), the stick, and the watchdog reset when the drone asks for it.
fn commands_now(s: &mut Shared) -> Vec<At> {
    let reference = match s.want {
        Want::Landed => At::land(),
        Want::Flying => At::takeoff(),
        Want::Emergency(n) => {
            // The emergency bit is a toggle: send it a few times, then land.
            s.want = if n > 1 {
                Want::Emergency(n - 1)
            } else {
                Want::Landed
            };
            At::emergency()
        }
    };
    let pcmd = At::pcmd(s.stick);
    let mut v = vec![reference, pcmd];
    if s.watchdog {
        v.push(At::Comwdg);
    }
    v
}

async fn commands(sock: UdpSocket, shared: Arc<Mutex<Shared>>, wake: Wake) {
    let mut seq = Sequencer::new();
    // Start-up: ask for the demo navdata, acknowledge, flat trim on the ground.
    let setup = [
        At::Config("general:navdata_demo".into(), "TRUE".into()),
        At::Ctrl(5, 0),
        At::Ftrim,
    ];
    for g in seq.pack(&setup) {
        let _ = sock.send(&g).await;
    }
    loop {
        let cmds = commands_now(&mut shared.lock());
        for g in seq.pack(&cmds) {
            let _ = sock.send(&g).await;
        }
        wake.sleep(RESEND).await;
    }
}

/// The telemetry a navdata packet with its demo option gives.
fn telemetry_of(nav: &Navdata, d: &navdata::Demo, t: f64, health: &Health) -> Telemetry {
    let yaw = crate::drone::heading_deg(d.psi as f64 / 1000.0);
    let body = Vector2::new(d.v_mm_s[0] as f64, d.v_mm_s[1] as f64) / 1000.0;
    let world = crate::drone::world_velocity(body, yaw);
    let state = if nav.state & navdata::STATE_EMERGENCY != 0 {
        FlightState::Emergency
    } else {
        match d.ctrl_state {
            CtrlState::Landed => FlightState::Landed,
            CtrlState::TakingOff => FlightState::TakingOff,
            CtrlState::Landing => FlightState::Landing,
            CtrlState::Flying | CtrlState::Hovering => FlightState::Flying,
            CtrlState::Other(_) => {
                if nav.state & navdata::STATE_FLYING != 0 {
                    FlightState::Flying
                } else {
                    FlightState::Landed
                }
            }
        }
    };
    Telemetry {
        t,
        state,
        altitude: d.altitude_mm as f64 / 1000.0,
        roll_deg: d.phi as f64 / 1000.0,
        pitch_deg: d.theta as f64 / 1000.0,
        yaw_deg: yaw,
        velocity: [world.x, world.y, d.v_mm_s[2] as f64 / 1000.0],
        battery: d.battery as f64,
        position: None,
        gps: None,
        vehicle: None,
        health: health.snapshot(),
    }
}

/// Wakes the navdata stream and keeps its newest packet as telemetry. (Its parameters
/// are those of every link's reader task; the reading is its own.)
async fn navdata_in(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    started: Instant,
) {
    let mut buf = [0u8; 4096];
    let mut last_hello: Option<Instant> = None;
    loop {
        // Wake the navdata stream (and keep asking while it is silent).
        if health.lock().silent_s() > HELLO_EVERY.as_secs_f64()
            && last_hello.is_none_or(|t| t.elapsed() > HELLO_EVERY)
        {
            let _ = sock.send_to(&[1, 0, 0, 0], peer).await;
            last_hello = Some(Instant::now());
        }
        let (n, from) = match tokio::time::timeout(HELLO_EVERY, sock.recv_from(&mut buf)).await {
            Ok(Ok(got)) => got,
            Ok(Err(_)) => {
                tokio::time::sleep(Duration::from_millis(20)).await;
                continue;
            }
            Err(_) => continue,
        };
        if from.ip() != peer.ip() {
            health.lock().bad();
            continue;
        }
        let Ok(nav) = navdata::parse(&buf[..n]) else {
            health.lock().bad();
            continue;
        };
        let mut s = shared.lock();
        if s.last_sequence.is_some_and(|last| nav.sequence <= last) && nav.sequence > 1 {
            // Out of order or repeated.
            health.lock().bad();
            continue;
        }
        s.last_sequence = Some(nav.sequence);
        s.watchdog = nav.state & navdata::STATE_WATCHDOG != 0;
        let mut h = health.lock();
        let Some(d) = &nav.demo else {
            // Bootstrap: no demo option yet (the AT task asks for it).
            h.good();
            continue;
        };
        h.telemetry();
        s.telemetry = Some(telemetry_of(&nav, d, started.elapsed().as_secs_f64(), &h));
    }
}

/// Connects to the video port (again and again while it refuses or drops), splits the
/// PaVE stream into frames and hands the H.264 ones to the decoder.
async fn video_in(peer: SocketAddr, units: mpsc::Sender<Vec<u8>>, health: SharedHealth) {
    loop {
        let tcp = tokio::time::timeout(Duration::from_millis(500), TcpStream::connect(peer)).await;
        let Ok(Ok(mut tcp)) = tcp else {
            tokio::time::sleep(Duration::from_millis(300)).await;
            continue;
        };
        let _ = tcp.set_nodelay(true);
        let mut reader = pave::Reader::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut skipped = 0;
        loop {
            match tcp.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(n) => reader.push(&buf[..n]),
            }
            while let Some((h, payload)) = reader.next_frame() {
                if h.codec != pave::CODEC_H264 {
                    health.lock().bad();
                    continue;
                }
                if units.send(payload).await.is_err() {
                    return;
                }
            }
            let now_skipped = reader.skipped + reader.bad_headers;
            if now_skipped > skipped {
                health.lock().bad();
                skipped = now_skipped;
            }
        }
    }
}

impl DroneProtocol for Ardrone {
    type State = State;

    fn describe(&self) -> String {
        format!("ardrone:{}", self.peer.ip())
    }

    fn accept(&self, s: &mut Shared, order: Order) -> Result<(), LinkError> {
        s.want = match order {
            Order::TakeOff => match s.telemetry.map(|t| t.state) {
                None => return Err(LinkError::Refused("no navdata from the drone yet".into())),
                Some(FlightState::Landed) => Want::Flying,
                Some(other) => {
                    return Err(LinkError::Refused(format!(
                        "cannot take off while {other:?}"
                    )))
                }
            },
            Order::Land => Want::Landed,
            Order::Emergency => Want::Emergency(3),
        };
        Ok(())
    }

    /// The AT task sends what the state wants, every `RESEND`.
    fn dispatch(&self, _order: Order) {}

    fn telemetry(s: &mut Shared, _now: f64, health: LinkHealth) -> Option<Telemetry> {
        let mut t = s.telemetry?;
        t.health = health;
        Some(t)
    }

    fn heard(s: &State) -> bool {
        s.telemetry.is_some()
    }
}
