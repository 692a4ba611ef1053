//! The AR.Drone 2.0 emulator: AT commands on UDP 5556, navdata on UDP 5554 to whoever
//! sent a datagram there, PaVE-framed H.264 on TCP 5555. Commands with a sequence
//! number not above the last are ignored (1 resets), as the drone does; two seconds
//! without a command and it hovers with the watchdog bit set.

use super::drone::Drone;
use super::EmulatorError;
use super::{run_loop, Command, CommandSink, EmulatorOptions, PeerNotice};
use crate::drone::{body_velocity, FlightState, Stick};
use crate::proto::ardrone::at::{self, At, REF_EMERGENCY_BIT, REF_TAKEOFF_BIT};
use crate::proto::ardrone::navdata::{self, CtrlState, Demo, Navdata};
use crate::proto::ardrone::{pave, AT_PORT, CAMERA, NAVDATA_PORT, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

struct Flags {
    demo: AtomicBool,
    ack: AtomicBool,
    /// The last `AT*REF` had the emergency bit.
    emergency_bit: AtomicBool,
    refs: AtomicU32,
}

fn at_thread(
    sock: UdpSocket,
    tx: CommandSink,
    flags: Arc<Flags>,
    peers: PeerNotice,
    stop: Arc<AtomicBool>,
) {
    let mut buf = [0u8; 2048];
    let mut last_seq = 0u32;
    while !stop.load(Ordering::SeqCst) {
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        peers.heard(from);
        for cmd in at::parse(&buf[..n]) {
            let Ok((seq, cmd)) = cmd else { continue };
            if seq != 1 && seq <= last_seq {
                continue;
            }
            last_seq = seq;
            let c = match cmd {
                At::Ref(v) => {
                    flags.refs.fetch_add(1, Ordering::SeqCst);
                    let e = v & REF_EMERGENCY_BIT != 0;
                    let was = flags.emergency_bit.swap(e, Ordering::SeqCst);
                    if e && !was {
                        Command::Emergency
                    } else if v & REF_TAKEOFF_BIT != 0 {
                        Command::TakeOff
                    } else {
                        Command::Land
                    }
                }
                At::Pcmd {
                    flag,
                    roll,
                    pitch,
                    gaz,
                    yaw,
                } => Command::Stick(if flag & 1 == 0 {
                    Stick::HOVER
                } else {
                    Stick {
                        throttle: gaz as f64,
                        roll: roll as f64,
                        yaw: yaw as f64,
                        pitch: -pitch as f64,
                    }
                }),
                At::Config(k, v) => {
                    if k == "general:navdata_demo" {
                        flags.demo.store(v == "TRUE", Ordering::SeqCst);
                        flags.ack.store(true, Ordering::SeqCst);
                    }
                    Command::KeepAlive
                }
                At::Ctrl(5, _) => {
                    flags.ack.store(false, Ordering::SeqCst);
                    Command::KeepAlive
                }
                _ => Command::KeepAlive,
            };
            if !tx.send(c) {
                return;
            }
        }
    }
}

/// Serves until `stop`; `ready` is told once every socket is bound.
pub fn serve(
    opts: &EmulatorOptions,
    stop: Arc<AtomicBool>,
    ready: Option<mpsc::Sender<()>>,
) -> Result<(), EmulatorError> {
    let bind = |port| SocketAddr::new(opts.bind, port);
    let err = |what: &'static str, port: u16, source: std::io::Error| EmulatorError::Bind {
        what,
        addr: bind(port),
        source,
    };
    let at_sock = UdpSocket::bind(bind(AT_PORT)).map_err(|e| err("AT commands on", AT_PORT, e))?;
    let nav_sock =
        UdpSocket::bind(bind(NAVDATA_PORT)).map_err(|e| err("navdata on", NAVDATA_PORT, e))?;
    let video = TcpListener::bind(bind(VIDEO_PORT)).map_err(|e| err("video on", VIDEO_PORT, e))?;
    for s in [&at_sock, &nav_sock] {
        s.set_read_timeout(Some(Duration::from_millis(100)))?;
    }
    video.set_nonblocking(true)?;
    let flags = Arc::new(Flags {
        demo: AtomicBool::new(false),
        ack: AtomicBool::new(false),
        emergency_bit: AtomicBool::new(false),
        refs: AtomicU32::new(0),
    });
    let (tx, rx) = mpsc::channel();
    let tx = CommandSink::new(tx, opts.command_log.clone());
    {
        let (f, p, s) = (flags.clone(), opts.peers.clone(), stop.clone());
        std::thread::spawn(move || at_thread(at_sock, tx, f, p, s));
    }
    let nav_client: Arc<Mutex<Option<SocketAddr>>> = Arc::default();
    {
        let (sock, client, s) = (nav_sock.try_clone()?, nav_client.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 64];
            while !s.load(Ordering::SeqCst) {
                if let Ok((_, from)) = sock.recv_from(&mut buf) {
                    *client.lock() = Some(from);
                }
            }
        });
    }
    let mut drone = Drone::new(
        opts.scene.clone(),
        Some(CAMERA),
        opts.seed,
        2.0,
        opts.faults.clone(),
    )?;
    if let Some(r) = ready {
        let _ = r.send(());
    }
    let mut viewer: Option<TcpStream> = None;
    let mut sequence = 0u32;
    run_loop(
        &mut drone,
        &rx,
        &stop,
        opts.frame_log.as_ref(),
        |drone, frame| {
            if let Ok((s, _)) = video.accept() {
                let _ = s.set_nodelay(true);
                let _ = s.set_nonblocking(false);
                let _ = s.set_write_timeout(Some(Duration::from_millis(500)));
                viewer = Some(s);
            }
            if drone.silent() {
                return Ok(());
            }
            if let (Some(f), Some(s)) = (frame, viewer.as_mut()) {
                let h = pave::Header {
                    version: 3,
                    codec: pave::CODEC_H264,
                    header_size: 64,
                    payload_size: f.h264.len() as u32,
                    width: f.width as u16,
                    height: f.height as u16,
                    frame_number: f.index as u32,
                    timestamp_ms: f.t_ms,
                    frame_type: if f.key { 1 } else { 3 },
                };
                let mut bytes = h.encode();
                bytes.extend_from_slice(&f.h264);
                if s.write_all(&bytes).is_err() {
                    viewer = None;
                }
            }
            if let Some(to) = *nav_client.lock() {
                sequence += 1;
                let packet = navdata::build(&packet_of(drone, &flags, sequence));
                let _ = nav_sock.send_to(&packet, to);
            }
            Ok(())
        },
    )
}

fn packet_of(drone: &mut Drone, flags: &Flags, sequence: u32) -> Navdata {
    let t = drone.telemetry();
    let mut state = 0;
    if matches!(
        t.state,
        FlightState::Flying | FlightState::TakingOff | FlightState::Landing
    ) {
        state |= navdata::STATE_FLYING;
    }
    let demo = flags.demo.load(Ordering::SeqCst);
    if demo {
        state |= navdata::STATE_NAVDATA_DEMO;
    } else {
        state |= navdata::STATE_BOOTSTRAP;
    }
    if flags.ack.load(Ordering::SeqCst) {
        state |= navdata::STATE_COMMAND_ACK;
    }
    if drone.watchdog_tripped {
        state |= navdata::STATE_WATCHDOG;
    }
    if t.state == FlightState::Emergency {
        state |= navdata::STATE_EMERGENCY;
    }
    if t.battery < 20.0 {
        state |= navdata::STATE_LOW_BATTERY;
    }
    let ctrl_state = match t.state {
        FlightState::Landed | FlightState::Emergency => CtrlState::Landed,
        FlightState::TakingOff => CtrlState::TakingOff,
        FlightState::Flying => CtrlState::Flying,
        FlightState::Landing => CtrlState::Landing,
    };
    let body = body_velocity(Vector2::new(t.velocity[0], t.velocity[1]), t.yaw_deg);
    let (forward, right) = (body.x, body.y);
    let psi = if t.yaw_deg > 180.0 {
        t.yaw_deg - 360.0
    } else {
        t.yaw_deg
    };
    Navdata {
        state,
        sequence,
        demo: demo.then_some(Demo {
            ctrl_state,
            battery: t.battery.round().clamp(0.0, 100.0) as u32,
            theta: (t.pitch_deg * 1000.0) as f32,
            phi: (t.roll_deg * 1000.0) as f32,
            psi: (psi * 1000.0) as f32,
            altitude_mm: (t.altitude * 1000.0) as i32,
            v_mm_s: [
                (forward * 1000.0) as f32,
                (right * 1000.0) as f32,
                (t.velocity[2] * 1000.0) as f32,
            ],
        }),
    }
}
