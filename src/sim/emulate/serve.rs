//! The one serve loop of every emulator: bind the sockets and start the threads that
//! read them, build the simulated drone, tell `ready`, then step it at `FPS` on the
//! wall clock, applying the commands that came, until `stop`; then end the threads.
//! Each emulator gives only its own part (`Emulator`): its sockets, what it reads off
//! them, and what it sends each tick.

use super::drone::{Drone, EncodedFrame, FPS};
use super::{Command, CommandSink, EmulatorError, EmulatorOptions, FrameLog, FrameStamp};
use crate::drone::CameraSpec;
use std::net::{SocketAddr, UdpSocket};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What an emulator does its own way.
pub trait Emulator: Sized {
    /// What it is started with beyond the options (the MAVLink emulator's autopilot).
    type Setup;
    /// The simulated drone's camera (the real drone's), or `None` for the scene's.
    const CAMERA: Option<CameraSpec>;
    /// Seconds without a command after which the drone hovers on its own.
    const WATCHDOG_S: f64;
    /// Binds its sockets and starts, on `threads`, whatever reads them; the commands
    /// they read go to `sink`.
    fn start(
        opts: &EmulatorOptions,
        setup: Self::Setup,
        sink: CommandSink,
        threads: &mut Threads,
    ) -> Result<Self, EmulatorError>;
    /// One tick: what it sends now, of the drone's state and of its newest `frame`.
    fn tick(&mut self, drone: &mut Drone, frame: Option<EncodedFrame>)
        -> Result<(), EmulatorError>;
}

/// Serves `opts` as `E` until `stop`; `ready` is told once every socket is bound.
pub fn serve<E: Emulator>(
    opts: &EmulatorOptions,
    setup: E::Setup,
    stop: Arc<AtomicBool>,
    ready: Option<mpsc::Sender<()>>,
) -> Result<(), EmulatorError> {
    let (tx, rx) = mpsc::channel();
    let sink = CommandSink::new(tx, opts.command_log.clone());
    let mut threads = Threads {
        stop: stop.clone(),
        handles: Vec::new(),
    };
    let result = E::start(opts, setup, sink, &mut threads).and_then(|mut emulator| {
        let mut drone = Drone::new(
            opts.scene.clone(),
            E::CAMERA,
            opts.seed,
            E::WATCHDOG_S,
            opts.faults.clone(),
        )?;
        if let Some(r) = ready {
            let _ = r.send(());
        }
        run_loop(&mut drone, &rx, &stop, opts.frame_log.as_ref(), |d, f| {
            emulator.tick(d, f)
        })
    });
    stop.store(true, Ordering::SeqCst);
    threads.join();
    result
}

/// An emulator's socket threads: each runs until `stop` is raised, and all are joined
/// once the emulator serves no more (so its ports are free when `serve` returns).
pub struct Threads {
    stop: Arc<AtomicBool>,
    handles: Vec<JoinHandle<()>>,
}

impl Threads {
    /// Runs `step` again and again on a thread of its own until `stop`, or until it
    /// breaks. A step must not block for long (sockets with a read timeout).
    pub fn repeat(&mut self, mut step: impl FnMut() -> ControlFlow<()> + Send + 'static) {
        let stop = self.stop.clone();
        self.handles.push(std::thread::spawn(move || {
            while !stop.load(Ordering::SeqCst) {
                if step().is_break() {
                    return;
                }
            }
        }));
    }

    /// Reads datagrams of up to `size` bytes off `sock` (which has a read timeout) and
    /// hands each, with its sender, to `each`, until `stop` or until `each` breaks.
    pub fn datagrams(
        &mut self,
        sock: UdpSocket,
        size: usize,
        mut each: impl FnMut(&[u8], SocketAddr) -> ControlFlow<()> + Send + 'static,
    ) {
        let mut buf = vec![0u8; size];
        self.repeat(move || match sock.recv_from(&mut buf) {
            Ok((n, from)) => each(&buf[..n], from),
            Err(_) => ControlFlow::Continue(()),
        });
    }

    fn join(self) {
        for t in self.handles {
            let _ = t.join();
        }
    }
}

/// Binds UDP `at` for `what`, with the read timeout every socket thread reads with.
pub fn bind_udp(at: SocketAddr, what: &'static str) -> Result<UdpSocket, EmulatorError> {
    let sock = UdpSocket::bind(at).map_err(|source| EmulatorError::Bind {
        what,
        addr: at,
        source,
    })?;
    sock.set_read_timeout(Some(READ_TIMEOUT))?;
    Ok(sock)
}

/// How long a socket thread waits for a datagram before it looks at `stop` again.
pub(crate) const READ_TIMEOUT: Duration = Duration::from_millis(100);

/// Most seconds of physics one tick of the loop steps: a loop stalled longer than this
/// (a machine suspended) does not send the drone flying through the stall's length at
/// once.
const MAX_TICK_S: f64 = 1.0;

/// Runs the drone at `FPS` on the wall clock until `stop`: applies the commands that
/// came, steps, and hands each encoded frame (and every tick) to `tick`. Each tick steps
/// the physics by the wall time since the last, so a starved loop sends fewer frames,
/// as a real drone's link does, while the drone flies on in time with the wall (stepping
/// a nominal 1/30 s a tick, its clock and its flight fell behind under load).
pub(crate) fn run_loop(
    drone: &mut Drone,
    commands: &mpsc::Receiver<Command>,
    stop: &AtomicBool,
    log: Option<&FrameLog>,
    mut tick: impl FnMut(&mut Drone, Option<EncodedFrame>) -> Result<(), EmulatorError>,
) -> Result<(), EmulatorError> {
    let period = Duration::from_secs_f64(1.0 / FPS);
    let mut next = Instant::now();
    let mut last = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        for c in commands.try_iter() {
            drone.apply(c);
        }
        let now = Instant::now();
        let elapsed = now.duration_since(last).as_secs_f64().min(MAX_TICK_S);
        last = now;
        let frame = drone.step(elapsed)?;
        let stamp = frame.as_ref().map(|f| (f.index, f.taken, f.key));
        let pose = drone.true_pose();
        tick(drone, frame)?;
        if let (Some(log), Some((index, taken, key))) = (log, stamp) {
            log.lock().push(FrameStamp {
                index,
                taken,
                sent: Instant::now(),
                key,
                pose,
            });
        }
        next += period;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            // Late: the next tick steps the time it missed; none is made up twice.
            next = now;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::faults::FaultPlan;
    use crate::sim::scene::Scene;

    #[test]
    fn a_starved_loop_still_flies_the_drone_in_time_with_the_wall() {
        // Each tick takes 100 ms, as on a machine too loaded to run the loop at 30 Hz:
        // the physics still steps the second that passed (stepping 1/30 s a tick, it
        // stepped a third of it, and the drone flew a third as far as the wall says).
        let scene = Scene::builtin("portrait").unwrap().unwrap();
        let mut drone = Drone::new(scene, None, 1, 1.0, FaultPlan::default()).unwrap();
        let (_tx, rx) = mpsc::channel();
        let stop = AtomicBool::new(false);
        let start = Instant::now();
        let mut ticks = 0;
        run_loop(&mut drone, &rx, &stop, None, |_, _| {
            std::thread::sleep(Duration::from_millis(100));
            ticks += 1;
            if start.elapsed() >= Duration::from_secs(1) {
                stop.store(true, Ordering::SeqCst);
            }
            Ok(())
        })
        .unwrap();
        let wall = start.elapsed().as_secs_f64();
        let flown = drone.flown_s();
        assert!(ticks <= 11, "{ticks} ticks of 100 ms in {wall:.2} s");
        assert!(
            flown >= wall - 0.25 && flown <= wall + 0.05,
            "{flown:.2} s flown in {wall:.2} s of wall time"
        );
    }
}
