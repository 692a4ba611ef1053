//! The Tello link: SDK mode, commands with replies, timeouts and retries on one worker
//! thread; `rc` at 20 Hz while flying; a keep-alive query when idle; the state string
//! and the video on their own sockets. Binds the Tello's client ports (8890, 11111),
//! never the drone's 8889, so `skyframe emulate` can run on the same machine.

use crate::drone::{FlightState, Frame, Stick, Telemetry};
use crate::link::net::{
    bind_udp, local_for, resolve, set_stick, wake_pair, Health, SharedHealth, Wake, WakeWait,
    WallClock,
};
use crate::link::video::{FrameSlot, H264Decoder};
use crate::link::{Link, LinkError};
use crate::proto::tello::{rc, state, COMMAND_PORT, STATE_PORT, VIDEO_CHUNK, VIDEO_PORT};
use nalgebra::Vector2;
use parking_lot::Mutex;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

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
    video: FrameSlot,
    last_error: Option<String>,
    last_sent: Instant,
}

/// A queued command: its text, how long to wait for the reply, how often to try.
struct Job {
    cmd: String,
    timeout: Duration,
    tries: u32,
}

/// A Tello over Wi-Fi.
pub struct TelloLink {
    peer: SocketAddr,
    wake: Wake,
    shared: Arc<Mutex<Shared>>,
    health: SharedHealth,
    jobs: mpsc::Sender<Job>,
    stop: Arc<AtomicBool>,
    clock: WallClock,
    started: Instant,
}

impl TelloLink {
    /// Connects to `addr` (host or host:port of the command port): SDK mode, then video.
    pub fn connect(addr: &str) -> Result<TelloLink, LinkError> {
        let peer = resolve(addr, COMMAND_PORT)?;
        let bind = |port: u16, what: &str| {
            bind_udp(local_for(&peer, port)).map_err(|e| {
                LinkError::Setup(format!(
                    "cannot bind the Tello's {what} port {}: {e}",
                    local_for(&peer, port)
                ))
            })
        };
        let cmd = bind(0, "command")?;
        cmd.connect(peer)?;
        cmd.set_read_timeout(Some(Duration::from_millis(100)))?;
        let state_sock = bind(STATE_PORT, "state")?;
        state_sock.set_read_timeout(Some(Duration::from_millis(200)))?;
        let video_sock = bind(VIDEO_PORT, "video")?;
        video_sock.set_read_timeout(Some(Duration::from_millis(200)))?;
        let shared = Arc::new(Mutex::new(Shared {
            state: FlightState::Landed,
            stick: Stick::HOVER,
            telemetry: None,
            video: FrameSlot::default(),
            last_error: None,
            last_sent: Instant::now(),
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
            let (sock, sh, he, st) = (
                cmd.try_clone()?,
                shared.clone(),
                health.clone(),
                stop.clone(),
            );
            spawn(
                "tello-commands",
                Box::new(move || command_loop(sock, rx, &sh, &he, &st)),
            )?;
        }
        let (wake, wait) = wake_pair();
        {
            let (sock, sh, st, tx) = (cmd, shared.clone(), stop.clone(), jobs.clone());
            spawn(
                "tello-rc",
                Box::new(move || rc_loop(sock, &sh, &st, tx, &wait)),
            )?;
        }
        {
            let (sh, he, st) = (shared.clone(), health.clone(), stop.clone());
            spawn(
                "tello-state",
                Box::new(move || state_loop(state_sock, peer, &sh, &he, &st, started)),
            )?;
        }
        {
            let (sh, he, st) = (shared.clone(), health.clone(), stop.clone());
            spawn(
                "tello-video",
                Box::new(move || video_loop(video_sock, peer, &sh, &he, &st, started)),
            )?;
        }
        let link = TelloLink {
            peer,
            wake,
            shared,
            health,
            jobs,
            stop,
            clock: WallClock::default(),
            started,
        };
        link.queue("command", 1.0, 5);
        link.queue("streamon", 1.0, 5);
        Ok(link)
    }

    fn queue(&self, cmd: &str, timeout_s: f64, tries: u32) {
        let _ = self.jobs.send(Job {
            cmd: cmd.into(),
            timeout: Duration::from_secs_f64(timeout_s),
            tries,
        });
    }
}

impl Drop for TelloLink {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
    }
}

fn command_loop(
    sock: UdpSocket,
    jobs: mpsc::Receiver<Job>,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
) {
    let mut buf = [0u8; 1024];
    while !stop.load(Ordering::SeqCst) {
        let Ok(job) = jobs.recv_timeout(Duration::from_millis(200)) else {
            continue;
        };
        let mut reply = None;
        for _ in 0..job.tries.max(1) {
            // Drop stale replies first.
            while sock.recv(&mut buf).is_ok_and(|n| n > 0) {}
            shared.lock().last_sent = Instant::now();
            let sent = Instant::now();
            if sock.send(job.cmd.as_bytes()).is_err() {
                continue;
            }
            while sent.elapsed() < job.timeout && !stop.load(Ordering::SeqCst) {
                if let Ok(n) = sock.recv(&mut buf) {
                    let text = String::from_utf8_lossy(&buf[..n]).trim().to_string();
                    let mut h = health.lock();
                    h.good();
                    if job.timeout <= Duration::from_secs(2) {
                        h.rtt(sent.elapsed().as_secs_f64() * 1e3);
                    }
                    reply = Some(text);
                    break;
                }
            }
            if reply.is_some() {
                break;
            }
            health.lock().bad();
        }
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

fn rc_loop(
    sock: UdpSocket,
    shared: &Mutex<Shared>,
    stop: &AtomicBool,
    jobs: mpsc::Sender<Job>,
    wait: &WakeWait,
) {
    while !stop.load(Ordering::SeqCst) {
        let (flying, stick, idle) = {
            let s = shared.lock();
            (
                s.state == FlightState::Flying,
                s.stick,
                s.last_sent.elapsed(),
            )
        };
        if flying {
            let _ = sock.send(rc(stick).as_bytes());
            shared.lock().last_sent = Instant::now();
        } else if idle > KEEPALIVE {
            shared.lock().last_sent = Instant::now();
            let _ = jobs.send(Job {
                cmd: "battery?".into(),
                timeout: Duration::from_secs(1),
                tries: 1,
            });
        }
        wait.sleep(RC_EVERY);
    }
}

fn state_loop(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
    started: Instant,
) {
    let mut buf = [0u8; 2048];
    while !stop.load(Ordering::SeqCst) {
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            continue;
        };
        if from.ip() != peer.ip() {
            health.lock().bad();
            continue;
        }
        let st = match state::parse(&buf[..n]) {
            Ok(st) => st,
            Err(_) => {
                health.lock().bad();
                continue;
            }
        };
        let yaw = crate::drone::heading_deg(st.yaw);
        let world = crate::drone::world_velocity(Vector2::new(st.vgx, st.vgy) / 100.0, yaw);
        let (e, north) = (world.x, world.y);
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
            velocity: [e, north, st.vgz / 100.0],
            battery: st.bat,
            position: None,
            gps: None,
            health: h.snapshot(),
        });
    }
}

fn video_loop(
    sock: UdpSocket,
    peer: SocketAddr,
    shared: &Mutex<Shared>,
    health: &Mutex<Health>,
    stop: &AtomicBool,
    started: Instant,
) {
    let Ok(mut decoder) = H264Decoder::new() else {
        return;
    };
    let mut buf = vec![0u8; 65536];
    let mut unit = Vec::new();
    while !stop.load(Ordering::SeqCst) {
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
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
        decoder.decode_into(&unit, health, |img| {
            shared
                .lock()
                .video
                .put(img, started.elapsed().as_secs_f64())
        });
        unit.clear();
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
        self.queue("takeoff", 20.0, 1);
        Ok(())
    }

    fn land(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.state = FlightState::Landing;
            s.stick = Stick::HOVER;
        }
        self.queue("land", 20.0, 1);
        Ok(())
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            s.state = FlightState::Emergency;
            s.stick = Stick::HOVER;
        }
        self.queue("emergency", 1.0, 3);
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

    fn take_error(&mut self) -> Option<String> {
        self.shared.lock().last_error.take()
    }
}
