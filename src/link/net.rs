//! What every network link shares: a wall clock that `advance` waits on, link health
//! counters, the sender's wake-up, and address rules (loopback targets are served from loopback sockets, so
//! a test never binds or sends beyond 127.0.0.1).

use crate::drone::LinkHealth;
use parking_lot::Mutex;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, ToSocketAddrs};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Telemetry older than this is "lost" (`spec`: reported within 1 s).
pub const SILENT_AFTER_S: f64 = 1.0;

/// The wall clock of a real link: `advance(dt)` waits until `dt` more has passed since
/// the last goal, so the flight core's ticks keep pace with real time.
#[derive(Debug, Clone)]
pub(crate) struct WallClock {
    start: Instant,
    goal: f64,
}

impl Default for WallClock {
    fn default() -> Self {
        WallClock {
            start: Instant::now(),
            goal: 0.0,
        }
    }
}

impl WallClock {
    /// Seconds since the link opened.
    pub fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Waits until the clock reaches the next goal (never more than `dt`; a late caller
    /// does not wait at all and does not build up debt beyond a second).
    pub fn advance(&mut self, dt: f64) {
        let now = self.now();
        self.goal = (self.goal + dt.max(0.0)).max(now - 1.0);
        if self.goal > now {
            std::thread::sleep(Duration::from_secs_f64((self.goal - now).min(dt.max(0.0))));
        }
    }
}

/// Seconds of packets the loss figure is taken over.
pub(crate) const LOSS_WINDOW_S: f64 = 5.0;
/// The loss window is kept in buckets this long.
const LOSS_BUCKET: Duration = Duration::from_millis(250);

/// Counters behind `LinkHealth`, shared by a link's tasks.
#[derive(Debug)]
pub(crate) struct Health {
    opened: Instant,
    /// Packets that parsed.
    pub good: u64,
    /// Packets dropped as malformed, truncated, out of order or beyond belief.
    pub bad: u64,
    /// The last `LOSS_WINDOW_S` of packets: (bucket start, good, bad), oldest first.
    recent: std::collections::VecDeque<(Instant, u64, u64)>,
    /// Packets from another sender than the drone, ignored (not counted as loss).
    pub foreign: u64,
    /// When telemetry last arrived.
    pub last_telemetry: Option<Instant>,
    /// When the last video frame was decoded.
    pub last_frame: Option<Instant>,
    frames: std::collections::VecDeque<Instant>,
    /// Smoothed round trip or acknowledgement latency, ms.
    pub rtt_ms: Option<f64>,
}

impl Default for Health {
    fn default() -> Self {
        Health {
            opened: Instant::now(),
            good: 0,
            bad: 0,
            recent: Default::default(),
            foreign: 0,
            last_telemetry: None,
            last_frame: None,
            frames: Default::default(),
            rtt_ms: None,
        }
    }
}

/// A handle on shared health counters.
pub(crate) type SharedHealth = Arc<Mutex<Health>>;

impl Health {
    /// A packet parsed.
    pub fn good(&mut self) {
        self.good += 1;
        self.count(1, 0);
    }

    /// A packet was dropped.
    pub fn bad(&mut self) {
        self.bad += 1;
        self.count(0, 1);
    }

    /// Adds to the newest bucket of the loss window, dropping buckets older than it.
    fn count(&mut self, good: u64, bad: u64) {
        let now = Instant::now();
        match self.recent.back_mut() {
            Some(b) if now.duration_since(b.0) < LOSS_BUCKET => {
                b.1 += good;
                b.2 += bad;
            }
            _ => self.recent.push_back((now, good, bad)),
        }
        self.forget(now);
    }

    fn forget(&mut self, now: Instant) {
        let window = Duration::from_secs_f64(LOSS_WINDOW_S);
        while self
            .recent
            .front()
            .is_some_and(|b| now.duration_since(b.0) > window)
        {
            self.recent.pop_front();
        }
    }

    /// Share of the last `LOSS_WINDOW_S` of packets that were dropped (0 with none).
    pub fn recent_loss(&self) -> f64 {
        let now = Instant::now();
        let window = Duration::from_secs_f64(LOSS_WINDOW_S);
        let (good, bad) = self
            .recent
            .iter()
            .filter(|b| now.duration_since(b.0) <= window)
            .fold((0, 0), |(g, b), x| (g + x.1, b + x.2));
        if good + bad == 0 {
            0.0
        } else {
            bad as f64 / (good + bad) as f64
        }
    }

    /// A packet came from another sender than the drone, and was ignored.
    pub fn foreign(&mut self) {
        self.foreign += 1;
    }

    /// Telemetry arrived.
    pub fn telemetry(&mut self) {
        self.good();
        self.last_telemetry = Some(Instant::now());
    }

    /// A frame was decoded.
    pub fn frame(&mut self) {
        let now = Instant::now();
        self.last_frame = Some(now);
        self.frames.push_back(now);
        while self
            .frames
            .front()
            .is_some_and(|t| now.duration_since(*t) > Duration::from_secs(1))
        {
            self.frames.pop_front();
        }
    }

    /// A round trip (or command acknowledgement) took `ms`.
    pub fn rtt(&mut self, ms: f64) {
        self.rtt_ms = Some(match self.rtt_ms {
            Some(r) => 0.8 * r + 0.2 * ms,
            None => ms,
        });
    }

    /// Seconds since telemetry (or since the link opened, if none came yet).
    pub fn silent_s(&self) -> f64 {
        self.last_telemetry
            .unwrap_or(self.opened)
            .elapsed()
            .as_secs_f64()
    }

    /// The health as telemetry reports it.
    pub fn snapshot(&self) -> LinkHealth {
        let now = Instant::now();
        let fps = self
            .frames
            .iter()
            .filter(|t| now.duration_since(**t) <= Duration::from_secs(1))
            .count() as f64;
        LinkHealth {
            rtt_ms: self.rtt_ms,
            loss: self.recent_loss(),
            fps,
            since_telemetry_s: self.silent_s().max(0.0),
            since_frame_s: self.last_frame.map(|t| t.elapsed().as_secs_f64()),
            foreign: self.foreign,
        }
    }
}

/// Binds a UDP socket, trying for a second while the port is still held (a link just
/// dropped keeps its socket until its cancelled tasks have ended on the runtime).
pub fn bind_udp(at: SocketAddr) -> std::io::Result<std::net::UdpSocket> {
    let until = Instant::now() + Duration::from_secs(1);
    loop {
        match std::net::UdpSocket::bind(at) {
            Err(e) if e.kind() == std::io::ErrorKind::AddrInUse && Instant::now() < until => {
                std::thread::sleep(Duration::from_millis(50));
            }
            r => return r,
        }
    }
}

/// An address that names no IPv4 host.
#[derive(Debug, thiserror::Error)]
pub enum AddressError {
    /// The name does not resolve.
    #[error("--addr {addr:?}: {source}")]
    Unresolved {
        /// The address given.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// It resolves, but to no IPv4 address.
    #[error("--addr {0:?}: no IPv4 address")]
    NoIpv4(String),
}

/// Resolves `host` or `host:port` (port `default_port` when absent) to an IPv4 address.
pub fn resolve(addr: &str, default_port: u16) -> Result<SocketAddr, AddressError> {
    let has_port = addr
        .rsplit_once(':')
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
    let with_port = if has_port {
        addr.to_string()
    } else {
        format!("{addr}:{default_port}")
    };
    with_port
        .to_socket_addrs()
        .map_err(|source| AddressError::Unresolved {
            addr: addr.to_string(),
            source,
        })?
        .find(|a| a.is_ipv4())
        .ok_or_else(|| AddressError::NoIpv4(addr.to_string()))
}

/// The local address to bind when talking to `peer`: loopback for a loopback peer (a
/// test, an emulator on this machine), any interface otherwise.
pub(crate) fn local_for(peer: &SocketAddr, port: u16) -> SocketAddr {
    let ip = if peer.ip().is_loopback() {
        IpAddr::V4(Ipv4Addr::LOCALHOST)
    } else {
        IpAddr::V4(Ipv4Addr::UNSPECIFIED)
    };
    SocketAddr::new(ip, port)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_take_a_default_port_and_loopback_stays_loopback() {
        assert_eq!(
            resolve("127.0.0.1", 8889).unwrap().to_string(),
            "127.0.0.1:8889"
        );
        assert_eq!(resolve("127.0.0.1:9000", 8889).unwrap().port(), 9000);
        assert_eq!(
            resolve("localhost", 5556).unwrap().to_string(),
            "127.0.0.1:5556"
        );
        assert!(resolve("no such host name.invalid", 1).is_err());
        let peer = resolve("127.0.0.1", 1).unwrap();
        assert!(local_for(&peer, 0).ip().is_loopback());
        let far: SocketAddr = "192.168.10.1:8889".parse().unwrap();
        assert!(local_for(&far, 8890).ip().is_unspecified());
    }

    #[test]
    fn health_counts_loss_and_silence() {
        let mut h = Health::default();
        for _ in 0..9 {
            h.telemetry();
        }
        h.bad();
        let s = h.snapshot();
        assert!((s.loss - 0.1).abs() < 1e-9);
        assert!(s.since_telemetry_s < 0.5);
        h.rtt(10.0);
        h.rtt(20.0);
        assert!((h.rtt_ms.unwrap() - 12.0).abs() < 1e-9);
    }

    #[test]
    fn loss_is_of_the_last_five_seconds_not_since_the_start() {
        let mut h = Health::default();
        for _ in 0..5 {
            h.bad();
        }
        // Those losses happened more than the window ago.
        for b in h.recent.iter_mut() {
            b.0 =
                b.0.checked_sub(Duration::from_secs_f64(LOSS_WINDOW_S + 1.0))
                    .unwrap();
        }
        for _ in 0..20 {
            h.telemetry();
        }
        assert_eq!(h.snapshot().loss, 0.0, "old losses are forgotten");
        assert_eq!((h.good, h.bad), (20, 5), "the totals stay");
        for _ in 0..5 {
            h.bad();
        }
        assert!((h.snapshot().loss - 0.2).abs() < 1e-9, "5 of the last 25");
    }
}

/// Cuts short a link's sender-task wait, so that a hover goes out the moment the
/// flight core sends it rather than at the next resend.
#[derive(Debug, Clone, Default)]
pub struct Wake(Arc<tokio::sync::Notify>);

impl Wake {
    /// Wakes the sender now (a wake already pending is enough).
    pub fn now(&self) {
        self.0.notify_one();
    }

    /// Waits for `period`, or until woken.
    pub async fn sleep(&self, period: Duration) {
        tokio::select! {
            _ = tokio::time::sleep(period) => {}
            _ = self.0.notified() => {}
        }
    }
}

/// The next datagram from `peer`'s host into `buf`: its length. A failed read is counted
/// bad and waited out a little; one from another host is counted foreign and skipped.
pub(crate) async fn recv_from_host(
    sock: &tokio::net::UdpSocket,
    buf: &mut [u8],
    peer: &SocketAddr,
    health: &Mutex<Health>,
) -> usize {
    loop {
        let Ok((n, from)) = sock.recv_from(buf).await else {
            health.lock().bad();
            tokio::time::sleep(Duration::from_millis(20)).await;
            continue;
        };
        if from.ip() != peer.ip() {
            health.lock().foreign();
            continue;
        }
        return n;
    }
}

/// Stores `stick` as the one to send, and wakes the sender when it changed: a new
/// stick (a key pressed, a hover after it) leaves at once, not at the next resend.
pub(crate) fn set_stick(slot: &mut crate::drone::Stick, stick: crate::drone::Stick, wake: &Wake) {
    let was = *slot;
    *slot = stick.clamped(1.0);
    if *slot != was {
        wake.now();
    }
}
