//! The MAVLink link. `--addr 127.0.0.1` (or any host) listens on UDP 14550 of the
//! matching local interface, as a ground station does, and answers whoever sends; a
//! connection string (`udpin:0.0.0.0:14550`, `udpout:HOST:PORT`, `tcpout:HOST:PORT`,
//! `serial:PORT:BAUD`) is used as given. Video is H.264 over RTP on UDP 5600.

use super::vehicle::{Heard, Vehicle};
use crate::config::profiles::Rates;
use crate::drone::{FlightState, Frame, Stick, Telemetry};
use crate::link::net::{
    bind_udp, local_for, resolve, set_stick, wake_pair, Health, SharedHealth, Wake, WakeWait,
    WallClock,
};
use crate::link::video::{FrameSlot, H264Decoder};
use crate::link::{Link, LinkError};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::{velocity_mask, Autopilot, FORCE_DISARM, GCS_PORT, VIDEO_PORT};
use crate::proto::rtp::Depacketizer;
use mavlink::{Connectable, MavConnection, MavHeader, UdpConfig, UdpMode};
use parking_lot::Mutex;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

/// The usual connection: listen on UDP 14550 on every interface.
pub const DEFAULT_ADDR: &str = "udpin:0.0.0.0:14550";
/// How often velocity setpoints are sent (at least 5 Hz; ArduCopter stops after 3 s).
const SETPOINT_EVERY: Duration = Duration::from_millis(100);
/// How long a command waits for its COMMAND_ACK, and how often it is tried.
const ACK_WAIT: Duration = Duration::from_millis(1500);
const ACK_TRIES: u32 = 3;
/// Hover height asked for at take-off, m.
const TAKEOFF_ALT: f32 = 1.5;

type Conn = Arc<mavlink::Connection<MavMessage>>;

struct Shared {
    vehicle: Vehicle,
    want: FlightState,
    stick: Stick,
    video: FrameSlot,
    last_error: Option<String>,
}

/// A PX4 or ArduPilot vehicle.
pub struct MavlinkLink {
    name: String,
    wake: Wake,
    conn: Conn,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    jobs: mpsc::Sender<Job>,
    stop: Arc<AtomicBool>,
    clock: WallClock,
    started: Instant,
}

enum Job {
    TakeOff,
    Land,
    Emergency,
}

fn header() -> MavHeader {
    MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    }
}

fn open(addr: &str) -> Result<(Conn, IpAddr, String), LinkError> {
    let setup = |e: std::io::Error| LinkError::Setup(format!("MAVLink {addr}: {e}"));
    let timeout = Duration::from_millis(200);
    let (mode, rest) = match addr.split_once(':') {
        Some(("udpin", r)) => (Some(UdpMode::Udpin), r.to_string()),
        Some(("udpout", r)) => (Some(UdpMode::Udpout), r.to_string()),
        Some((scheme, _))
            if ["tcpin", "tcpout", "serial", "udpbcast", "file"].contains(&scheme) =>
        {
            let conn = mavlink::connect::<MavMessage>(addr).map_err(setup)?;
            return Ok((Arc::new(conn), IpAddr::from([0, 0, 0, 0]), addr.to_string()));
        }
        // A host or host:port: listen for it on the ground station port.
        _ => {
            let peer = resolve(addr, GCS_PORT)?;
            let local = local_for(&peer, peer.port());
            (Some(UdpMode::Udpin), local.to_string())
        }
    };
    let at: SocketAddr = resolve(&rest, GCS_PORT)?;
    let sock = match mode {
        Some(UdpMode::Udpout) => {
            let s = UdpSocket::bind(local_for(&at, 0)).map_err(setup)?;
            s.connect(at).map_err(setup)?;
            s
        }
        _ => bind_udp(at).map_err(|e| {
            LinkError::Setup(format!(
                "cannot listen for MAVLink on UDP {at}: {e} (is another ground station running?)"
            ))
        })?,
    };
    let mode = mode.unwrap_or(UdpMode::Udpin);
    let cfg = UdpConfig::from_socket(sock, mode)
        .map_err(setup)?
        .read_timeout(timeout);
    let conn = cfg.connect::<MavMessage>().map_err(setup)?;
    let shown = match mode {
        UdpMode::Udpout => format!("udpout:{at}"),
        _ => format!("udpin:{at}"),
    };
    Ok((Arc::new(conn), at.ip(), shown))
}

impl MavlinkLink {
    /// Connects (see the module's words on `addr`); `rates` turn sticks into velocities.
    pub fn connect(addr: &str, rates: Rates) -> Result<MavlinkLink, LinkError> {
        let (conn, ip, name) = open(addr)?;
        let video = bind_udp(SocketAddr::new(
            if ip.is_loopback() {
                ip
            } else {
                IpAddr::from([0, 0, 0, 0])
            },
            VIDEO_PORT,
        ))
        .map_err(|e| LinkError::Setup(format!("cannot bind video on UDP {VIDEO_PORT}: {e}")))?;
        video.set_read_timeout(Some(Duration::from_millis(200)))?;
        let shared = Arc::new(Mutex::new(Shared {
            vehicle: Vehicle::default(),
            want: FlightState::Landed,
            stick: Stick::HOVER,
            video: FrameSlot::default(),
            last_error: None,
        }));
        let health: SharedHealth = Arc::new(Mutex::new(Health::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let started = Instant::now();
        let (jobs, rx) = mpsc::channel();
        let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(name.into())
                .spawn(f)
                .map(|_| ())
        };
        {
            let (c, sh, he, st) = (conn.clone(), shared.clone(), health.clone(), stop.clone());
            spawn(
                "mavlink-recv",
                Box::new(move || recv_loop(&c, &sh, &he, &st)),
            )?;
        }
        let (wake, wait) = wake_pair();
        {
            let (c, sh, st) = (conn.clone(), shared.clone(), stop.clone());
            spawn(
                "mavlink-send",
                Box::new(move || send_loop(&c, &sh, &st, rates, &wait)),
            )?;
        }
        {
            let (c, sh, he, st) = (conn.clone(), shared.clone(), health.clone(), stop.clone());
            spawn(
                "mavlink-commands",
                Box::new(move || command_loop(&c, rx, &sh, &he, &st)),
            )?;
        }
        {
            let (sh, he, st) = (shared.clone(), health.clone(), stop.clone());
            spawn(
                "mavlink-video",
                Box::new(move || video_loop(video, &sh, &he, &st, started)),
            )?;
        }
        Ok(MavlinkLink {
            name,
            wake,
            conn,
            shared,
            health,
            jobs,
            stop,
            clock: WallClock::default(),
            started,
        })
    }
}

impl Drop for MavlinkLink {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

fn recv_loop(conn: &Conn, shared: &Mutex<Shared>, health: &Mutex<Health>, stop: &AtomicBool) {
    while !stop.load(Ordering::SeqCst) {
        let (h, msg) = match conn.recv() {
            Ok(m) => m,
            Err(mavlink::error::MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(_) => {
                health.lock().bad();
                continue;
            }
        };
        let from = (h.system_id as u8, h.component_id);
        let heard = shared.lock().vehicle.hear(from, msg);
        let telemetry = match heard {
            Heard::Foreign => {
                // Another system on the link: not ours.
                health.lock().bad();
                continue;
            }
            Heard::Telemetry => true,
            Heard::Other => false,
        };
        let mut he = health.lock();
        if telemetry {
            he.telemetry();
        } else {
            he.good();
        }
    }
}

fn send_loop(
    conn: &Conn,
    shared: &Mutex<Shared>,
    stop: &AtomicBool,
    rates: Rates,
    wait: &WakeWait,
) {
    let mut last_heartbeat = Instant::now() - Duration::from_secs(2);
    while !stop.load(Ordering::SeqCst) {
        if last_heartbeat.elapsed() >= Duration::from_secs(1) {
            last_heartbeat = Instant::now();
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_GCS,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            let _ = conn.send(&header(), &hb);
        }
        let (target, stick, armed) = {
            let s = shared.lock();
            (s.vehicle.target, s.stick, s.vehicle.armed)
        };
        if let (Some((sys, comp)), true) = (target, armed) {
            // BODY_NED (8): what protocols.md names and both autopilots take, though the
            // definitions now prefer BODY_FRD.
            #[allow(deprecated)]
            let frame = MavFrame::MAV_FRAME_BODY_NED;
            let sp =
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
                    vx: (stick.pitch * rates.speed_m_s) as f32,
                    vy: (stick.roll * rates.speed_m_s) as f32,
                    vz: (-stick.throttle * rates.climb_m_s) as f32,
                    yaw_rate: (stick.yaw * rates.yaw_rate_deg_s).to_radians() as f32,
                    type_mask: velocity_mask(),
                    target_system: sys,
                    target_component: comp,
                    coordinate_frame: frame,
                    ..Default::default()
                });
            let _ = conn.send(&header(), &sp);
        }
        wait.sleep(SETPOINT_EVERY);
    }
}

/// Why a command did not go through.
#[derive(Debug, thiserror::Error)]
enum CommandError {
    /// No heartbeat has named the vehicle yet.
    #[error("no heartbeat from the vehicle yet")]
    NoVehicle,
    /// The vehicle answered no.
    #[error("{cmd:?} refused: {result:?}")]
    Refused {
        /// The command.
        cmd: MavCmd,
        /// Its answer.
        result: MavResult,
    },
    /// No answer came.
    #[error("{0:?}: no COMMAND_ACK after {ACK_TRIES} tries")]
    NoAck(MavCmd),
}

/// Sends a command and waits for its acknowledgement; the result, or why none came.
fn command(
    conn: &Conn,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    cmd: MavCmd,
    p: [f32; 7],
) -> Result<(), CommandError> {
    let Some((sys, comp)) = shared.lock().vehicle.target else {
        return Err(CommandError::NoVehicle);
    };
    for attempt in 0..ACK_TRIES {
        shared.lock().vehicle.acks.retain(|(c, _)| *c != cmd);
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command: cmd,
            target_system: sys,
            target_component: comp,
            confirmation: attempt as u8,
        });
        let sent = Instant::now();
        if conn.send(&header(), &msg).is_err() {
            continue;
        }
        while sent.elapsed() < ACK_WAIT {
            let ack = {
                let s = shared.lock();
                s.vehicle.acks.iter().find(|(c, _)| *c == cmd).map(|a| a.1)
            };
            if let Some(result) = ack {
                health.lock().rtt(sent.elapsed().as_secs_f64() * 1e3);
                return if result == MavResult::MAV_RESULT_ACCEPTED {
                    Ok(())
                } else {
                    Err(CommandError::Refused { cmd, result })
                };
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    Err(CommandError::NoAck(cmd))
}

fn command_loop(
    conn: &Conn,
    jobs: mpsc::Receiver<Job>,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
) {
    while !stop.load(Ordering::SeqCst) {
        let Ok(job) = jobs.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        let ap = shared
            .lock()
            .vehicle
            .autopilot
            .unwrap_or(Autopilot::ArduPilot);
        let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
        let result = match job {
            Job::TakeOff => command(
                conn,
                shared,
                health,
                MavCmd::MAV_CMD_DO_SET_MODE,
                [custom, ap.velocity_mode() as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
            )
            .and_then(|_| {
                command(
                    conn,
                    shared,
                    health,
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                )
            })
            .and_then(|_| {
                command(
                    conn,
                    shared,
                    health,
                    MavCmd::MAV_CMD_NAV_TAKEOFF,
                    [0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, TAKEOFF_ALT],
                )
            }),
            Job::Land => command(
                conn,
                shared,
                health,
                MavCmd::MAV_CMD_NAV_LAND,
                [0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0],
            ),
            Job::Emergency => command(
                conn,
                shared,
                health,
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [0.0, FORCE_DISARM, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
        };
        if let Err(e) = result {
            let mut s = shared.lock();
            if matches!(job, Job::TakeOff) {
                s.want = FlightState::Landed;
            }
            s.last_error = Some(e.to_string());
        }
    }
}

fn video_loop(
    sock: UdpSocket,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
    started: Instant,
) {
    let Ok(mut decoder) = H264Decoder::new() else {
        return;
    };
    let mut rtp = Depacketizer::new();
    let mut buf = vec![0u8; 65536];
    let mut dropped = 0;
    while !stop.load(Ordering::SeqCst) {
        let Ok(n) = sock.recv(&mut buf) else {
            continue;
        };
        let unit = rtp.push(&buf[..n]);
        if rtp.dropped > dropped {
            dropped = rtp.dropped;
            health.lock().bad();
        }
        let Some(unit) = unit else { continue };
        decoder.decode_into(&unit, health, |img| {
            shared
                .lock()
                .video
                .put(img, started.elapsed().as_secs_f64())
        });
    }
}

fn flight_state(s: &Shared) -> FlightState {
    let v = &s.vehicle;
    match (s.want, v.landed) {
        (FlightState::Emergency, Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND)) => {
            FlightState::Landed
        }
        (FlightState::Emergency, _) => FlightState::Emergency,
        (_, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)) => {
            if s.want == FlightState::Landing {
                FlightState::Landing
            } else {
                FlightState::Flying
            }
        }
        (_, Some(MavLandedState::MAV_LANDED_STATE_TAKEOFF)) => FlightState::TakingOff,
        (_, Some(MavLandedState::MAV_LANDED_STATE_LANDING)) => FlightState::Landing,
        (FlightState::TakingOff, _) => FlightState::TakingOff,
        _ => FlightState::Landed,
    }
}

impl Link for MavlinkLink {
    fn describe(&self) -> String {
        format!("mavlink:{}", self.name)
    }

    fn takeoff(&mut self) -> Result<(), LinkError> {
        let mut s = self.shared.lock();
        if s.vehicle.target.is_none() {
            return Err(LinkError::Refused(
                "no heartbeat from the vehicle yet".into(),
            ));
        }
        let st = flight_state(&s);
        if st != FlightState::Landed {
            return Err(LinkError::Refused(format!("cannot take off while {st:?}")));
        }
        s.want = FlightState::TakingOff;
        s.stick = Stick::HOVER;
        drop(s);
        let _ = self.jobs.send(Job::TakeOff);
        Ok(())
    }

    fn land(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.want = FlightState::Landing;
            s.stick = Stick::HOVER;
        }
        let _ = self.jobs.send(Job::Land);
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.want = FlightState::Emergency;
            s.stick = Stick::HOVER;
        }
        let _ = self.jobs.send(Job::Emergency);
        Ok(())
    }

    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        set_stick(&mut self.shared.lock().stick, stick, &self.wake);
        Ok(())
    }

    fn telemetry(&mut self) -> Option<Telemetry> {
        let health = self.health.lock().snapshot();
        let mut s = self.shared.lock();
        let state = flight_state(&s);
        if matches!(
            (s.want, state),
            (FlightState::TakingOff, FlightState::Flying)
                | (FlightState::Landing, FlightState::Landed)
        ) {
            s.want = state;
        }
        s.vehicle
            .telemetry(self.started.elapsed().as_secs_f64(), state, health)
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
        self.shared.lock().vehicle.target.is_some()
    }

    fn take_error(&mut self) -> Option<String> {
        self.shared.lock().last_error.take()
    }
}

impl MavlinkLink {
    /// The connection (for tests that speak to the vehicle directly).
    pub fn connection(&self) -> &Conn {
        &self.conn
    }
}
