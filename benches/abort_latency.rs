//! Abort to hover, end to end: the abort key written into the ground station's pty, to
//! the hover command read off the drone emulator's socket. The station is the real
//! binary on a real pseudo-terminal; the emulator runs in this process and stamps each
//! command as its socket thread reads it. `cargo bench --bench abort_latency`.

#[path = "../tests/support/pty.rs"]
#[allow(dead_code)]
mod pty;

use pty::Station;
use skyframe::drone::Stick;
use skyframe::sim::emulate::{Command, CommandLog, EmulatorOptions, Protocol};
use skyframe::sim::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const TRIALS: usize = 20;

fn sticks_after(log: &CommandLog, t: Instant) -> Vec<(Instant, Stick)> {
    log.lock()
        .iter()
        .filter(|(at, _)| *at >= t)
        .filter_map(|(at, c)| match c {
            Command::Stick(s) => Some((*at, *s)),
            _ => None,
        })
        .collect()
}

fn wait_until(secs: f64, mut done: impl FnMut() -> bool) -> bool {
    let until = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < until {
        if done() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    false
}

fn measure(protocol: Protocol, link: &str) -> Vec<f64> {
    let log: CommandLog = Arc::default();
    let mut opts = EmulatorOptions::loopback(Scene::builtin("portrait").unwrap().unwrap(), 1);
    opts.command_log = Some(log.clone());
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = std::sync::mpsc::channel();
    let s = stop.clone();
    let emu = std::thread::spawn(move || protocol.serve(&opts, s, Some(tx)));
    rx.recv().expect("the emulator started (its ports free?)");
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let mut st = Station::start(
        &[
            "--link",
            link,
            "--addr",
            "127.0.0.1",
            "--preview",
            "off",
            "--photos",
            photos.to_str().unwrap(),
        ],
        home.path(),
        120,
        36,
    );
    st.wait_for("DISARMED", 20);
    // The battery shows once the drone's telemetry has come.
    st.wait_for("bat ", 20);
    st.keys("A");
    st.wait_for("ARMED", 5);
    st.keys("T");
    st.wait_for("MANUAL", 30);
    let mut out = Vec::new();
    for i in 0..TRIALS {
        // A manual push (alternately forward and back, to stay put), seen at the drone...
        let t = Instant::now();
        st.keys(if i % 2 == 0 { "w" } else { "s" });
        let moving = wait_until(2.0, || {
            sticks_after(&log, t).iter().any(|(_, s)| !s.is_hover())
        });
        assert!(moving, "{link}: the push never reached the emulator");
        // ...then the abort key, and the first hover the emulator reads after it.
        let t0 = Instant::now();
        st.keys(" ");
        let mut hover = None;
        wait_until(2.0, || {
            hover = sticks_after(&log, t0)
                .into_iter()
                .find(|(_, s)| s.is_hover())
                .map(|(at, _)| at);
            hover.is_some()
        });
        let at = hover.expect("a hover after the abort");
        out.push((at - t0).as_secs_f64() * 1e3);
        std::thread::sleep(Duration::from_millis(700));
    }
    st.keys("L");
    std::thread::sleep(Duration::from_secs(3));
    st.keys("Q");
    st.keys("y");
    let _ = st.wait_exit(30);
    stop.store(true, Ordering::SeqCst);
    let _ = emu.join();
    out
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    println!(
        "abort key in the pty -> hover command at the emulator's socket, {TRIALS} trials each"
    );
    for (protocol, link) in [
        (Protocol::Tello, "tello"),
        (Protocol::Ardrone, "ardrone"),
        (Protocol::Mavlink, "mavlink"),
    ] {
        let mut ms = measure(protocol, link);
        ms.sort_by(f64::total_cmp);
        let q = |p: f64| ms[((ms.len() - 1) as f64 * p).round() as usize];
        println!(
            "{link:8} median {:6.1} ms   p95 {:6.1} ms   max {:6.1} ms   min {:5.1} ms",
            q(0.5),
            q(0.95),
            ms[ms.len() - 1],
            ms[0]
        );
    }
}
