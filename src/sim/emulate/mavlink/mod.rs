//! The MAVLink vehicle emulator, as SITL behaves: it sends to the ground station's UDP
//! port (14550) on its address and answers whoever talks back, as PX4 or ArduCopter
//! would (`controller`): heartbeats and telemetry streams on the wall clock, the
//! parameter protocol, commands answered with COMMAND_ACK, OFFBOARD and GUIDED rules,
//! and MAVLink 2 signing (a key at start, or set by SETUP_SIGNING: then only messages
//! signed with it are taken, the rest dropped and counted, and all it sends is signed).
//! Video goes as H.264 over RTP to UDP 5600. Beside the autopilot (component 1) a
//! camera (component 100, `camera`) takes stills at its own resolution and serves them
//! over MAVLink FTP, and a gimbal (`gimbal`: its manager on the autopilot, its device
//! component 154) points the camera, unless started without them.

pub mod camera;
mod controller;
pub mod gimbal;
mod modes;
mod params;
mod streams;

pub use controller::{Controller, Limits, Out};
pub use gimbal::Gimbal;
pub use modes::Mode;

use super::drone::{Drone, EncodedFrame};
use super::serve::{Emulator, Threads};
use super::{CommandSink, EmulatorError, EmulatorOptions};
use crate::drone::{CameraSpec, FlightState, Telemetry};
use crate::proto::mavlink::common::MavMessage;
use crate::proto::mavlink::Autopilot;
use crate::proto::mavlink_camera::CAMERA_COMPONENT;
use crate::proto::mavlink_signing::{key_from_setup, parse, Signer, Verdict};
use crate::proto::rtp::Packetizer;
use mavlink::{Connectable, MavConnection, MavHeader, UdpConfig, UdpMode};
use parking_lot::Mutex;
use std::net::{SocketAddr, UdpSocket};
use std::ops::ControlFlow;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

type Conn = Arc<mavlink::Connection<MavMessage>>;

/// How often the stream thread looks for telemetry that is due.
const STREAM_POLL: Duration = Duration::from_millis(5);

/// What the threads share.
struct Shared {
    ctl: Controller,
    /// The camera component, unless the vehicle has none.
    camera: Option<camera::Camera>,
    tel: Telemetry,
    silent: bool,
    /// Signing, once a key is set (at start, or by SETUP_SIGNING).
    signer: Option<Arc<Signer>>,
    /// Messages dropped for their signature.
    rejected: u64,
    /// The gimbal manager and its device (none with `--no-gimbal`).
    gimbal: Option<Gimbal>,
    /// An injected `gimbal-silence`: the device neither reports nor turns.
    gimbal_silent: bool,
}

/// The autopilot's component id.
const AUTOPILOT: u8 = 1;

/// Sends `m` as the autopilot, signed when signing is on.
fn send(conn: &Conn, signer: Option<&Signer>, m: &MavMessage) {
    send_as(conn, signer, AUTOPILOT, m)
}

/// Sends `m` as `component` of the vehicle, signed when signing is on.
fn send_as(conn: &Conn, signer: Option<&Signer>, component: u8, m: &MavMessage) {
    let _ = match signer {
        Some(sg) => sg.sign_then((1, component), m, |raw| conn.send_raw(raw)),
        None => conn.send(&header(component), m),
    };
}

/// The next message the ground station sent that passes the signature check, if
/// signing is on, with its sender (system, component); a dropped one is counted.
/// `None` on a read timeout.
fn next_message(conn: &Conn, shared: &Mutex<Shared>) -> Option<((u8, u8), MavMessage)> {
    let signer = shared.lock().signer.clone();
    let Some(signer) = signer else {
        return conn.recv().ok().map(|(h, m)| {
            (
                (u8::try_from(h.system_id).unwrap_or(u8::MAX), h.component_id),
                m,
            )
        });
    };
    let raw = conn.recv_raw().ok()?;
    if signer.check(&raw) != Verdict::Good {
        let mut s = shared.lock();
        s.rejected += 1;
        if s.rejected == 1 || s.rejected.is_multiple_of(50) {
            tracing::warn!(
                rejected = s.rejected,
                "MAVLink: unsigned or badly signed message dropped"
            );
        }
        return None;
    }
    parse(&raw)
}

fn header(component: u8) -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: component,
        sequence: 0,
    }
}

fn idle_telemetry() -> Telemetry {
    Telemetry {
        t: 0.0,
        state: FlightState::Landed,
        altitude: 0.0,
        roll_deg: 0.0,
        pitch_deg: 0.0,
        yaw_deg: 0.0,
        velocity: [0.0; 3],
        battery: 100.0,
        position: Some([0.0; 3]),
        gps: None,
        vehicle: None,
        health: Default::default(),
    }
}

/// Takes one message from the ground station: SETUP_SIGNING sets the key, the rest go
/// to the controller, whose answers are sent and whose commands go to the drone
/// (breaks once the drone has stopped listening).
fn receive(
    conn: &Conn,
    (from, msg): (&(u8, u8), &MavMessage),
    shared: &Mutex<Shared>,
    now: f64,
    sink: &CommandSink,
) -> ControlFlow<()> {
    if let MavMessage::SETUP_SIGNING(setup) = msg {
        // Over an unsigned link, or signed with the key in force.
        let key = key_from_setup(setup);
        tracing::info!(
            on = key.is_some(),
            "MAVLink signing set up by the ground station"
        );
        shared.lock().signer = key.map(|k| Arc::new(Signer::new(&k, 0)));
        return ControlFlow::Continue(());
    }
    if camera::Camera::addressed(msg) {
        // The camera's, if there is one; nobody else answers for it.
        let (answers, signer) = {
            let mut s = shared.lock();
            let ms = (now * 1000.0) as u32;
            let answers = s
                .camera
                .as_mut()
                .map(|c| c.handle(msg, *from, ms, now))
                .unwrap_or_default();
            (answers, s.signer.clone())
        };
        for m in answers {
            send_as(conn, signer.as_deref(), CAMERA_COMPONENT, &m);
        }
        return ControlFlow::Continue(());
    }
    let gimbal = {
        let mut s = shared.lock();
        let signer = s.signer.clone();
        s.gimbal
            .as_mut()
            .and_then(|g| g.handle(*from, msg, now))
            .map(|outs| (outs, signer))
    };
    if let Some((outs, signer)) = gimbal {
        // The gimbal manager's or its device's.
        for (component, m) in outs {
            send_as(conn, signer.as_deref(), component, &m);
        }
        return ControlFlow::Continue(());
    }
    let (outs, signer) = {
        let mut s = shared.lock();
        let tel = s.tel;
        let outs = s.ctl.handle(msg, now, &tel);
        (outs, s.signer.clone())
    };
    for o in outs {
        match o {
            Out::Send(m) => send(conn, signer.as_deref(), &m),
            Out::Drone(c) => {
                if !sink.send(c) {
                    return ControlFlow::Break(());
                }
            }
        }
    }
    ControlFlow::Continue(())
}

/// Sends the telemetry that is due, the autopilot's first, then the gimbal's and the
/// camera's heartbeat (none while the link is silent).
fn stream(conn: &Conn, shared: &Mutex<Shared>, now: f64) {
    let (due, camera, signer) = {
        let mut s = shared.lock();
        let tel = s.tel;
        let mut due: Vec<(u8, MavMessage)> = s
            .ctl
            .stream(now, &tel)
            .into_iter()
            .map(|m| (AUTOPILOT, m))
            .collect();
        let device_dead = s.gimbal_silent;
        if let Some(g) = s.gimbal.as_mut() {
            due.extend(
                g.stream(now)
                    .into_iter()
                    .filter(|(by, _)| !(device_dead && *by == gimbal::DEVICE)),
            );
        }
        let camera = s.camera.as_mut().and_then(|c| c.heartbeat(now));
        if s.silent {
            (Vec::new(), None, s.signer.clone())
        } else {
            (due, camera, s.signer.clone())
        }
    };
    for (component, m) in due {
        send_as(conn, signer.as_deref(), component, &m);
    }
    if let Some(m) = camera {
        send_as(conn, signer.as_deref(), CAMERA_COMPONENT, &m);
    }
}

/// The MAVLink emulator's own part: the connection to the ground station, the
/// autopilot the threads share, and the video's socket.
pub struct Vehicle {
    conn: Conn,
    shared: Arc<Mutex<Shared>>,
    started: Instant,
    video: UdpSocket,
    video_to: SocketAddr,
    rtp: Packetizer,
    /// Where stills go to be developed.
    darkroom: mpsc::Sender<Shot>,
    /// When the gimbal last turned.
    last_tick: Instant,
}

/// A still ordered: what to draw, and the vehicle as it was.
struct Shot {
    order: camera::Order,
    still: Option<crate::sim::link::Still>,
    taken: camera::Taken,
}

// The trait's items, as every emulator writes them: only their values are its own.
impl Emulator for Vehicle {
    /// The firmware it speaks as.
    type Setup = Autopilot;
    const CAMERA: Option<CameraSpec> = None;
    const WATCHDOG_S: f64 = 3.0;

    fn start(
        opts: &EmulatorOptions,
        autopilot: Autopilot,
        sink: CommandSink,
        threads: &mut Threads,
    ) -> Result<Vehicle, EmulatorError> {
        let gcs = SocketAddr::new(opts.bind, opts.gcs_port);
        let conn = connect(opts, gcs)?;
        let air = crate::config::settings::Airframe::default();
        let limits = Limits {
            speed_m_s: air.top_speed(),
            climb_m_s: air.max_climb,
            yaw_rate_deg_s: air.max_yaw_rate_deg,
        };
        let shared = Arc::new(Mutex::new(Shared {
            ctl: Controller::new(autopilot, limits, HOME),
            camera: opts
                .mavlink_camera
                .then(|| camera::Camera::new(opts.scene.camera)),
            tel: idle_telemetry(),
            silent: false,
            signer: opts
                .signing_key
                .as_ref()
                .map(|k| Arc::new(Signer::new(k, 0))),
            rejected: 0,
            gimbal: opts
                .gimbal_rate_deg_s
                .map(|rate| Gimbal::new(-opts.scene.camera.tilt_deg, rate)),
            gimbal_silent: false,
        }));
        let started = Instant::now();
        let (c, s, peers) = (conn.clone(), shared.clone(), opts.peers.clone());
        threads.repeat(move || {
            let Some((from, msg)) = next_message(&c, &s) else {
                return ControlFlow::Continue(());
            };
            // The socket is connected to the ground station's port: only it is heard.
            peers.heard(gcs);
            receive(
                &c,
                (&from, &msg),
                &s,
                started.elapsed().as_secs_f64(),
                &sink,
            )
        });
        let (tx, rx) = mpsc::channel::<Shot>();
        let (c, s) = (conn.clone(), shared.clone());
        threads.repeat(move || {
            if let Ok(shot) = rx.recv_timeout(super::serve::READ_TIMEOUT) {
                develop(&c, &s, shot);
            }
            ControlFlow::Continue(())
        });
        let (c, s) = (conn.clone(), shared.clone());
        threads.repeat(move || {
            stream(&c, &s, started.elapsed().as_secs_f64());
            std::thread::sleep(STREAM_POLL);
            ControlFlow::Continue(())
        });
        Ok(Vehicle {
            conn,
            shared,
            started,
            video: UdpSocket::bind(SocketAddr::new(opts.bind, 0))?,
            video_to: SocketAddr::new(opts.bind, opts.video_port),
            rtp: Packetizer::new(0x5eed_0001),
            darkroom: tx,
            last_tick: Instant::now(),
        })
    }

    fn tick(
        &mut self,
        drone: &mut Drone,
        frame: Option<EncodedFrame>,
    ) -> Result<(), EmulatorError> {
        let tel = drone.telemetry();
        let silent = drone.silent();
        let pilot = drone.pilot_hold_due();
        let (outs, signer, orders) = {
            let mut s = self.shared.lock();
            s.tel = tel;
            s.silent = silent;
            s.gimbal_silent = drone.gimbal_silent();
            let dt = self.last_tick.elapsed().as_secs_f64();
            self.last_tick = Instant::now();
            let turning = !s.gimbal_silent;
            if let Some(g) = s.gimbal.as_mut() {
                if turning {
                    g.step(dt);
                }
                // The stabilised camera looks where the gimbal points: its video, its
                // stills and what it says of them.
                let tilt = -g.pitch_deg();
                drone.tilt_camera(tilt);
                if let Some(c) = s.camera.as_mut() {
                    c.point(tilt);
                }
            }
            let orders = s
                .camera
                .as_mut()
                .map(|c| c.take_orders())
                .unwrap_or_default();
            let mut outs = s.ctl.tick(self.started.elapsed().as_secs_f64(), &tel);
            if pilot {
                outs.extend(s.ctl.pilot_hold());
            }
            (outs, s.signer.clone(), orders)
        };
        self.shoot(drone, tel, orders);
        for o in outs {
            match o {
                Out::Send(m) if !silent => send(&self.conn, signer.as_deref(), &m),
                Out::Send(_) => {}
                Out::Drone(c) => drone.apply(c),
            }
        }
        if let Some(f) = frame.filter(|_| !silent) {
            let ts = (f.t_ms as u64 * 90) as u32;
            for p in self.rtp.packetize(&f.h264, ts) {
                let _ = self.video.send_to(&p, self.video_to);
            }
        }
        Ok(())
    }
}

impl Vehicle {
    /// Hands each capture ordered to the darkroom with the newest frame's view at the
    /// camera's resolution, and the vehicle as it is now.
    fn shoot(&self, drone: &Drone, tel: Telemetry, orders: Vec<camera::Order>) {
        let size = self.shared.lock().camera.as_ref().map(|c| c.still_size());
        let Some((w, h)) = size else { return };
        for order in orders {
            let taken = camera::Taken {
                time_boot_ms: self.started.elapsed().as_millis() as u32,
                time_utc_us: std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.as_micros() as u64),
                tel,
            };
            let still = drone.still(w, h);
            let _ = self.darkroom.send(Shot {
                order,
                still,
                taken,
            });
        }
    }
}

/// Draws and encodes one still, files it with the camera and says
/// CAMERA_IMAGE_CAPTURED.
fn develop(conn: &Conn, shared: &Mutex<Shared>, shot: Shot) {
    let jpeg = match &shot.still {
        Some(still) => camera::still::develop(still),
        None => Err(camera::still::StillError::NoFrame),
    };
    let (told, signer, silent) = {
        let mut s = shared.lock();
        let told = s
            .camera
            .as_mut()
            .map(|c| c.developed(shot.order, &shot.taken, jpeg));
        (told, s.signer.clone(), s.silent)
    };
    if let Some(m) = told.filter(|_| !silent) {
        send_as(conn, signer.as_deref(), CAMERA_COMPONENT, &m);
    }
}

/// The MAVLink connection to the ground station's port `gcs`, from an ephemeral port
/// of the bind address.
fn connect(opts: &EmulatorOptions, gcs: SocketAddr) -> Result<Conn, EmulatorError> {
    let addr = SocketAddr::new(opts.bind, 0);
    let sock = UdpSocket::bind(addr).map_err(|source| EmulatorError::Bind {
        what: "MAVLink on",
        addr,
        source,
    })?;
    sock.connect(gcs)?;
    let mavlink = |e: std::io::Error| EmulatorError::Mavlink(e.to_string());
    Ok(Arc::new(
        UdpConfig::from_socket(sock, UdpMode::Udpout)
            .map_err(mavlink)?
            .read_timeout(super::serve::READ_TIMEOUT)
            .connect::<MavMessage>()
            .map_err(mavlink)?,
    ))
}

/// Where the emulated vehicle's take-off point is: PX4 SITL's default home (Zürich).
pub const HOME: crate::drone::GeoFix = crate::drone::GeoFix {
    lat_deg: 47.397_742,
    lon_deg: 8.545_594,
    alt_m: 488.0,
};

/// The fix of a point (east, north, up) m from `HOME`, on a sphere of the WGS 84
/// equatorial radius (metres of error over a flight volume's few tens of metres).
pub(crate) fn geo_of(p: [f64; 3]) -> crate::drone::GeoFix {
    const R: f64 = 6_378_137.0;
    let lat = HOME.lat_deg + (p[1] / R).to_degrees();
    let lon = HOME.lon_deg + (p[0] / (R * HOME.lat_deg.to_radians().cos())).to_degrees();
    crate::drone::GeoFix {
        lat_deg: lat,
        lon_deg: lon,
        alt_m: HOME.alt_m + p[2],
    }
}
