//! The Tello link: SDK mode, commands with replies, timeouts and retries in one task;
//! `rc` at 20 Hz while flying and a keep-alive query when idle in another; the state
//! string and the video on their own sockets. All are tasks on the links' runtime,
//! ended when the link is dropped. Binds the Tello's client ports (8890, 11111), never
//! the drone's 8889, so `skyframe emulate` can run on the same machine.

use crate::drone::{FlightState, Frame, Stick, Telemetry};
use crate::link::net::{
    bind_udp, local_for, resolve, set_stick, Health, SharedHealth, Wake, WallClock,
};
use crate::link::runtime::{udp, LinkTasks};
use crate::link::video::{start_decoder, SharedSlot};
use crate::link::{Link, LinkError};
use crate::proto::tello::{rc, state, COMMAND_PORT, STATE_PORT, VIDEO_CHUNK, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

/// The drone's usual address.
pub const DEFAULT_HOST: &str = "192.168.10.1";
/// How often `rc` is sent while flying.
const RC_EVERY: Duration = Duration::from_millis(50);
/// A query this often when nothing else was sent (the Tello lands after 15 s of silence).
const KEEPALIVE: Duration = Duration::from_secs(5);

struct Shared {
    state: FlightState,
    stick: Stick,
    telemetry: Option<Telemetry>,
    last_error: Option<String>,
    last_sent: Instant,
}

/// A queued command: its text, how long to wait for the reply, how often to try.
struct Job {
    cmd: String,
    timeout: Duration,
    tries: u32,
}

impl Job {
    fn new(cmd: &str, timeout_s: f64, tries: u32) -> Job {
        Job {
            cmd: cmd.into(),
            timeout: Duration::from_secs_f64(timeout_s),
            tries,
        }
    }
}

/// A Tello over Wi-Fi.
pub struct TelloLink {
    peer: SocketAddr,
    wake: Wake,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    video: SharedSlot,
    jobs: mpsc::UnboundedSender<Job>,
    clock: WallClock,
    started: Instant,
    _tasks: LinkTasks,
}

impl TelloLink {
    /// Connects to `addr` (host or host:port of the command port): SDK mode, then video.
    pub fn connect(addr: &str) -> Result<TelloLink, LinkError> {
        let peer = resolve(addr, COMMAND_PORT)?;
        let tasks = LinkTasks::new()?;
        let bind = |port: u16, what: &str| {
            let at = local_for(&peer, port);
            bind_udp(at).and_then(|s| udp(&tasks, s)).map_err(|e| {
                LinkError::Setup(format!("cannot bind the Tello's {what} port {at}: {e}"))
            })
        };
        let cmd = bind(0, "command")?;
        let state_sock = bind(STATE_PORT, "state")?;
        let video_sock = bind(VIDEO_PORT, "video")?;
        tasks.block_on(cmd.connect(peer))?;
        let cmd = Arc::new(cmd);
        let shared = Arc::new(Mutex::new(Shared {
            state: FlightState::Landed,
            stick: Stick::HOVER,
            telemetry: None,
            last_error: None,
            last_sent: Instant::now(),
        }));
        let health: SharedHealth = Arc::new(Mutex::new(Health::default()));
        let started = Instant::now();
        let (jobs, queue) = mpsc::unbounded_channel();
        let wake = Wake::default();
        tasks.spawn(commands(cmd.clone(), queue, shared.clone(), health.clone()));
        tasks.spawn(sticks(cmd, shared.clone(), jobs.clone(), wake.clone()));
        tasks.spawn(states(
            state_sock,
            peer,
            shared.clone(),
            health.clone(),
            started,
        ));
        let (units, video) = start_decoder(&tasks, health.clone(), started);
        tasks.spawn(video_units(video_sock, peer, units, health.clone()));
        let link = TelloLink {
            peer,
            wake,
            shared,
            health,
            video,
            jobs,
            clock: WallClock::default(),
            started,
            _tasks: tasks,
        };
        link.queue(Job::new("command", 1.0, 5));
        link.queue(Job::new("streamon", 1.0, 5));
        Ok(link)
    }

    fn queue(&self, job: Job) {
        let _ = self.jobs.send(job);
    }
}

/// Sends one command and waits for its reply, trying `job.tries` times.
async fn ask(
    sock: &UdpSocket,
    job: &Job,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
) -> Option<String> {
    let mut buf = [0u8; 1024];
    for _ in 0..job.tries.max(1) {
        // Drop stale replies first.
        while sock.try_recv(&mut buf).is_ok() {}
        shared.lock().last_sent = Instant::now();
        let sent = Instant::now();
        if sock.send(job.cmd.as_bytes()).await.is_err() {
            health.lock().bad();
            tokio::time::sleep(Duration::from_millis(100)).await;
            continue;
        }
        let deadline = tokio::time::Instant::from_std(sent + job.timeout);
        loop {
            match tokio::time::timeout_at(deadline, sock.recv(&mut buf)).await {
                Ok(Ok(n)) => {
                    let mut h = health.lock();
                    h.good();
                    if job.timeout <= Duration::from_secs(2) {
                        h.rtt(sent.elapsed().as_secs_f64() * 1e3);
                    }
                    return Some(String::from_utf8_lossy(&buf[..n]).trim().to_string());
                }
                // Refused (nothing listens yet): keep waiting out this try.
                Ok(Err(_)) => tokio::time::sleep(Duration::from_millis(20)).await,
                Err(_) => break,
            }
        }
        health.lock().bad();
    }
    None
}

async fn commands(
    sock: Arc<UdpSocket>,
    mut queue: mpsc::UnboundedReceiver<Job>,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
) {
    while let Some(job) = queue.recv().await {
        let reply = ask(&sock, &job, &shared, &health).await;
        let mut s = shared.lock();
        let ok = reply
            .as_deref()
            .is_some_and(|r| r == "ok" || r.chars().all(|c| c.is_ascii_digit()));
        match (job.cmd.as_str(), ok) {
            ("takeoff", true) => s.state = FlightState::Flying,
            ("takeoff", false) => s.state = FlightState::Landed,
            ("land", true) | ("emergency", true) => s.state = FlightState::Landed,
            _ => {}
        }
        if !ok {
            s.last_error = Some(format!(
                "`{}`: {}",
                job.cmd,
                reply.unwrap_or_else(|| "no reply".into())
            ));
        }
    }
}

async fn sticks(
    sock: Arc<UdpSocket>,
    shared: Arc<Mutex<Shared>>,
    jobs: mpsc::UnboundedSender<Job>,
    wake: Wake,
) {
    loop {
        let (flying, stick, idle) = {
            let s = shared.lock();
            (
                s.state == FlightState::Flying,
                s.stick,
                s.last_sent.elapsed(),
            )
        };
        if flying {
            let _ = sock.send(rc(stick).as_bytes()).await;
            shared.lock().last_sent = Instant::now();
        } else if idle > KEEPALIVE {
            shared.lock().last_sent = Instant::now();
            let _ = jobs.send(Job::new("battery?", 1.0, 1));
        }
        wake.sleep(RC_EVERY).await;
    }
}

async fn states(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    started: Instant,
) {
    let mut buf = [0u8; 2048];
    loop {
        let Ok((n, from)) = sock.recv_from(&mut buf).await else {
            health.lock().bad();
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        if from.ip() != peer.ip() {
            health.lock().bad();
            continue;
        }
        let Ok(st) = state::parse(&buf[..n]) else {
            health.lock().bad();
            continue;
        };
        let yaw = crate::drone::heading_deg(st.yaw);
        let world = crate::drone::world_velocity(Vector2::new(st.vgx, st.vgy) / 100.0, yaw);
        let mut h = health.lock();
        h.telemetry();
        let mut s = shared.lock();
        s.telemetry = Some(Telemetry {
            t: started.elapsed().as_secs_f64(),
            state: s.state,
            altitude: st.h / 100.0,
            roll_deg: st.roll,
            pitch_deg: st.pitch,
            yaw_deg: yaw,
            velocity: [world.x, world.y, st.vgz / 100.0],
            battery: st.bat,
            position: None,
            gps: None,
            health: h.snapshot(),
        });
    }
}

/// Reassembles the video stream's frames (a datagram shorter than a full chunk ends one)
/// and hands each to the decoder.
async fn video_units(
    sock: UdpSocket,
    peer: SocketAddr,
    units: mpsc::Sender<Vec<u8>>,
    health: SharedHealth,
) {
    let mut buf = vec![0u8; 65536];
    let mut unit = Vec::new();
    loop {
        let Ok((n, from)) = sock.recv_from(&mut buf).await else {
            health.lock().bad();
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        if from.ip() != peer.ip() || n > VIDEO_CHUNK {
            health.lock().bad();
            continue;
        }
        unit.extend_from_slice(&buf[..n]);
        if unit.len() > 4 << 20 {
            // A frame that never ends: drop it.
            unit.clear();
            health.lock().bad();
            continue;
        }
        if n == VIDEO_CHUNK {
            continue;
        }
        if units.send(std::mem::take(&mut unit)).await.is_err() {
            return;
        }
    }
}

impl Link for TelloLink {
    fn describe(&self) -> String {
        format!("tello:{}", self.peer.ip())
    }

    fn takeoff(&mut self) -> Result<(), LinkError> {
        let mut s = self.shared.lock();
        if s.telemetry.is_none() {
            return Err(LinkError::Refused("no state from the Tello yet".into()));
        }
        if s.state != FlightState::Landed {
            return Err(LinkError::Refused(format!(
                "cannot take off while {:?}",
                s.state
            )));
        }
        s.state = FlightState::TakingOff;
        s.stick = Stick::HOVER;
        drop(s);
        self.queue(Job::new("takeoff", 20.0, 1));
        Ok(())
    }

    fn land(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.state = FlightState::Landing;
            s.stick = Stick::HOVER;
        }
        self.queue(Job::new("land", 20.0, 1));
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.state = FlightState::Emergency;
            s.stick = Stick::HOVER;
        }
        self.queue(Job::new("emergency", 1.0, 3));
        Ok(())
    }

    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        set_stick(&mut self.shared.lock().stick, stick, &self.wake);
        Ok(())
    }

    fn telemetry(&mut self) -> Option<Telemetry> {
        let health = self.health.lock().snapshot();
        let s = self.shared.lock();
        let mut t = s.telemetry?;
        t.state = s.state;
        t.health = health;
        Some(t)
    }

    fn frame(&mut self) -> Option<Frame> {
        self.video.lock().take()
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

    fn take_note(&mut self) -> Option<crate::link::LinkNote> {
        self.shared
            .lock()
            .last_error
            .take()
            .map(crate::link::LinkNote::Error)
    }
}
