//! The Tello link: SDK mode, commands with replies, timeouts and retries in one task;
//! `rc` at 20 Hz while flying and a keep-alive query when idle in another; the state
//! string and the video on their own sockets. All are tasks on the links' runtime,
//! ended when the link is dropped. Binds the Tello's client ports (8890, 11111), never
//! the drone's 8889, so `skyframe emulate` can run on the same machine. The flight
//! state is read from the drone's own readings (`flight`), a state string that is not
//! whole or not believable is dropped and counted, and while the drone is silent
//! `command` is sent again each second, so a Tello that restarted is back in SDK mode
//! (and its video back on) as soon as it answers.

use super::flight::{Change, FlightWatch};
use crate::drone::{FlightState, LinkHealth, Telemetry};
use crate::link::net::{bind_udp, local_for, recv_from_host, resolve, Health, SharedHealth, Wake};
use crate::link::net_link::{DroneProtocol, Kit, NetLink, Order};
use crate::link::runtime::udp;
use crate::link::{LinkError, LinkNote};
use crate::proto::tello::state::{self, TelloState};
use crate::proto::tello::{rc, COMMAND_PORT, STATE_PORT, VIDEO_CHUNK, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

/// The drone's usual address.
pub(crate) const DEFAULT_HOST: &str = "192.168.10.1";
/// How often `rc` is sent while flying.
const RC_EVERY: Duration = Duration::from_millis(50);
/// A query this often when nothing else was sent (the Tello lands after 15 s of silence).
const KEEPALIVE: Duration = Duration::from_secs(5);
/// Silent this long, s, and `command` is sent again (once a second) until it answers.
const REENTER_AFTER_S: f64 = 1.0;
/// Dropped state strings are told at most this often.
const DROPS_TOLD_EVERY: Duration = Duration::from_secs(5);

/// The Tello's own part of what its tasks and the link share.
pub struct State {
    flight: FlightWatch,
    telemetry: Option<Telemetry>,
    /// The newest state string that was believed.
    last_state: Option<TelloState>,
    last_sent: Instant,
    /// When `command` was last sent because the drone was silent.
    reentered_at: Option<Instant>,
    /// State strings dropped, and when (and at what count) that was last told.
    dropped: u64,
    told: Option<(Instant, u64)>,
}

type Shared = crate::link::net_link::Shared<State>;

impl Shared {
    /// Counts a dropped state string, and tells why now and then.
    fn drop_state(&mut self, why: &state::StateError) {
        self.dropped += 1;
        let due = self
            .told
            .is_none_or(|(at, n)| self.dropped > n && at.elapsed() >= DROPS_TOLD_EVERY);
        if due {
            self.told = Some((Instant::now(), self.dropped));
            tracing::warn!(dropped = self.dropped, "Tello state dropped: {why}");
            self.note(LinkNote::Warning(format!(
                "Tello state dropped ({} so far): {why}",
                self.dropped
            )));
        }
    }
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

/// The Tello's own part of the link: its address and the command queue.
pub struct Tello {
    peer: SocketAddr,
    jobs: mpsc::UnboundedSender<Job>,
}

/// A Tello over Wi-Fi.
pub type TelloLink = NetLink<Tello>;

impl TelloLink {
    /// Connects to `addr` (host or host:port of the command port): SDK mode, then video.
    pub fn connect(addr: &str) -> Result<TelloLink, LinkError> {
        let peer = resolve(addr, COMMAND_PORT)?;
        let (kit, units) = Kit::new()?;
        let bind = |port: u16, what: &str| {
            let at = local_for(&peer, port);
            bind_udp(at).and_then(|s| udp(&kit.tasks, s)).map_err(|e| {
                LinkError::Setup(format!("cannot bind the Tello's {what} port {at}: {e}"))
            })
        };
        let cmd = bind(0, "command")?;
        let state_sock = bind(STATE_PORT, "state")?;
        let video_sock = bind(VIDEO_PORT, "video")?;
        kit.tasks.block_on(cmd.connect(peer))?;
        let cmd = Arc::new(cmd);
        let shared = Arc::new(Mutex::new(Shared::new(State {
            flight: FlightWatch::default(),
            telemetry: None,
            last_state: None,
            last_sent: Instant::now(),
            reentered_at: None,
            dropped: 0,
            told: None,
        })));
        let (health, started) = (kit.health.clone(), kit.started);
        let (jobs, queue) = mpsc::unbounded_channel();
        let tasks = &kit.tasks;
        tasks.spawn(commands(
            cmd.clone(),
            queue,
            jobs.clone(),
            shared.clone(),
            health.clone(),
            started,
        ));
        tasks.spawn(sticks(
            cmd,
            shared.clone(),
            health.clone(),
            jobs.clone(),
            kit.wake.clone(),
        ));
        tasks.spawn(states(
            state_sock,
            peer,
            shared.clone(),
            health.clone(),
            started,
        ));
        tasks.spawn(video_units(video_sock, peer, units, health));
        let tello = Tello { peer, jobs };
        tello.queue(Job::new("command", 1.0, 5));
        tello.queue(Job::new("streamon", 1.0, 5));
        Ok(kit.link(tello, shared))
    }
}

impl Tello {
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
    jobs: mpsc::UnboundedSender<Job>,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    started: Instant,
) {
    while let Some(job) = queue.recv().await {
        let reply = ask(&sock, &job, &shared, &health).await;
        let mut s = shared.lock();
        let ok = reply
            .as_deref()
            .is_some_and(|r| r == "ok" || r.chars().all(|c| c.is_ascii_digit()));
        let now = started.elapsed().as_secs_f64();
        match (job.cmd.as_str(), ok) {
            ("takeoff", true) => s.flight.set(FlightState::Flying),
            ("takeoff", false) => {
                let last = s.last_state;
                s.flight.takeoff_unanswered(now, last.as_ref());
            }
            ("land", true) => s.flight.set(FlightState::Landed),
            // Back in SDK mode after a silence: the video is asked for again.
            ("command", true) if s.reentered_at.is_some() => {
                s.reentered_at = None;
                let _ = jobs.send(Job::new("streamon", 1.0, 3));
            }
            // A motor cut is down once the readings say so, not on its `ok`.
            _ => {}
        }
        // An unanswered `command` while the drone is silent is expected: the link
        // failsafe has told the operator already.
        let quiet = job.cmd == "command" && s.reentered_at.is_some();
        if !ok && !quiet {
            let why = format!(
                "`{}`: {}",
                job.cmd,
                reply.unwrap_or_else(|| "no reply".into())
            );
            s.note(LinkNote::Error(why));
        }
    }
}

async fn sticks(
    sock: Arc<UdpSocket>,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    jobs: mpsc::UnboundedSender<Job>,
    wake: Wake,
) {
    loop {
        let silent = {
            let h = health.lock();
            h.last_telemetry.is_some() && h.silent_s() > REENTER_AFTER_S
        };
        let (flying, stick, idle, reenter) = {
            let mut s = shared.lock();
            let reenter = silent
                && s.reentered_at
                    .is_none_or(|t| t.elapsed() >= Duration::from_secs(1));
            if reenter {
                s.reentered_at = Some(Instant::now());
            }
            (
                s.flight.state() == FlightState::Flying,
                s.stick,
                s.last_sent.elapsed(),
                reenter,
            )
        };
        if reenter {
            let _ = jobs.send(Job::new("command", 0.5, 1));
        }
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

/// Reads the state string and keeps the newest believable one as telemetry. (Its
/// parameters are those of every link's reader task; the reading is its own.)
async fn states(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    started: Instant,
) {
    let mut buf = [0u8; 2048];
    loop {
        let n = recv_from_host(&sock, &mut buf, &peer, &health).await;
        let st = match state::parse(&buf[..n]) {
            Ok(st) => st,
            Err(why) => {
                health.lock().bad();
                shared.lock().drop_state(&why);
                continue;
            }
        };
        let yaw = crate::drone::heading_deg(st.yaw);
        let world = crate::drone::world_velocity(Vector2::new(st.vgx, st.vgy) / 100.0, yaw);
        let now = started.elapsed().as_secs_f64();
        let mut h = health.lock();
        h.telemetry();
        let mut s = shared.lock();
        match s.flight.read(&st, now) {
            Some(Change::Restarted { was_s, now_s }) => {
                s.note(LinkNote::Restarted(format!(
                    "its motor clock went from {was_s:.0} s back to {now_s:.0} s"
                )));
            }
            Some(change) => tracing::info!(?change, "Tello flight state"),
            None => {}
        }
        s.last_state = Some(st);
        s.telemetry = Some(Telemetry {
            t: now,
            state: s.flight.state(),
            altitude: st.h / 100.0,
            roll_deg: st.roll,
            pitch_deg: st.pitch,
            yaw_deg: yaw,
            velocity: [world.x, world.y, st.vgz / 100.0],
            battery: st.bat,
            position: None,
            gps: None,
            vehicle: None,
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
        let n = recv_from_host(&sock, &mut buf, &peer, &health).await;
        if n > VIDEO_CHUNK {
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

impl DroneProtocol for Tello {
    type State = State;

    fn describe(&self) -> String {
        format!("tello:{}", self.peer.ip())
    }

    fn accept(&self, s: &mut Shared, order: Order) -> Result<(), LinkError> {
        let want = match order {
            Order::TakeOff => {
                if s.telemetry.is_none() {
                    return Err(LinkError::Refused("no state from the Tello yet".into()));
                }
                let state = s.flight.state();
                if state != FlightState::Landed {
                    return Err(LinkError::Refused(format!(
                        "cannot take off while {state:?}"
                    )));
                }
                FlightState::TakingOff
            }
            Order::Land => FlightState::Landing,
            Order::Emergency => FlightState::Emergency,
        };
        s.flight.set(want);
        Ok(())
    }

    fn dispatch(&self, order: Order) {
        self.queue(match order {
            Order::TakeOff => Job::new("takeoff", 20.0, 1),
            Order::Land => Job::new("land", 20.0, 1),
            Order::Emergency => Job::new("emergency", 1.0, 3),
        });
    }

    fn telemetry(s: &mut Shared, _now: f64, health: LinkHealth) -> Option<Telemetry> {
        let mut t = s.telemetry?;
        t.state = s.flight.state();
        t.health = health;
        Some(t)
    }

    fn heard(s: &State) -> bool {
        s.telemetry.is_some()
    }
}
