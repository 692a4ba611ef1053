//! The AR.Drone 2.0 link: AT commands resent every 30 ms from an ephemeral port, navdata
//! read and checked on another, PaVE video over TCP decoded with OpenH264. Ground-station
//! sockets never bind the drone's own port numbers, so an emulator on this machine can.

use crate::drone::{FlightState, Frame, Stick, Telemetry};
use crate::link::net::{
    local_for, resolve, set_stick, wake_pair, Health, SharedHealth, Wake, WakeWait, WallClock,
};
use crate::link::video::{FrameSlot, H264Decoder};
use crate::link::{Link, LinkError};
use crate::proto::ardrone::at::{At, Sequencer};
use crate::proto::ardrone::navdata::{self, CtrlState};
use crate::proto::ardrone::{pave, AT_PORT, NAVDATA_PORT, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::io::Read;
use std::net::{SocketAddr, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The drone's usual address.
pub const DEFAULT_HOST: &str = "192.168.1.1";
/// How often the current command is resent.
const RESEND: Duration = Duration::from_millis(30);

#[derive(Debug, Clone, Copy, PartialEq)]
enum Want {
    Landed,
    Flying,
    Emergency(u8),
}

struct Shared {
    want: Want,
    stick: Stick,
    telemetry: Option<Telemetry>,
    video: FrameSlot,
    last_sequence: Option<u32>,
    watchdog: bool,
}

/// An AR.Drone 2.0 over Wi-Fi.
pub struct ArdroneLink {
    peer: SocketAddr,
    wake: Wake,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    stop: Arc<AtomicBool>,
    clock: WallClock,
    started: Instant,
}

impl ArdroneLink {
    /// Connects to `addr` (host or host:port of the AT port; navdata and video on the
    /// drone's usual ports of that host).
    pub fn connect(addr: &str) -> Result<ArdroneLink, LinkError> {
        let at_peer = resolve(addr, AT_PORT)?;
        let host = at_peer.ip();
        let nav_peer = SocketAddr::new(host, NAVDATA_PORT);
        let video_peer = SocketAddr::new(host, VIDEO_PORT);
        let at_sock = UdpSocket::bind(local_for(&at_peer, 0))?;
        at_sock.connect(at_peer)?;
        let nav_sock = UdpSocket::bind(local_for(&nav_peer, 0))?;
        nav_sock.set_read_timeout(Some(Duration::from_millis(200)))?;
        let shared = Arc::new(Mutex::new(Shared {
            want: Want::Landed,
            stick: Stick::HOVER,
            telemetry: None,
            video: FrameSlot::default(),
            last_sequence: None,
            watchdog: false,
        }));
        let health: SharedHealth = Arc::new(Mutex::new(Health::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let started = Instant::now();
        let (wake, wait) = wake_pair();
        {
            let (sh, st) = (shared.clone(), stop.clone());
            std::thread::Builder::new()
                .name("ardrone-at".into())
                .spawn(move || at_loop(at_sock, &sh, &st, &wait))?;
        }
        {
            let (sh, he, st) = (shared.clone(), health.clone(), stop.clone());
            std::thread::Builder::new()
                .name("ardrone-navdata".into())
                .spawn(move || navdata_loop(nav_sock, nav_peer, &sh, &he, &st, started))?;
        }
        {
            let (sh, he, st) = (shared.clone(), health.clone(), stop.clone());
            std::thread::Builder::new()
                .name("ardrone-video".into())
                .spawn(move || video_loop(video_peer, &sh, &he, &st, started))?;
        }
        Ok(ArdroneLink {
            peer: at_peer,
            wake,
            shared,
            health,
            stop,
            clock: WallClock::default(),
            started,
        })
    }
}

impl Drop for ArdroneLink {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

fn at_loop(sock: UdpSocket, shared: &Mutex<Shared>, stop: &AtomicBool, wait: &WakeWait) {
    let mut seq = Sequencer::new();
    // Start-up: ask for the demo navdata, acknowledge, flat trim on the ground.
    let setup = [
        At::Config("general:navdata_demo".into(), "TRUE".into()),
        At::Ctrl(5, 0),
        At::Ftrim,
    ];
    for g in seq.pack(&setup) {
        let _ = sock.send(&g);
    }
    while !stop.load(Ordering::SeqCst) {
        let cmds = {
            let mut s = shared.lock();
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
            let st = s.stick;
            let pcmd = if st.is_hover() {
                At::Pcmd {
                    flag: 0,
                    roll: 0.0,
                    pitch: 0.0,
                    gaz: 0.0,
                    yaw: 0.0,
                }
            } else {
                At::Pcmd {
                    flag: 1,
                    roll: st.roll as f32,
                    pitch: -st.pitch as f32,
                    gaz: st.throttle as f32,
                    yaw: st.yaw as f32,
                }
            };
            let mut v = vec![reference, pcmd];
            if s.watchdog {
                v.push(At::Comwdg);
            }
            v
        };
        for g in seq.pack(&cmds) {
            let _ = sock.send(&g);
        }
        wait.sleep(RESEND);
    }
}

fn navdata_loop(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
    started: Instant,
) {
    let mut buf = [0u8; 4096];
    let mut last_hello = Instant::now() - Duration::from_secs(10);
    while !stop.load(Ordering::SeqCst) {
        // Wake the navdata stream (and keep asking while it is silent).
        if health.lock().silent_s() > 0.5 && last_hello.elapsed() > Duration::from_millis(500) {
            let _ = sock.send_to(&[1, 0, 0, 0], peer);
            last_hello = Instant::now();
        }
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        if from.ip() != peer.ip() {
            health.lock().bad();
            continue;
        }
        let nav = match navdata::parse(&buf[..n]) {
            Ok(nav) => nav,
            Err(_) => {
                health.lock().bad();
                continue;
            }
        };
        let mut s = shared.lock();
        if s.last_sequence.is_some_and(|last| nav.sequence <= last) && nav.sequence > 1 {
            // Out of order or repeated.
            health.lock().bad();
            continue;
        }
        s.last_sequence = Some(nav.sequence);
        s.watchdog = nav.state & navdata::STATE_WATCHDOG != 0;
        let Some(d) = nav.demo else {
            // Bootstrap: no demo option yet (the AT thread asks for it).
            health.lock().good();
            continue;
        };
        let yaw = crate::drone::heading_deg(d.psi as f64 / 1000.0);
        let body = Vector2::new(d.v_mm_s[0] as f64, d.v_mm_s[1] as f64) / 1000.0;
        let world = crate::drone::world_velocity(body, yaw);
        let (e, n_) = (world.x, world.y);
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
        let mut h = health.lock();
        h.telemetry();
        s.telemetry = Some(Telemetry {
            t: started.elapsed().as_secs_f64(),
            state,
            altitude: d.altitude_mm as f64 / 1000.0,
            roll_deg: d.phi as f64 / 1000.0,
            pitch_deg: d.theta as f64 / 1000.0,
            yaw_deg: yaw,
            velocity: [e, n_, d.v_mm_s[2] as f64 / 1000.0],
            battery: d.battery as f64,
            position: None,
            gps: None,
            health: h.snapshot(),
        });
    }
}

fn video_loop(
    peer: SocketAddr,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
    started: Instant,
) {
    let Ok(mut decoder) = H264Decoder::new() else {
        return;
    };
    while !stop.load(Ordering::SeqCst) {
        let Ok(mut tcp) = TcpStream::connect_timeout(&peer, Duration::from_millis(500)) else {
            std::thread::sleep(Duration::from_millis(300));
            continue;
        };
        let _ = tcp.set_read_timeout(Some(Duration::from_millis(300)));
        let _ = tcp.set_nodelay(true);
        let mut reader = pave::Reader::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut skipped = 0;
        while !stop.load(Ordering::SeqCst) {
            match tcp.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => reader.push(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue
                }
                Err(_) => break,
            }
            while let Some((h, payload)) = reader.next_frame() {
                if h.codec != pave::CODEC_H264 {
                    health.lock().bad();
                    continue;
                }
                decoder.decode_into(&payload, health, |img| {
                    shared
                        .lock()
                        .video
                        .put(img, started.elapsed().as_secs_f64())
                });
            }
            let now_skipped = reader.skipped + reader.bad_headers;
            if now_skipped > skipped {
                health.lock().bad();
                skipped = now_skipped;
            }
        }
    }
}

impl Link for ArdroneLink {
    fn describe(&self) -> String {
        format!("ardrone:{}", self.peer.ip())
    }

    fn takeoff(&mut self) -> Result<(), LinkError> {
        let mut s = self.shared.lock();
        match s.telemetry.map(|t| t.state) {
            None => Err(LinkError::Refused("no navdata from the drone yet".into())),
            Some(FlightState::Landed) => {
                s.want = Want::Flying;
                s.stick = Stick::HOVER;
                Ok(())
            }
            Some(other) => Err(LinkError::Refused(format!(
                "cannot take off while {other:?}"
            ))),
        }
    }

    fn land(&mut self) -> Result<(), LinkError> {
        let mut s = self.shared.lock();
        s.want = Want::Landed;
        s.stick = Stick::HOVER;
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        let mut s = self.shared.lock();
        s.want = Want::Emergency(3);
        s.stick = Stick::HOVER;
        Ok(())
    }

    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        set_stick(&mut self.shared.lock().stick, stick, &self.wake);
        Ok(())
    }

    fn telemetry(&mut self) -> Option<Telemetry> {
        let health = self.health.lock().snapshot();
        let mut t = self.shared.lock().telemetry?;
        t.health = health;
        Some(t)
    }

    fn frame(&mut self) -> Option<Frame> {
        self.shared.lock().video.take()
    }

    fn advance(&mut self, dt: f64) -> Result<(), LinkError> {
        self.clock.advance(dt);
        Ok(())
    }

    fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn ready(&mut self) -> bool {
        self.shared.lock().telemetry.is_some()
    }
}
