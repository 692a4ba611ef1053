//! The part of `Link` every network link has in common, written once: the stick its
//! sender task flies, the notes for the flight core, the health counters, the decoded
//! video, the wall clock and the link's tasks. A link gives only what is its own
//! protocol's (`DroneProtocol`): its name, how it takes a take-off, landing or motor
//! cut, its telemetry, and when its drone counts as heard.

use crate::drone::{Frame, LinkHealth, Stick, StillResult, Telemetry};
use crate::link::net::{set_stick, Health, SharedHealth, Wake, WallClock};
use crate::link::runtime::LinkTasks;
use crate::link::video::{start_decoder, SharedSlot};
use crate::link::{Link, LinkError, LinkNote};
use parking_lot::Mutex;
use std::collections::VecDeque;
use std::ops::{Deref, DerefMut};
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::mpsc;

/// Notes kept for the flight core; more are dropped.
const MAX_NOTES: usize = 32;

/// A take-off, landing or motor cut the flight core asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Take off.
    TakeOff,
    /// Land.
    Land,
    /// Cut the motors.
    Emergency,
}

/// What a link's tasks and its `Link` methods share behind one lock: the stick to fly,
/// the notes not yet told, and the link's own state `S` (its fields are reached
/// through this, as `Deref` goes on to `S`).
pub struct Shared<S> {
    /// The stick the sender task flies.
    pub stick: Stick,
    notes: VecDeque<LinkNote>,
    own: S,
}

impl<S> Shared<S> {
    /// Hovering, nothing to tell, and the link's own state `own`.
    pub fn new(own: S) -> Shared<S> {
        Shared {
            stick: Stick::HOVER,
            notes: VecDeque::new(),
            own,
        }
    }

    /// Keeps `n` for the flight core (beyond `MAX_NOTES` untold, it is dropped).
    pub fn note(&mut self, n: LinkNote) {
        if self.notes.len() < MAX_NOTES {
            self.notes.push_back(n);
        }
    }
}

impl<S> Deref for Shared<S> {
    type Target = S;
    fn deref(&self) -> &S {
        &self.own
    }
}

impl<S> DerefMut for Shared<S> {
    fn deref_mut(&mut self) -> &mut S {
        &mut self.own
    }
}

/// What a network link does its own way.
pub trait DroneProtocol: Send + 'static {
    /// The state its tasks share with its `Link` methods.
    type State: Send + 'static;
    /// A short name and address for the status bar.
    fn describe(&self) -> String;
    /// Takes `order` into the shared state, or refuses it; once taken, the stick is
    /// set to hover under the same lock.
    fn accept(&self, s: &mut Shared<Self::State>, order: Order) -> Result<(), LinkError>;
    /// Hands an order that was taken to the link's tasks, once the lock is let go
    /// (nothing, where the tasks send what the state says).
    fn dispatch(&self, order: Order);
    /// The newest telemetry at link time `now`, with the link's `health`.
    fn telemetry(s: &mut Shared<Self::State>, now: f64, health: LinkHealth) -> Option<Telemetry>;
    /// Whether the drone has been heard from.
    fn heard(s: &Self::State) -> bool;
    /// Hands a still's trigger to the link's tasks: its ticket, `None` without a camera.
    fn trigger_still(&self, _s: &mut Shared<Self::State>) -> Result<Option<u32>, LinkError> {
        Ok(None)
    }
    /// The oldest still that came (or failed) and was not taken.
    fn take_still(_s: &mut Shared<Self::State>) -> Option<StillResult> {
        None
    }
    /// Points the vehicle's gimbal at `pitch_deg` (degrees, positive up); a drone
    /// without one refuses.
    fn point_gimbal(s: &mut Shared<Self::State>, pitch_deg: f64) -> Result<(), LinkError> {
        let _ = (s, pitch_deg);
        Err(LinkError::Refused(
            "this drone has no gimbal the station can point".into(),
        ))
    }
}

/// What a network link's tasks are started with: the runtime's tasks, the health
/// counters, the sender's wake-up and the link's start.
pub(crate) struct Kit {
    /// The link's tasks (sockets are made tokio sockets through it).
    pub tasks: LinkTasks,
    /// The link's health counters.
    pub health: SharedHealth,
    /// Wakes the sender task when the stick changes.
    pub wake: Wake,
    /// When the link opened: its clock's zero.
    pub started: Instant,
    video: SharedSlot,
}

impl Kit {
    /// Fresh tasks and counters, and the video decoder: access units sent into the
    /// returned channel become the link's frames.
    pub fn new() -> Result<(Kit, mpsc::Sender<Vec<u8>>), LinkError> {
        let tasks = LinkTasks::new()?;
        let health: SharedHealth = Arc::new(Mutex::new(Health::default()));
        let started = Instant::now();
        let (units, video) = start_decoder(&tasks, health.clone(), started);
        let kit = Kit {
            tasks,
            health,
            wake: Wake::default(),
            started,
            video,
        };
        Ok((kit, units))
    }

    /// The link, once its tasks are spawned.
    pub fn link<P: DroneProtocol>(
        self,
        protocol: P,
        shared: Arc<Mutex<Shared<P::State>>>,
    ) -> NetLink<P> {
        NetLink {
            protocol,
            shared,
            wake: self.wake,
            health: self.health,
            video: self.video,
            clock: WallClock::default(),
            started: self.started,
            _tasks: self.tasks,
        }
    }
}

/// A drone over the network: its protocol, and the rest of `Link`.
pub struct NetLink<P: DroneProtocol> {
    protocol: P,
    shared: Arc<Mutex<Shared<P::State>>>,
    wake: Wake,
    health: SharedHealth,
    video: SharedSlot,
    clock: WallClock,
    started: Instant,
    _tasks: LinkTasks,
}

impl<P: DroneProtocol> NetLink<P> {
    /// The link's own protocol.
    pub fn protocol(&self) -> &P {
        &self.protocol
    }

    /// Takes `order` (the stick back to hover), then hands it to the tasks.
    fn order(&mut self, order: Order) -> Result<(), LinkError> {
        {
            let mut s = self.shared.lock();
            self.protocol.accept(&mut s, order)?;
            s.stick = Stick::HOVER;
        }
        self.protocol.dispatch(order);
        Ok(())
    }
}

impl<P: DroneProtocol> Link for NetLink<P> {
    fn describe(&self) -> String {
        self.protocol.describe()
    }

    fn takeoff(&mut self) -> Result<(), LinkError> {
        self.order(Order::TakeOff)
    }

    fn land(&mut self) -> Result<(), LinkError> {
        self.order(Order::Land)
    }

    fn emergency(&mut self) -> Result<(), LinkError> {
        self.order(Order::Emergency)
    }

    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        set_stick(&mut self.shared.lock().stick, stick, &self.wake);
        Ok(())
    }

    fn telemetry(&mut self) -> Option<Telemetry> {
        let health = self.health.lock().snapshot();
        let now = self.now();
        P::telemetry(&mut self.shared.lock(), now, health)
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
        P::heard(&self.shared.lock())
    }

    fn take_note(&mut self) -> Option<LinkNote> {
        self.shared.lock().notes.pop_front()
    }

    fn trigger_still(&mut self) -> Result<Option<u32>, LinkError> {
        self.protocol.trigger_still(&mut self.shared.lock())
    }

    fn take_still(&mut self) -> Option<StillResult> {
        P::take_still(&mut self.shared.lock())
    }

    fn point_gimbal(&mut self, pitch_deg: f64) -> Result<(), LinkError> {
        P::point_gimbal(&mut self.shared.lock(), pitch_deg)
    }
}
