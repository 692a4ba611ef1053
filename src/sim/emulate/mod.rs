//! Protocol emulators: the simulator served over real sockets the way each drone speaks,
//! video H.264-encoded and sent the way that drone sends it (`skyframe emulate`).
//! They bind loopback unless told otherwise; all run the one serve loop of `serve`.

pub mod ardrone;
pub mod drone;
pub mod mavlink;
pub mod serve;
pub mod tello;

use crate::link::video::VideoError;
use crate::link::LinkError;
use crate::proto::mavlink::Autopilot;
use crate::sim::faults::FaultPlan;
use crate::sim::scene::Scene;
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Instant;

/// The protocols an emulator speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Protocol {
    /// Parrot AR.Drone 2.0: UDP 5556 and 5554, TCP 5555.
    Ardrone,
    /// DJI/Ryze Tello: UDP 8889 (state to 8890, video to 11111 of the client).
    Tello,
    /// A MAVLink vehicle with ArduPilot's modes (SITL-like: sends to UDP 14550).
    Mavlink,
    /// A MAVLink vehicle with PX4's modes.
    MavlinkPx4,
}

/// Why an emulator could not start, or stopped.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    /// A port could not be bound.
    #[error("cannot bind {what} {addr}: {source}")]
    Bind {
        /// What the port is for.
        what: &'static str,
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// A socket failed while serving, or signals could not be watched.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The simulated drone could not be built or stepped.
    #[error("the simulated drone: {0}")]
    Drone(#[from] LinkError),
    /// The video encoder failed.
    #[error("{0}")]
    Video(#[from] VideoError),
    /// The MAVLink connection could not be made.
    #[error("MAVLink: {0}")]
    Mavlink(String),
}

impl Protocol {
    /// Serves `opts` until `stop`; `ready` is told once the sockets are bound.
    pub fn serve(
        self,
        opts: &EmulatorOptions,
        stop: Arc<AtomicBool>,
        ready: Option<mpsc::Sender<()>>,
    ) -> Result<(), EmulatorError> {
        match self {
            Protocol::Ardrone => serve::serve::<ardrone::Ardrone>(opts, (), stop, ready),
            Protocol::Tello => serve::serve::<tello::Tello>(opts, (), stop, ready),
            Protocol::Mavlink => {
                serve::serve::<mavlink::Vehicle>(opts, Autopilot::ArduPilot, stop, ready)
            }
            Protocol::MavlinkPx4 => {
                serve::serve::<mavlink::Vehicle>(opts, Autopilot::Px4, stop, ready)
            }
        }
    }

    /// The drone, as the operator calls it.
    pub fn describe(self) -> &'static str {
        match self {
            Protocol::Ardrone => "a Parrot AR.Drone 2.0",
            Protocol::Tello => "a DJI/Ryze Tello",
            Protocol::Mavlink => "a MAVLink vehicle with ArduPilot's modes",
            Protocol::MavlinkPx4 => "a MAVLink vehicle with PX4's modes",
        }
    }

    /// What the emulator listens on, for the operator.
    pub fn ports(self) -> &'static str {
        match self {
            Protocol::Ardrone => "AT commands UDP 5556, navdata UDP 5554, video TCP 5555",
            Protocol::Tello => {
                "commands UDP 8889; state to the client's UDP 8890, video to its 11111"
            }
            Protocol::Mavlink | Protocol::MavlinkPx4 => {
                "MAVLink to the GCS port (UDP 14550) of the bind address, H.264 over RTP to its UDP 5600"
            }
        }
    }
}

/// What to serve.
#[derive(Debug, Clone)]
pub struct EmulatorOptions {
    /// The address to bind (and, for MAVLink, to send to).
    pub bind: IpAddr,
    /// The scene.
    pub scene: Scene,
    /// The simulator's seed.
    pub seed: u64,
    /// Where to note every frame sent (for latency figures), if anywhere.
    pub frame_log: Option<FrameLog>,
    /// Where to note every command as its socket thread reads it, if anywhere.
    pub command_log: Option<CommandLog>,
    /// Injected faults (`link-silence`, `battery-drain`).
    pub faults: FaultPlan,
    /// The ground station's UDP port a MAVLink emulator sends to (14550).
    pub gcs_port: u16,
    /// The UDP port a MAVLink emulator sends its video to (5600).
    pub video_port: u16,
    /// A MAVLink emulator's signing key at start (`None`: unsigned until a ground
    /// station sends SETUP_SIGNING).
    pub signing_key: Option<crate::proto::mavlink_signing::SigningKey>,
    /// Whether a MAVLink emulator carries a MAVLink camera (component 100) beside its
    /// autopilot (`--no-camera`: none, as most hobby vehicles).
    pub mavlink_camera: bool,
    /// Told when a ground station first speaks, and whenever one speaks from another
    /// address.
    pub peers: PeerNotice,
    /// A MAVLink emulator's gimbal: how fast it turns, degrees a second (`None`: no
    /// gimbal, `--no-gimbal`).
    pub gimbal_rate_deg_s: Option<f64>,
}

/// Tells whoever listens (`skyframe emulate` prints it) the address a ground station
/// speaks from, once when it first speaks and again when that address changes.
#[derive(Debug, Clone, Default)]
pub struct PeerNotice {
    tx: Option<mpsc::Sender<SocketAddr>>,
    last: Arc<parking_lot::Mutex<Option<SocketAddr>>>,
}

impl PeerNotice {
    /// A notice that sends each new address into `tx`.
    pub fn to(tx: mpsc::Sender<SocketAddr>) -> PeerNotice {
        PeerNotice {
            tx: Some(tx),
            last: Arc::default(),
        }
    }

    /// A ground station spoke from `from`.
    pub fn heard(&self, from: SocketAddr) {
        let mut last = self.last.lock();
        if *last != Some(from) {
            *last = Some(from);
            if let Some(tx) = &self.tx {
                let _ = tx.send(from);
            }
        }
    }
}

impl EmulatorOptions {
    /// Loopback, `scene`, `seed`, no logs and no faults.
    pub fn loopback(scene: Scene, seed: u64) -> EmulatorOptions {
        EmulatorOptions {
            bind: IpAddr::V4(std::net::Ipv4Addr::LOCALHOST),
            scene,
            seed,
            frame_log: None,
            command_log: None,
            faults: FaultPlan::default(),
            gcs_port: crate::proto::mavlink::GCS_PORT,
            video_port: crate::proto::mavlink::VIDEO_PORT,
            signing_key: None,
            mavlink_camera: true,
            peers: PeerNotice::default(),
            gimbal_rate_deg_s: Some(mavlink::gimbal::DEFAULT_RATE_DEG_S),
        }
    }
}

/// A shared list of commands with the moment each was read off the socket.
pub type CommandLog = Arc<parking_lot::Mutex<Vec<(Instant, Command)>>>;

/// Where a socket thread hands the commands it read: to the drone, and to the log.
#[derive(Clone)]
pub struct CommandSink {
    tx: mpsc::Sender<Command>,
    log: Option<CommandLog>,
}

impl CommandSink {
    /// A sink into `tx`, noting each command in `log` if given.
    pub fn new(tx: mpsc::Sender<Command>, log: Option<CommandLog>) -> CommandSink {
        CommandSink { tx, log }
    }

    /// Hands one command on; false once the drone has stopped listening.
    pub fn send(&self, c: Command) -> bool {
        if let Some(log) = &self.log {
            log.lock().push((Instant::now(), c.clone()));
        }
        self.tx.send(c).is_ok()
    }
}

/// When one frame was taken and sent.
#[derive(Debug, Clone, Copy)]
pub struct FrameStamp {
    /// Running number from 1.
    pub index: u64,
    /// When the simulator rendered it.
    pub taken: Instant,
    /// When it had gone to the socket.
    pub sent: Instant,
    /// A key frame.
    pub key: bool,
    /// Where the drone really was when it was taken (for tests of what the station
    /// believes against where the drone went).
    pub pose: crate::drone::Pose,
}

/// A shared list of frame stamps.
pub type FrameLog = Arc<parking_lot::Mutex<Vec<FrameStamp>>>;

/// A command from the ground station, as an emulator's socket thread read it.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Fly this stick.
    Stick(crate::drone::Stick),
    /// Take off.
    TakeOff,
    /// Land.
    Land,
    /// Cut the motors.
    Emergency,
    /// Anything else that shows the ground station is there.
    KeepAlive,
}

/// A stop flag that SIGINT and SIGTERM raise (for `skyframe emulate`).
pub fn stop_on_signals() -> Result<Arc<AtomicBool>, EmulatorError> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, stop.clone())?;
    }
    Ok(stop)
}
