//! The AR.Drone 2.0 emulator: AT commands on UDP 5556, navdata on UDP 5554 to whoever
//! sent a datagram there, PaVE-framed H.264 on TCP 5555. Commands with a sequence
//! number not above the last are ignored (1 resets), as the drone does; two seconds
//! without a command and it hovers with the watchdog bit set.

use super::drone::{body_motion, Drone, EncodedFrame};
use super::serve::{bind_udp, Emulator, Threads};
use super::{Command, CommandSink, EmulatorError, EmulatorOptions};
use crate::drone::{CameraSpec, FlightState};
use crate::proto::ardrone::at::{self, At, REF_EMERGENCY_BIT, REF_TAKEOFF_BIT};
use crate::proto::ardrone::navdata::{self, CtrlState, Demo, Navdata};
use crate::proto::ardrone::{pave, AT_PORT, CAMERA, NAVDATA_PORT, VIDEO_PORT};
use parking_lot::Mutex;
use std::io::Write;
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(Default)]
struct Flags {
    demo: AtomicBool,
    ack: AtomicBool,
    /// The last `AT*REF` had the emergency bit.
    emergency_bit: AtomicBool,
    refs: AtomicU32,
}

/// What one AT command asks of the drone; `flags` keep what the navdata tells back.
fn command(cmd: At, flags: &Flags) -> Command {
    match cmd {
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
        other => other.stick().map_or(Command::KeepAlive, Command::Stick),
    }
}

/// The AR.Drone emulator's own part: the navdata socket and its client, the video
/// listener and its viewer, and what the commands set.
pub struct Ardrone {
    nav_sock: UdpSocket,
    nav_client: Arc<Mutex<Option<SocketAddr>>>,
    video: TcpListener,
    viewer: Option<TcpStream>,
    flags: Arc<Flags>,
    sequence: u32,
}

// The trait's items, as every emulator writes them: only their values are its own.
impl Emulator for Ardrone {
    type Setup = ();
    const CAMERA: Option<CameraSpec> = Some(CAMERA);
    const WATCHDOG_S: f64 = 2.0;

    fn start(
        opts: &EmulatorOptions,
        _: (),
        sink: CommandSink,
        threads: &mut Threads,
    ) -> Result<Ardrone, EmulatorError> {
        let bind = |port| SocketAddr::new(opts.bind, port);
        let at_sock = bind_udp(bind(AT_PORT), "AT commands on")?;
        let nav_sock = bind_udp(bind(NAVDATA_PORT), "navdata on")?;
        let video = TcpListener::bind(bind(VIDEO_PORT)).map_err(|source| EmulatorError::Bind {
            what: "video on",
            addr: bind(VIDEO_PORT),
            source,
        })?;
        video.set_nonblocking(true)?;
        let flags = Arc::new(Flags::default());
        let (f, peers) = (flags.clone(), opts.peers.clone());
        let mut last_seq = 0u32;
        threads.datagrams(at_sock, 2048, move |datagram, from| {
            peers.heard(from);
            for cmd in at::parse(datagram) {
                let Ok((seq, cmd)) = cmd else { continue };
                if seq != 1 && seq <= last_seq {
                    continue;
                }
                last_seq = seq;
                if !sink.send(command(cmd, &f)) {
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        });
        let nav_client: Arc<Mutex<Option<SocketAddr>>> = Arc::default();
        let client = nav_client.clone();
        threads.datagrams(nav_sock.try_clone()?, 64, move |_, from| {
            *client.lock() = Some(from);
            ControlFlow::Continue(())
        });
        Ok(Ardrone {
            nav_sock,
            nav_client,
            video,
            viewer: None,
            flags,
            sequence: 0,
        })
    }

    fn tick(
        &mut self,
        drone: &mut Drone,
        frame: Option<EncodedFrame>,
    ) -> Result<(), EmulatorError> {
        if let Ok((s, _)) = self.video.accept() {
            let _ = s.set_nodelay(true);
            let _ = s.set_nonblocking(false);
            let _ = s.set_write_timeout(Some(Duration::from_millis(500)));
            self.viewer = Some(s);
        }
        if drone.silent() {
            return Ok(());
        }
        if let Some(f) = frame {
            self.send_video(&f);
        }
        if let Some(to) = *self.nav_client.lock() {
            self.sequence += 1;
            let packet = navdata::build(&packet_of(drone, &self.flags, self.sequence));
            let _ = self.nav_sock.send_to(&packet, to);
        }
        Ok(())
    }
}

impl Ardrone {
    /// Sends frame `f` PaVE-framed to the viewer, if one is connected (one whose
    /// write fails is let go).
    fn send_video(&mut self, f: &EncodedFrame) {
        let Some(s) = self.viewer.as_mut() else {
            return;
        };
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
            self.viewer = None;
        }
    }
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
    let (forward, right, psi) = body_motion(&t);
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
