//! The MAVLink link. `--addr 127.0.0.1` (or any host) listens on UDP 14550 of the
//! matching local interface, as a ground station does, locks onto the first vehicle it
//! hears (`peer`) and answers only it; a connection string (`udpin:0.0.0.0:14550`,
//! `udpout:HOST:PORT`, `tcpout:HOST:PORT`, `tcpin:HOST:PORT`) is used as given; `serial:` is
//! refused with how to bridge a radio to UDP (the crate's serial transport is not built). Video
//! is H.264 over RTP on UDP 5600. Receiving, the heartbeat and setpoint stream,
//! commands with their acknowledgements, and the video are tasks on the links'
//! runtime, ended when the link is dropped.

use super::inbound::Inbound;
use super::transport::Transport;
use super::vehicle::STATION;
use crate::config::profiles::Rates;
use crate::drone::{FlightState, LinkHealth, Telemetry};
use crate::link::net::{bind_udp, local_for, resolve, Health, SharedHealth, Wake};
use crate::link::net_link::{DroneProtocol, Kit, NetLink, Order};
use crate::link::runtime::{udp, LinkTasks};
use crate::link::{LinkError, LinkNote};
use crate::proto::mavlink::common::MavType;
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::{
    command_long, velocity_mask, Autopilot, FORCE_DISARM, GCS_PORT, VIDEO_PORT,
};
use crate::proto::mavlink_signing::SigningKey;
use crate::proto::rtp::Depacketizer;
use mavlink::{MavHeader, UdpMode};
use parking_lot::Mutex;
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// The usual connection: listen on UDP 14550 on every interface.
pub(crate) const DEFAULT_ADDR: &str = "udpin:0.0.0.0:14550";
/// How often velocity setpoints are sent (at least 5 Hz; ArduCopter stops after 3 s).
const SETPOINT_EVERY: Duration = Duration::from_millis(100);
/// How often the ground station's own heartbeat goes out.
const HEARTBEAT_EVERY: Duration = Duration::from_secs(1);
/// How long a command waits for its COMMAND_ACK, and how often it is tried.
const ACK_WAIT: Duration = Duration::from_millis(1500);
const ACK_TRIES: u32 = 3;
/// Hover height asked for at take-off, m above home.
const TAKEOFF_ALT: f32 = 1.5;
/// How long PX4's take-off may take before the climb is given up on.
const TAKEOFF_WAIT: Duration = Duration::from_secs(20);
/// Setpoints streamed before OFFBOARD is asked for: PX4 takes it only after more than a
/// second of them.
const STREAM_BEFORE_OFFBOARD: Duration = Duration::from_millis(1300);
/// How long an accepted OFFBOARD may take to show in the vehicle's heartbeat (1 Hz).
const OFFBOARD_CONFIRM: Duration = Duration::from_millis(2500);

pub(super) type Conn = Arc<Transport>;

/// The MAVLink vehicle's own part of what the link's tasks and the link share.
pub struct State {
    /// Who the vehicle is, its signature, and what it said.
    pub(super) inbound: Inbound,
    want: FlightState,
    /// Whether the vehicle is in the mode that flies our setpoints because we asked.
    in_control: bool,
    /// Since when setpoints have streamed without a break.
    stream_since: Option<Instant>,
    /// Held from signing a message to sending it, so that signed messages leave in the
    /// order of their timestamps (a vehicle drops an older one as a replay). The stream
    /// and command tasks both send, on a multi-threaded runtime.
    send_order: Arc<tokio::sync::Mutex<()>>,
    /// Whether the take-off job has ended (so the vehicle in the air is flying, in our
    /// hands or its own).
    takeoff_done: bool,
    /// The camera task's side: its mailbox, its triggers, the stills come.
    pub(super) camera: super::camera::CameraState,
    /// Pointing the vehicle's gimbal.
    gimbal: super::gimbal_control::GimbalControl,
}

pub(super) type Shared = crate::link::net_link::Shared<State>;

/// Where the vehicle was heard (None before it was).
fn vehicle_addr(shared: &Mutex<Shared>) -> Option<SocketAddr> {
    shared.lock().inbound.peer.vehicle().map(|v| v.addr)
}

/// Sends `msg` to the vehicle, signed once signing is on.
pub(super) async fn send(conn: &Conn, shared: &Mutex<Shared>, msg: &MavMessage) -> bool {
    let order = shared.lock().send_order.clone();
    let _turn = order.lock().await;
    let (raw, to) = {
        let s = shared.lock();
        (
            s.inbound.signing.outgoing(msg),
            s.inbound.peer.vehicle().map(|v| v.addr),
        )
    };
    match raw {
        Some(raw) => conn.send_raw(&raw, to).await,
        None => conn.send(header(), msg, to).await,
    }
}

/// With a key: gives it to a vehicle whose heartbeat came unsigned, and ends the grace.
async fn set_up_signing(conn: &Conn, shared: &Mutex<Shared>) {
    let setup = {
        let mut s = shared.lock();
        let target = s.inbound.vehicle.target;
        s.inbound.signing.setup_due(target)
    };
    if let Some(m) = setup {
        tracing::info!("MAVLink signing: key sent to the vehicle with SETUP_SIGNING");
        // In the clear: the vehicle has no key yet.
        let _ = conn.send(header(), &m, vehicle_addr(shared)).await;
        shared.lock().inbound.signing.start_signing();
    }
}

impl State {
    /// Whether the vehicle's heartbeat names the mode that takes velocity setpoints.
    fn in_velocity_mode(&self) -> bool {
        let v = &self.inbound.vehicle;
        v.autopilot
            .is_some_and(|ap| ap.is_velocity_mode(v.custom_mode))
    }
}

/// The MAVLink vehicle's own part of the link: how the status bar names it, and the
/// queue of take-offs, landings and motor cuts for its command task.
pub struct Mavlink {
    name: String,
    jobs: mpsc::UnboundedSender<Order>,
}

/// A PX4 or ArduPilot vehicle.
pub type MavlinkLink = NetLink<Mavlink>;

fn header() -> MavHeader {
    MavHeader {
        system_id: STATION.0 as u32,
        component_id: STATION.1,
        sequence: 0,
    }
}

/// Why `serial:` is refused: the `mavlink` crate is built without its serial transport,
/// so a telemetry radio is reached through a bridge to UDP.
fn serial_refused(addr: &str) -> String {
    format!(
        "MAVLink {addr}: this build opens no serial port; bridge the radio to UDP (for \
         example `mavlink-routerd -e 127.0.0.1:14550 /dev/ttyUSB0:57600`, or `mavproxy.py \
         --master=/dev/ttyUSB0 --baudrate 57600 --out=udp:127.0.0.1:14550`) and give \
         --addr udpin:127.0.0.1:14550"
    )
}

/// The socket (or connection string) `addr` names, and how to show it.
enum Endpoint {
    Udp(UdpSocket, UdpMode, SocketAddr),
    Other,
}

fn endpoint(addr: &str) -> Result<Endpoint, LinkError> {
    let setup = |e: std::io::Error| LinkError::Setup(format!("MAVLink {addr}: {e}"));
    let (mode, rest) = match addr.split_once(':') {
        Some(("udpin", r)) => (UdpMode::Udpin, r.to_string()),
        Some(("udpout", r)) => (UdpMode::Udpout, r.to_string()),
        Some(("serial", _)) => return Err(LinkError::Setup(serial_refused(addr))),
        Some((scheme, _)) if ["tcpin", "tcpout", "udpbcast", "file"].contains(&scheme) => {
            return Ok(Endpoint::Other);
        }
        // A host or host:port: listen for it on the ground station port.
        _ => {
            let peer = resolve(addr, GCS_PORT)?;
            let local = local_for(&peer, peer.port());
            (UdpMode::Udpin, local.to_string())
        }
    };
    let at: SocketAddr = resolve(&rest, GCS_PORT)?;
    let sock = match mode {
        UdpMode::Udpout => {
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
    Ok(Endpoint::Udp(sock, mode, at))
}

/// Opens the connection on the runtime: the transport, the vehicle's IP (unspecified
/// when unknown) and the name the status bar shows.
fn open(tasks: &LinkTasks, addr: &str) -> Result<(Conn, IpAddr, String), LinkError> {
    let setup = |e: std::io::Error| LinkError::Setup(format!("MAVLink {addr}: {e}"));
    match endpoint(addr)? {
        Endpoint::Other => {
            let conn = tasks
                .block_on(mavlink::connect_async::<MavMessage>(addr))
                .map_err(setup)?;
            Ok((
                Arc::new(Transport::Stream(Arc::new(conn))),
                IpAddr::from([0, 0, 0, 0]),
                addr.to_string(),
            ))
        }
        Endpoint::Udp(sock, mode, at) => {
            let (fixed, shown) = match mode {
                UdpMode::Udpout => (Some(at), format!("udpout:{at}")),
                _ => (None, format!("udpin:{at}")),
            };
            let sock = udp(tasks, sock).map_err(setup)?;
            let transport = Transport::Udp {
                sock,
                fixed,
                sequence: Default::default(),
            };
            Ok((Arc::new(transport), at.ip(), shown))
        }
    }
}

impl MavlinkLink {
    /// Connects (see the module's words on `addr`); `rates` turn sticks into velocities.
    /// With a `signing` key every message is signed and only the vehicle's signed ones
    /// are taken (`SigningState`).
    pub fn connect(
        addr: &str,
        rates: Rates,
        signing: Option<SigningKey>,
    ) -> Result<MavlinkLink, LinkError> {
        let (kit, units) = Kit::new()?;
        let tasks = &kit.tasks;
        let (conn, ip, name) = open(tasks, addr)?;
        let video_at = SocketAddr::new(
            if ip.is_loopback() {
                ip
            } else {
                IpAddr::from([0, 0, 0, 0])
            },
            VIDEO_PORT,
        );
        let video_sock = bind_udp(video_at)
            .and_then(|s| udp(tasks, s))
            .map_err(|e| LinkError::Setup(format!("cannot bind video on UDP {VIDEO_PORT}: {e}")))?;
        let mut shared = Shared::new(State {
            inbound: Inbound::new(signing.clone()),
            want: FlightState::Landed,
            in_control: false,
            takeoff_done: false,
            stream_since: None,
            send_order: Default::default(),
            camera: Default::default(),
            gimbal: Default::default(),
        });
        if signing.is_none() {
            shared.note(LinkNote::Warning(UNSIGNED_WARNING.into()));
        }
        let shared = Arc::new(Mutex::new(shared));
        let health = kit.health.clone();
        let (jobs, queue) = mpsc::unbounded_channel();
        tasks.spawn(receive(conn.clone(), shared.clone(), health.clone()));
        tasks.spawn(stream(
            conn.clone(),
            shared.clone(),
            rates,
            kit.wake.clone(),
        ));
        let conn_for_camera = conn.clone();
        tasks.spawn(commands(conn, queue, shared.clone(), health.clone()));
        tasks.spawn(video_in(video_sock, units, health));
        super::camera::spawn(tasks, conn_for_camera, shared.clone());
        Ok(kit.link(Mavlink { name, jobs }, shared))
    }
}

/// What the event log says when a MAVLink vehicle has no signing key.
const UNSIGNED_WARNING: &str = "MAVLink without signing: anyone on this network can send this vehicle commands or forge its telemetry. Set link.signing_key in the profile (profiles/mavlink-px4.toml shows how; docs/safety.md says what it protects)";

async fn receive(conn: Conn, shared: Arc<Mutex<Shared>>, health: SharedHealth) {
    let mut buf = vec![0u8; 65536];
    loop {
        let Some(d) = conn.recv(&mut buf).await else {
            // Refused or reset (nothing at the far end yet): wait a little.
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        let mut s = shared.lock();
        let c = s.inbound.take(d.from, &d.frames, d.junk, Instant::now());
        let mut he = health.lock();
        (0..c.telemetry).for_each(|_| he.telemetry());
        (0..c.other).for_each(|_| he.good());
        (0..c.malformed).for_each(|_| he.bad());
        (0..c.foreign).for_each(|_| he.foreign());
        drop(he);
        for n in std::mem::take(&mut s.inbound.notes) {
            s.note(n);
        }
        take_texts(&mut s);
        watch_control(&mut s);
        let mail = std::mem::take(&mut s.inbound.vehicle.camera_mail);
        s.camera.post(mail);
    }
}

/// Moves the vehicle's STATUSTEXTs to the log, and its warnings and worse (denials,
/// failsafes) to the notes for the event log.
fn take_texts(s: &mut Shared) {
    for (severity, text) in std::mem::take(&mut s.inbound.vehicle.texts) {
        tracing::info!(?severity, "vehicle: {text}");
        if (severity as u8) <= MavSeverity::MAV_SEVERITY_WARNING as u8 {
            s.note(LinkNote::Error(format!("vehicle: {text}")));
        }
    }
}

/// Notices the vehicle leaving OFFBOARD or GUIDED on its own while flying for us: the
/// flight core is told once, and the mode is not asked for again.
fn watch_control(s: &mut Shared) {
    let now_in = s.in_velocity_mode();
    if now_in && matches!(s.want, FlightState::Flying | FlightState::TakingOff) {
        s.in_control = true;
    }
    if s.in_control && !now_in {
        s.in_control = false;
        if matches!(s.want, FlightState::Flying | FlightState::TakingOff) {
            let v = &s.inbound.vehicle;
            let mode = v
                .autopilot
                .map(|ap| ap.mode_name(v.custom_mode))
                .unwrap_or_default();
            s.note(LinkNote::ControlLost(format!(
                "it left the setpoint mode for {mode}; land, or take control on its own radio"
            )));
        }
    }
}

/// The ground station's heartbeat at 1 Hz, and the velocity setpoint at 10 Hz while the
/// vehicle is armed or taking off (at once when the core sends a hover).
async fn stream(conn: Conn, shared: Arc<Mutex<Shared>>, rates: Rates, wake: Wake) {
    let mut last_heartbeat: Option<Instant> = None;
    loop {
        set_up_signing(&conn, &shared).await;
        if last_heartbeat.is_none_or(|t| t.elapsed() >= HEARTBEAT_EVERY) {
            last_heartbeat = Some(Instant::now());
            let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_GCS,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            });
            send(&conn, &shared, &hb).await;
            ask_for_the_gimbal_manager(&conn, &shared).await;
        }
        point_the_gimbal(&conn, &shared).await;
        let (target, stick, streaming) = {
            let mut s = shared.lock();
            // While armed, and from the start of a take-off (PX4 wants the stream
            // running before OFFBOARD).
            let on = s.inbound.vehicle.armed || s.want == FlightState::TakingOff;
            if !on {
                s.stream_since = None;
            } else if s.stream_since.is_none() && s.inbound.vehicle.target.is_some() {
                s.stream_since = Some(Instant::now());
            }
            (s.inbound.vehicle.target, s.stick, on)
        };
        if let (Some((sys, comp)), true) = (target, streaming) {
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
            send(&conn, &shared, &sp).await;
        }
        wake.sleep(SETPOINT_EVERY).await;
    }
}

/// Once a gimbal device is heard, asks the autopilot (a few times, once a heartbeat)
/// for its gimbal manager's information: the gimbal's range, and that it is there.
async fn ask_for_the_gimbal_manager(conn: &Conn, shared: &Mutex<Shared>) {
    let target = {
        let mut s = shared.lock();
        let due = s.inbound.vehicle.components.manager_request_due();
        s.inbound.vehicle.target.filter(|_| due)
    };
    if let Some((sys, comp)) = target {
        let ask = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            param1: <GIMBAL_MANAGER_INFORMATION_DATA as mavlink::MessageData>::ID as f32,
            target_system: sys,
            target_component: comp,
            ..Default::default()
        });
        send(conn, shared, &ask).await;
    }
}

/// Sends what pointing the gimbal needs now (`gimbal_control`).
async fn point_the_gimbal(conn: &Conn, shared: &Mutex<Shared>) {
    use super::gimbal_control::Said;
    let msg = {
        let mut s = shared.lock();
        let Some(target) = s.inbound.vehicle.target else {
            return;
        };
        let report = s.inbound.vehicle.components.gimbal(STATION);
        let (msg, said) = s.gimbal.due(target, STATION, report, Instant::now());
        match said {
            Some(Said::Started(p)) => {
                tracing::info!("gimbal: streaming GIMBAL_MANAGER_SET_PITCHYAW, pitch {p:.1}")
            }
            Some(Said::Stopped) => tracing::info!(
                "gimbal: stopped streaming GIMBAL_MANAGER_SET_PITCHYAW (the flight core no longer points it)"
            ),
            None => {}
        }
        msg
    };
    if let Some(m) = msg {
        if matches!(m, MavMessage::COMMAND_LONG(_)) {
            tracing::info!("gimbal: MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE for the station");
        }
        send(conn, shared, &m).await;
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
    #[error("{0:?}: no COMMAND_ACK after {1} tries")]
    NoAck(MavCmd, u32),
    /// The vehicle took a command but did not get where it leads.
    #[error("{0}")]
    Stalled(String),
}

/// Sends a command and waits for its acknowledgement, trying at most `tries` times
/// (`ACK_TRIES` as a rule); the result, or why none came.
async fn command(
    conn: &Conn,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    cmd: MavCmd,
    p: [f32; 7],
    tries: u32,
) -> Result<(), CommandError> {
    let Some((sys, comp)) = shared.lock().inbound.vehicle.target else {
        return Err(CommandError::NoVehicle);
    };
    tracing::info!(?cmd, ?p, "command to the vehicle");
    for attempt in 0..tries {
        shared
            .lock()
            .inbound
            .vehicle
            .acks
            .retain(|(c, _)| *c != cmd);
        let msg = command_long(cmd, p, (sys, comp), attempt as u8);
        let sent = Instant::now();
        if !send(conn, shared, &msg).await {
            continue;
        }
        while sent.elapsed() < ACK_WAIT {
            let ack = {
                let s = shared.lock();
                s.inbound
                    .vehicle
                    .acks
                    .iter()
                    .find(|(c, _)| *c == cmd)
                    .map(|a| a.1)
            };
            if let Some(result) = ack {
                health.lock().rtt(sent.elapsed().as_secs_f64() * 1e3);
                return if result == MavResult::MAV_RESULT_ACCEPTED {
                    Ok(())
                } else {
                    Err(CommandError::Refused { cmd, result })
                };
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }
    Err(CommandError::NoAck(cmd, tries))
}

/// Waits until `done` holds of the shared state, for at most `limit`.
async fn wait_until(
    shared: &Mutex<Shared>,
    limit: Duration,
    done: impl Fn(&Shared) -> bool,
) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if done(&shared.lock()) {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    done(&shared.lock())
}

/// Why a take-off did not reach the setpoint mode.
fn stalled(what: &str) -> CommandError {
    CommandError::Stalled(what.to_string())
}

/// Takes off the way each firmware wants it, one job at a time; a failure goes to the
/// event log.
/// - ArduPilot: GUIDED, arm, NAV_TAKEOFF to `TAKEOFF_ALT` (relative); setpoints are
///   flown in GUIDED straight away.
/// - PX4: arm, NAV_TAKEOFF (its AUTO.TAKEOFF, to `TAKEOFF_ALT` above home AMSL), wait
///   for the climb to end in Hold, then OFFBOARD once our setpoints have streamed for a
///   while (they stream whenever the vehicle is armed): PX4 refuses OFFBOARD without.
async fn take_off(
    conn: &Conn,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    ap: Autopilot,
) -> Result<(), CommandError> {
    let run = |cmd, p| command(conn, shared, health, cmd, p, ACK_TRIES);
    let velocity_mode = ap.set_mode_command(ap.velocity_mode());
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    match ap {
        Autopilot::ArduPilot => {
            run(MavCmd::MAV_CMD_DO_SET_MODE, velocity_mode).await?;
            run(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm).await?;
            let up = [0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, TAKEOFF_ALT];
            run(MavCmd::MAV_CMD_NAV_TAKEOFF, up).await
        }
        Autopilot::Px4 => {
            run(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, arm).await?;
            // PX4 reads param 7 as AMSL; NaN (no home yet) means its MIS_TAKEOFF_ALT.
            let amsl = shared
                .lock()
                .inbound
                .vehicle
                .home
                .map_or(f32::NAN, |h| h.alt_m as f32 + TAKEOFF_ALT);
            let up = [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, amsl];
            run(MavCmd::MAV_CMD_NAV_TAKEOFF, up).await?;
            let climbed = wait_until(shared, TAKEOFF_WAIT, |s| {
                s.want != FlightState::TakingOff
                    || (s.inbound.vehicle.landed == Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)
                        && !ap.is_takeoff_mode(s.inbound.vehicle.custom_mode))
            })
            .await;
            if shared.lock().want != FlightState::TakingOff {
                return Err(stalled("take-off overtaken by a landing"));
            }
            if !climbed {
                return Err(stalled("the take-off climb did not end"));
            }
            let streamed = |s: &Shared| {
                s.stream_since
                    .is_some_and(|t| t.elapsed() >= STREAM_BEFORE_OFFBOARD)
            };
            if !wait_until(shared, 2 * STREAM_BEFORE_OFFBOARD, streamed).await {
                return Err(stalled("the setpoint stream did not start"));
            }
            run(MavCmd::MAV_CMD_DO_SET_MODE, velocity_mode).await?;
            // Accepted; the heartbeat tells whether it stayed (a pilot may switch away).
            if !wait_until(shared, OFFBOARD_CONFIRM, |s: &Shared| s.in_velocity_mode()).await {
                let s = shared.lock();
                let mode = ap.mode_name(s.inbound.vehicle.custom_mode);
                return Err(stalled(&format!(
                    "the vehicle did not stay in OFFBOARD (it is in {mode})"
                )));
            }
            Ok(())
        }
    }
}

/// Lands: NAV_LAND, and where a vehicle does not answer it (MAVSDK's own server does
/// not) or does not support it, its LAND mode.
async fn land(
    conn: &Conn,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    ap: Autopilot,
) -> Result<(), CommandError> {
    let here = [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, 0.0];
    match command(conn, shared, health, MavCmd::MAV_CMD_NAV_LAND, here, 1).await {
        Err(CommandError::NoAck(..))
        | Err(CommandError::Refused {
            result: MavResult::MAV_RESULT_UNSUPPORTED,
            ..
        }) => {
            let mode = ap.set_mode_command(ap.land_mode());
            command(
                conn,
                shared,
                health,
                MavCmd::MAV_CMD_DO_SET_MODE,
                mode,
                ACK_TRIES,
            )
            .await
        }
        other => other,
    }
}

/// Takes off, lands or cuts the motors, one job at a time; a failure goes to the event
/// log.
async fn commands(
    conn: Conn,
    mut queue: mpsc::UnboundedReceiver<Order>,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
) {
    while let Some(job) = queue.recv().await {
        let ap = shared
            .lock()
            .inbound
            .vehicle
            .autopilot
            .unwrap_or(Autopilot::ArduPilot);
        let run = |cmd, p| command(&conn, &shared, &health, cmd, p, ACK_TRIES);
        let result = match job {
            Order::TakeOff => take_off(&conn, &shared, &health, ap).await,
            Order::Land => land(&conn, &shared, &health, ap).await,
            Order::Emergency => {
                run(
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    [0.0, FORCE_DISARM, 0.0, 0.0, 0.0, 0.0, 0.0],
                )
                .await
            }
        };
        let mut s = shared.lock();
        if job == Order::TakeOff {
            s.takeoff_done = true;
        }
        if let Err(e) = result {
            let in_air = s
                .inbound
                .vehicle
                .landed
                .is_some_and(|l| l != MavLandedState::MAV_LANDED_STATE_ON_GROUND);
            if job == Order::TakeOff && s.want == FlightState::TakingOff && in_air {
                // Up, but not flying our setpoints: the vehicle holds on its own; the
                // operator lands it (or its pilot takes it), and the mode is not
                // asked for again.
                s.note(LinkNote::ControlLost(e.to_string()));
            } else {
                if job == Order::TakeOff && s.want == FlightState::TakingOff {
                    s.want = FlightState::Landed;
                }
                s.note(LinkNote::Error(e.to_string()));
            }
        }
    }
}

async fn video_in(sock: tokio::net::UdpSocket, units: mpsc::Sender<Vec<u8>>, health: SharedHealth) {
    let mut rtp = Depacketizer::new();
    let mut buf = vec![0u8; 65536];
    let mut dropped = 0;
    loop {
        let Ok(n) = sock.recv(&mut buf).await else {
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        let unit = rtp.push(&buf[..n]);
        if rtp.dropped > dropped {
            dropped = rtp.dropped;
            health.lock().bad();
        }
        let Some(unit) = unit else { continue };
        if units.send(unit).await.is_err() {
            return;
        }
    }
}

fn flight_state(s: &Shared) -> FlightState {
    let v = &s.inbound.vehicle;
    match (s.want, v.landed) {
        (FlightState::Emergency, Some(MavLandedState::MAV_LANDED_STATE_ON_GROUND)) => {
            FlightState::Landed
        }
        (FlightState::Emergency, _) => FlightState::Emergency,
        (FlightState::Landing, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)) => {
            FlightState::Landing
        }
        // In the air but not yet flying our setpoints (PX4 still climbing in its
        // take-off mode, or in Hold before OFFBOARD): still taking off, until the
        // take-off job has ended one way or the other.
        (FlightState::TakingOff, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR))
            if !s.in_velocity_mode() && !s.takeoff_done =>
        {
            FlightState::TakingOff
        }
        // Disarmed in the air: its motors were cut (by its own failsafe or someone
        // else); it is falling.
        (_, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)) if !v.armed => FlightState::Emergency,
        (_, Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)) => FlightState::Flying,
        (_, Some(MavLandedState::MAV_LANDED_STATE_TAKEOFF)) => FlightState::TakingOff,
        (_, Some(MavLandedState::MAV_LANDED_STATE_LANDING)) => FlightState::Landing,
        (FlightState::TakingOff, _) => FlightState::TakingOff,
        _ => FlightState::Landed,
    }
}

impl DroneProtocol for Mavlink {
    type State = State;

    fn describe(&self) -> String {
        format!("mavlink:{}", self.name)
    }

    fn accept(&self, s: &mut Shared, order: Order) -> Result<(), LinkError> {
        s.want = match order {
            Order::TakeOff => {
                if s.inbound.vehicle.target.is_none() {
                    return Err(LinkError::Refused(
                        "no heartbeat from the vehicle yet".into(),
                    ));
                }
                let st = flight_state(s);
                if st != FlightState::Landed {
                    return Err(LinkError::Refused(format!("cannot take off while {st:?}")));
                }
                s.takeoff_done = false;
                s.in_control = false;
                FlightState::TakingOff
            }
            Order::Land => FlightState::Landing,
            Order::Emergency => FlightState::Emergency,
        };
        Ok(())
    }

    fn dispatch(&self, order: Order) {
        let _ = self.jobs.send(order);
    }

    fn telemetry(s: &mut Shared, now: f64, health: LinkHealth) -> Option<Telemetry> {
        let state = flight_state(s);
        if matches!(
            (s.want, state),
            (FlightState::TakingOff, FlightState::Flying)
                | (FlightState::Landing, FlightState::Landed)
        ) {
            s.want = state;
        }
        s.inbound.vehicle.telemetry(now, state, health)
    }

    fn heard(s: &State) -> bool {
        s.inbound.vehicle.target.is_some()
    }

    fn trigger_still(&self, s: &mut Shared) -> Result<Option<u32>, LinkError> {
        if s.inbound.vehicle.components.camera.is_none() {
            return Ok(None);
        }
        s.camera.trigger().map(Some)
    }

    fn take_still(s: &mut Shared) -> Option<crate::drone::StillResult> {
        s.camera.results.pop_front()
    }

    fn point_gimbal(s: &mut Shared, pitch_deg: f64) -> Result<(), LinkError> {
        let report = s.inbound.vehicle.components.gimbal(STATION);
        s.gimbal
            .point(pitch_deg, report, Instant::now())
            .map(|_| ())
            .map_err(|e| LinkError::Refused(e.to_string()))
    }
}
