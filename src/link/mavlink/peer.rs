//! Which sender on the link is the vehicle. The first vehicle heartbeat locks the link
//! onto its system, component and address; from then on only that system at that
//! address is heard and only that address is sent to. Everyone else (another ground
//! station, a companion computer, junk or a forgery on a shared network) is counted and
//! ignored. A new address for the same system (a vehicle that restarted and bound a new
//! port, a radio that changed its route) is taken only after `RELOCK_HEARTBEATS` of its
//! heartbeats, and only once the locked address has been silent for `RELOCK_SILENT`:
//! a live vehicle is never taken over by one datagram, nor by a forger.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// Heartbeats from a new address before it is taken for the vehicle.
pub(crate) const RELOCK_HEARTBEATS: u32 = 3;
/// How long the locked address must have been silent before a new one is taken.
pub(crate) const RELOCK_SILENT: Duration = Duration::from_secs(2);
/// Strangers are told at most this often.
const STRANGERS_TOLD_EVERY: Duration = Duration::from_secs(10);

/// A sender: its address and MAVLink system and component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sender {
    /// Where its datagrams come from.
    pub addr: SocketAddr,
    /// Its system id.
    pub system: u8,
    /// Its component id.
    pub component: u8,
}

/// What a frame is, for the lock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// From the vehicle.
    Vehicle,
    /// From anyone else: ignored.
    Stranger,
    /// Before the vehicle's first heartbeat nobody is known yet: dropped, not told.
    Unknown,
}

/// What the lock has to tell the operator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PeerNote {
    /// The link locked onto the vehicle.
    Locked(Sender),
    /// The vehicle is now heard at a new address.
    Moved {
        /// Where it was.
        from: SocketAddr,
        /// Where it is now.
        to: SocketAddr,
    },
    /// Frames from others were ignored: how many so far, and the newest's sender.
    Strangers {
        /// Ignored since the link opened.
        count: u64,
        /// The newest one's address.
        newest: SocketAddr,
    },
}

/// The vehicle the link is locked onto, and a candidate for its new address.
#[derive(Debug, Default)]
pub struct PeerLock {
    vehicle: Option<(Sender, Instant)>,
    candidate: Option<(Sender, u32)>,
    strangers: u64,
    told: Option<(Instant, u64)>,
    newest_stranger: Option<SocketAddr>,
    notes: Vec<PeerNote>,
}

impl PeerLock {
    /// Whether a frame from `from` is the vehicle's; `heartbeat` says whether it is a
    /// vehicle's heartbeat (not a ground station's).
    pub fn admit(&mut self, from: Sender, heartbeat: bool, now: Instant) -> Admit {
        let Some((locked, heard)) = self.vehicle else {
            if heartbeat {
                self.vehicle = Some((from, now));
                self.notes.push(PeerNote::Locked(from));
                return Admit::Vehicle;
            }
            return Admit::Unknown;
        };
        if from.addr == locked.addr && from.system == locked.system {
            self.vehicle = Some((locked, now));
            self.candidate = None;
            return Admit::Vehicle;
        }
        let same_vehicle = from.system == locked.system && from.component == locked.component;
        if heartbeat && same_vehicle {
            let count = match self.candidate {
                Some((c, n)) if c == from => n + 1,
                _ => 1,
            };
            self.candidate = Some((from, count));
            if count >= RELOCK_HEARTBEATS && now.duration_since(heard) >= RELOCK_SILENT {
                self.vehicle = Some((from, now));
                self.candidate = None;
                self.notes.push(PeerNote::Moved {
                    from: locked.addr,
                    to: from.addr,
                });
                return Admit::Vehicle;
            }
        }
        self.stranger(from, now)
    }

    fn stranger(&mut self, from: Sender, now: Instant) -> Admit {
        self.strangers += 1;
        self.newest_stranger = Some(from.addr);
        let due = self.told.is_none_or(|(at, n)| {
            self.strangers > n && now.duration_since(at) >= STRANGERS_TOLD_EVERY
        });
        if due {
            self.told = Some((now, self.strangers));
            self.notes.push(PeerNote::Strangers {
                count: self.strangers,
                newest: from.addr,
            });
        }
        Admit::Stranger
    }

    /// A datagram that held no frame at all, from `addr`: a stranger's unless it came
    /// from the vehicle's address (then it is the vehicle's, and malformed).
    pub fn junk(&mut self, addr: SocketAddr, now: Instant) -> Admit {
        match self.vehicle {
            Some((v, _)) if v.addr == addr => Admit::Vehicle,
            _ => self.stranger(
                Sender {
                    addr,
                    system: 0,
                    component: 0,
                },
                now,
            ),
        }
    }

    /// The vehicle, once locked.
    pub fn vehicle(&self) -> Option<Sender> {
        self.vehicle.map(|v| v.0)
    }

    /// Frames and datagrams from others, ignored since the link opened.
    pub fn strangers(&self) -> u64 {
        self.strangers
    }

    /// What happened since the last call.
    pub fn take_notes(&mut self) -> Vec<PeerNote> {
        std::mem::take(&mut self.notes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(port: u16, system: u8) -> Sender {
        Sender {
            addr: SocketAddr::from(([127, 0, 0, 1], port)),
            system,
            component: 1,
        }
    }

    #[test]
    fn the_first_heartbeat_locks_and_everyone_else_is_a_stranger() {
        let t0 = Instant::now();
        let mut lock = PeerLock::default();
        assert_eq!(
            lock.admit(at(40000, 1), false, t0),
            Admit::Unknown,
            "no heartbeat yet"
        );
        assert_eq!(lock.admit(at(40000, 1), true, t0), Admit::Vehicle);
        assert_eq!(lock.vehicle(), Some(at(40000, 1)));
        assert_eq!(lock.admit(at(40000, 1), false, t0), Admit::Vehicle);
        // Another port, another system, a forged frame of the same system elsewhere.
        assert_eq!(lock.admit(at(40001, 1), false, t0), Admit::Stranger);
        assert_eq!(lock.admit(at(40000, 7), false, t0), Admit::Stranger);
        assert_eq!(
            lock.junk(SocketAddr::from(([127, 0, 0, 1], 5)), t0),
            Admit::Stranger
        );
        assert_eq!(lock.strangers(), 3);
        let notes = lock.take_notes();
        assert_eq!(notes[0], PeerNote::Locked(at(40000, 1)));
        assert!(matches!(notes[1], PeerNote::Strangers { count: 1, .. }));
        assert_eq!(
            notes.len(),
            2,
            "strangers are told once per 10 s: {notes:?}"
        );
    }

    #[test]
    fn a_live_vehicle_is_never_taken_over_but_a_silent_one_moves_after_three_heartbeats() {
        let t0 = Instant::now();
        let mut lock = PeerLock::default();
        lock.admit(at(40000, 1), true, t0);
        // A forger sends the vehicle's heartbeats from another port while it lives.
        for i in 0..10 {
            let t = t0 + Duration::from_millis(300 * i);
            lock.admit(at(40000, 1), true, t);
            assert_eq!(lock.admit(at(45000, 1), true, t), Admit::Stranger);
        }
        assert_eq!(lock.vehicle(), Some(at(40000, 1)));
        // The vehicle restarts on a new port; the old one is silent.
        let quiet = t0 + Duration::from_secs(3);
        let mut admitted = Vec::new();
        for i in 0..4 {
            let t = quiet + Duration::from_secs(i);
            admitted.push(lock.admit(at(40002, 1), true, t));
        }
        assert_eq!(
            admitted,
            vec![
                Admit::Stranger,
                Admit::Stranger,
                Admit::Vehicle,
                Admit::Vehicle
            ]
        );
        assert_eq!(lock.vehicle(), Some(at(40002, 1)));
        assert!(lock.take_notes().contains(&PeerNote::Moved {
            from: at(40000, 1).addr,
            to: at(40002, 1).addr
        }));
        assert_eq!(
            lock.admit(at(40000, 1), false, quiet),
            Admit::Stranger,
            "the old port is gone"
        );
    }
}
