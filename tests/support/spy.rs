//! A link that remembers every stick the flight core sent through it.

use skyframe::drone::{Frame, Stick, Telemetry};
use skyframe::link::{Link, LinkError};
use std::sync::{Arc, Mutex};

/// Every stick sent, in order.
pub type Sent = Arc<Mutex<Vec<Stick>>>;

/// Every gimbal pitch the core asked for: (link time, degrees).
pub type Pointed = Arc<Mutex<Vec<(f64, f64)>>>;

/// Wraps a link and notes each `send` and `point_gimbal`.
pub struct Spy {
    inner: Box<dyn Link>,
    sent: Sent,
    pointed: Pointed,
}

impl Spy {
    /// A spy on `inner`, and the list it fills.
    pub fn on(inner: Box<dyn Link>) -> (Spy, Sent) {
        let (spy, sent, _) = Spy::pointing(inner);
        (spy, sent)
    }

    /// A spy on `inner`, with the sticks and the gimbal pitches it notes.
    #[allow(dead_code)]
    pub fn pointing(inner: Box<dyn Link>) -> (Spy, Sent, Pointed) {
        let (sent, pointed) = (Sent::default(), Pointed::default());
        (
            Spy {
                inner,
                sent: sent.clone(),
                pointed: pointed.clone(),
            },
            sent,
            pointed,
        )
    }
}

impl Link for Spy {
    fn describe(&self) -> String {
        self.inner.describe()
    }
    fn takeoff(&mut self) -> Result<(), LinkError> {
        self.inner.takeoff()
    }
    fn land(&mut self) -> Result<(), LinkError> {
        self.inner.land()
    }
    fn emergency(&mut self) -> Result<(), LinkError> {
        self.inner.emergency()
    }
    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        self.sent.lock().unwrap().push(stick);
        self.inner.send(stick)
    }
    fn telemetry(&mut self) -> Option<Telemetry> {
        self.inner.telemetry()
    }
    fn frame(&mut self) -> Option<Frame> {
        self.inner.frame()
    }
    fn advance(&mut self, dt: f64) -> Result<(), LinkError> {
        self.inner.advance(dt)
    }
    fn now(&self) -> f64 {
        self.inner.now()
    }
    fn ready(&mut self) -> bool {
        self.inner.ready()
    }
    fn take_note(&mut self) -> Option<skyframe::link::LinkNote> {
        self.inner.take_note()
    }
    fn point_gimbal(&mut self, pitch_deg: f64) -> Result<(), LinkError> {
        let t = self.inner.now();
        self.pointed.lock().unwrap().push((t, pitch_deg));
        self.inner.point_gimbal(pitch_deg)
    }
}
