//! The operator's terminal going away for real, mid-auto: a pty whose master is closed,
//! an SSH client killed (a real sshd on 127.0.0.1), a tmux session killed. Each must end
//! as the failsafe says: `operator_lost` within 1.5 s, a hover at once, a landing after
//! the grace, the process gone, and the screen's threads idle in between (crossterm
//! issue #793 had the main thread spinning on the dead tty). Detaching tmux is not a
//! hangup: the station flies on and is found again on re-attach.

mod support;

use portable_pty::CommandBuilder;
use skyframe::sim::emulate::{Command, Protocol};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use support::emulator::InProcess;
use support::pty::{self, Station};
use support::sshd::{remote_station, Sshd};

/// Grace before the landing, s: short, but long enough to measure the CPU in between.
const GRACE_S: f64 = 3.0;

fn quick_profile(home: &Path, base: &str, grace_s: f64) -> PathBuf {
    let profile = home.join("quick.toml");
    std::fs::write(
        &profile,
        format!("base = \"{base}\"\n[failsafe]\noperator_lost_grace_s = {grace_s}\n"),
    )
    .unwrap();
    profile
}

/// The station's arguments: quick profile, ASCII preview, photos and debug log in `home`.
fn args(home: &Path, base: &str, extra: &[&str]) -> Vec<String> {
    args_with_grace(home, base, GRACE_S, extra)
}

/// `args`, with the operator-lost grace `grace_s`.
fn args_with_grace(home: &Path, base: &str, grace_s: f64, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "--preview",
        "ascii",
        "--log-level",
        "debug",
        "--photos",
        home.join("photos").to_str().unwrap(),
        "--profile",
        quick_profile(home, base, grace_s).to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// A terminal an operator types into and reads: a pty, or a tmux pane.
trait Seat {
    fn screen(&self) -> String;
    fn keys(&mut self, keys: &str);
    fn wait_for(&self, text: &str, secs: u64) {
        let until = Instant::now() + Duration::from_secs(secs);
        while !self.screen().contains(text) {
            assert!(
                Instant::now() < until,
                "no {text:?} on screen:\n{}",
                self.screen()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Seat for Station {
    fn screen(&self) -> String {
        Station::screen(self)
    }
    fn keys(&mut self, keys: &str) {
        Station::keys(self, keys)
    }
}

/// Arms, takes off and starts auto by keys; returns once the search has flown a moment.
fn fly_auto(seat: &mut dyn Seat) {
    seat.wait_for("DISARMED", 30);
    seat.wait_for("bat ", 20);
    seat.keys("A");
    seat.wait_for("ARMED", 5);
    seat.keys("T");
    seat.wait_for("MANUAL", 20);
    seat.keys("f");
    seat.wait_for("AUTO", 5);
    std::thread::sleep(Duration::from_millis(1500));
}

/// The flight time `t=` of the first log line with `kind`.
fn logged_t(log: &str, kind: &str) -> f64 {
    let line = log
        .lines()
        .find(|l| l.contains(&format!("kind={kind}")))
        .unwrap_or_else(|| panic!("no {kind} in the log:\n{log}"));
    let at = line.find(" t=").expect("a t= field") + 3;
    line[at..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// Everything the failsafe promises after the terminal of `pid` went away at `t0`.
fn assert_operator_lost_then_landed(home: &Path, pid: u32, t0: Instant) {
    pty::wait_for_log(home, "kind=OperatorLost", 5.0);
    let seen = t0.elapsed().as_secs_f64();
    assert!(seen <= 1.5, "operator_lost {seen:.2} s after the hangup");
    // The screen's threads, from shortly after the hangup to shortly before the landing.
    std::thread::sleep(Duration::from_millis(300).saturating_sub(t0.elapsed()));
    let (c0, w0) = (pty::ui_cpu_ticks(pid), Instant::now());
    std::thread::sleep(Duration::from_secs_f64(GRACE_S - 1.0));
    let (c1, window) = (pty::ui_cpu_ticks(pid), w0.elapsed().as_secs_f64());
    assert!(pty::alive(pid), "ended before landing");
    let share = (c1 - c0) as f64 / 100.0 / window;
    assert!(
        share < 0.05,
        "the screen's threads used {:.0} % of a core after the hangup",
        share * 100.0
    );
    pty::wait_for_log(home, "kind=Landed", 30.0);
    let landed = t0.elapsed().as_secs_f64();
    assert!(
        pty::wait_gone(pid, 2.5),
        "still running 2.5 s after landing"
    );
    eprintln!(
        "operator_lost after {seen:.3} s; screen threads {:.1} % of a core; landed after {landed:.2} s; gone after {:.2} s",
        share * 100.0,
        t0.elapsed().as_secs_f64()
    );
    let log = pty::log_text(home);
    let lost = logged_t(&log, "OperatorLost");
    let landing = logged_t(&log, "Landing");
    assert!(
        landing - lost >= GRACE_S - 0.05,
        "landing {:.2} s after operator_lost, before the grace",
        landing - lost
    );
    // From the moment the operator was lost, every stick sent is a hover.
    let after = &log[log.find("kind=OperatorLost").unwrap()..];
    let sticks: Vec<&str> = after.lines().filter(|l| l.contains(" stick=")).collect();
    assert!(
        sticks
            .iter()
            .all(|l| l.contains("throttle: 0.0, roll: 0.0, yaw: 0.0, pitch: 0.0")),
        "a stick other than hover after operator_lost: {sticks:#?}"
    );
    let mode = after
        .lines()
        .find(|l| l.contains(" mode="))
        .expect("a mode change");
    assert!(mode.contains("mode=Manual"), "{mode}");
    assert!(
        log.contains("terminal input ended") || log.contains("HangUp"),
        "the log says how the terminal went: {log}"
    );
}

#[test]
fn closing_the_pty_master_mid_auto_hovers_lands_after_the_grace_and_exits_idle() {
    let home = tempfile::tempdir().unwrap();
    let a = args(home.path(), "sim", &[]);
    let mut s = Station::start(&strs(&a), home.path(), 100, 30);
    let pid = s.child.process_id().unwrap();
    fly_auto(&mut s);
    let t0 = Instant::now();
    s.hang_up();
    assert_operator_lost_then_landed(home.path(), pid, t0);
    assert_eq!(s.wait_exit(2), Some(1));
}

/// Kills the SSH client of a station started over `ssh -tt` mid-auto; when it did.
fn ssh_drop(home: &Path, a: &[String]) -> Instant {
    let sshd = Sshd::start();
    let client = sshd.client(&remote_station(home, &strs(a)));
    let mut s = Station::spawn(client, home, 100, 30);
    fly_auto(&mut s);
    let pid = pty::logged_pid(home);
    let ssh_pid = s.child.process_id().unwrap();
    let t0 = Instant::now();
    let killed = std::process::Command::new("kill")
        .args(["-KILL", &ssh_pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(killed, "kill the ssh client");
    assert_operator_lost_then_landed(home, pid, t0);
    t0
}

#[test]
fn an_ssh_session_dropped_mid_auto_hovers_then_lands_on_the_simulator() {
    let home = tempfile::tempdir().unwrap();
    let a = args(home.path(), "sim", &[]);
    ssh_drop(home.path(), &a);
}

/// The tests on the Tello's fixed ports take turns.
static TELLO_PORTS: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn an_ssh_session_dropped_mid_auto_hovers_then_lands_over_the_tello_emulator() {
    let _p = TELLO_PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let mut emu = InProcess::start(Protocol::Tello, "");
    let log = emu.log.clone();
    let home = tempfile::tempdir().unwrap();
    let a = args(
        home.path(),
        "tello",
        &["--link", "tello", "--addr", "127.0.0.1"],
    );
    let t0 = ssh_drop(home.path(), &a);
    emu.stop();
    // What the drone read: after the hangup's hover, hovers only, then `land`.
    let cmds = support::emulator::commands_since(&log, t0);
    let land = cmds
        .iter()
        .position(|(_, c)| *c == Command::Land)
        .expect("the drone was told to land");
    let first_hover = cmds
        .iter()
        .position(|(_, c)| matches!(c, Command::Stick(s) if s.is_hover()))
        .expect("a hover after the hangup");
    assert!(
        cmds[first_hover].0 <= 1.5,
        "the first hover came {:.2} s after the hangup",
        cmds[first_hover].0
    );
    assert!(first_hover < land, "`land` before any hover");
    let moving: Vec<&(f64, Command)> = cmds[first_hover..land]
        .iter()
        .filter(|(_, c)| matches!(c, Command::Stick(s) if !s.is_hover()))
        .collect();
    assert!(moving.is_empty(), "sticks other than hover: {moving:?}");
    let held = cmds[land].0 - cmds[first_hover].0;
    assert!(
        held >= GRACE_S - 0.3,
        "{held:.2} s of hover before `land`, less than the grace"
    );
}

/// A tmux server of our own (its own socket), running the station in a session.
struct Tmux {
    socket: String,
    session: &'static str,
}

impl Tmux {
    fn start(home: &Path, a: &[String]) -> Tmux {
        let socket = format!("skyframe-test-{}", std::process::id());
        let t = Tmux {
            socket,
            session: "station",
        };
        let ok = t
            .cmd()
            .args([
                "new-session",
                "-d",
                "-s",
                t.session,
                "-x",
                "100",
                "-y",
                "30",
            ])
            .arg(remote_station(home, &strs(a)))
            .status()
            .expect("tmux (run scripts/setup)")
            .success();
        assert!(ok, "tmux new-session");
        t
    }

    fn cmd(&self) -> std::process::Command {
        let mut c = std::process::Command::new("tmux");
        c.args(["-L", &self.socket, "-f", "/dev/null"]);
        c
    }

    /// A client attached to the session, in a pty of its own.
    fn attach(&self, home: &Path) -> Station {
        let mut c = CommandBuilder::new("tmux");
        c.args([
            "-L",
            &self.socket,
            "-f",
            "/dev/null",
            "attach",
            "-t",
            self.session,
        ]);
        Station::spawn(c, home, 100, 30)
    }
}

impl Seat for Tmux {
    fn screen(&self) -> String {
        let out = self
            .cmd()
            .args(["capture-pane", "-p", "-t", self.session])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
    fn keys(&mut self, keys: &str) {
        let ok = self
            .cmd()
            .args(["send-keys", "-l", "-t", self.session, keys])
            .status()
            .unwrap()
            .success();
        assert!(ok, "tmux send-keys");
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd().arg("kill-server").status();
    }
}

#[test]
fn tmux_kill_session_is_a_hangup_and_detaching_is_not() {
    let home = tempfile::tempdir().unwrap();
    let a = args(home.path(), "sim", &[]);
    let mut tmux = Tmux::start(home.path(), &a);
    fly_auto(&mut tmux);
    let pid = pty::logged_pid(home.path());
    // Attach a client, then detach it: the station flies on, unbothered.
    let mut client = tmux.attach(home.path());
    client.wait_for("AUTO", 10);
    let ok = tmux
        .cmd()
        .args(["detach-client", "-s", tmux.session])
        .status()
        .unwrap()
        .success();
    assert!(ok, "tmux detach-client");
    assert!(client.wait_exit(10).is_some(), "the client did not detach");
    std::thread::sleep(Duration::from_secs(3));
    assert!(pty::alive(pid), "the station ended on a detach");
    let log = pty::log_text(home.path());
    assert!(
        !log.contains("kind=OperatorLost") && !log.contains("heartbeat"),
        "a detach counted as the operator lost:\n{log}"
    );
    assert!(tmux.screen().contains("AUTO"), "{}", tmux.screen());
    // Re-attached, the operator finds the station as it was, and it still takes keys.
    let mut again = tmux.attach(home.path());
    again.wait_for("AUTO", 10);
    again.keys(" ");
    again.wait_for("abort: hovering", 5);
    again.keys("f");
    again.wait_for("AUTO", 5);
    // Killing the session is a hangup.
    let t0 = Instant::now();
    let ok = tmux
        .cmd()
        .args(["kill-session", "-t", tmux.session])
        .status()
        .unwrap()
        .success();
    assert!(ok, "tmux kill-session");
    assert_operator_lost_then_landed(home.path(), pid, t0);
}

#[test]
fn a_stalled_terminal_stops_the_heartbeat_and_the_operator_is_lost_until_back() {
    let home = tempfile::tempdir().unwrap();
    // A long grace: this test ends with the operator back, before any landing.
    let a = args_with_grace(home.path(), "sim", 60.0, &[]);
    let mut s = Station::start(&strs(&a), home.path(), 100, 30);
    fly_auto(&mut s);
    // Nobody reads the screen: the pty fills and the screen's writes block.
    let t0 = Instant::now();
    s.pause_reading(true);
    let took = pty::wait_for_log(home.path(), "no heartbeat from the screen", 30.0);
    pty::wait_for_log(home.path(), "kind=OperatorLost", 2.0);
    eprintln!("a stalled screen was taken as the operator lost after {took:.2?}");
    let log = pty::log_text(home.path());
    let after = &log[log.find("kind=OperatorLost").unwrap()..];
    assert!(
        after
            .lines()
            .find(|l| l.contains(" mode="))
            .is_some_and(|l| l.contains("mode=Manual")),
        "auto was not left: {after}"
    );
    assert!(t0.elapsed().as_secs_f64() < 30.0);
    // The link clears: the screen beats again, shows the countdown, and a key stops it.
    s.pause_reading(false);
    pty::wait_for_log(home.path(), "heartbeat is back", 10.0);
    s.wait_for("OPERATOR LOST: landing in", 10);
    s.keys(" ");
    s.wait_for("MANUAL", 5);
    std::thread::sleep(Duration::from_secs(2));
    assert!(!s.screen().contains("OPERATOR LOST"), "{}", s.screen());
    assert!(!pty::log_text(home.path()).contains("kind=Landing"));
    s.keys("Q");
    s.wait_for("Land it, then quit?", 5);
    s.keys("y");
    assert_eq!(s.wait_exit(30), Some(0), "{}", s.screen());
}

#[test]
fn a_terminal_stalled_for_good_still_ends_in_a_landing_and_the_process_exits() {
    let home = tempfile::tempdir().unwrap();
    let a = args(home.path(), "sim", &[]);
    let mut s = Station::start(&strs(&a), home.path(), 100, 30);
    let pid = s.child.process_id().unwrap();
    fly_auto(&mut s);
    // Nobody reads the screen again: its thread blocks in a write and never returns.
    s.pause_reading(true);
    pty::wait_for_log(home.path(), "no heartbeat from the screen", 30.0);
    let log = pty::log_text(home.path());
    let lost = logged_t(&log, "OperatorLost");
    pty::wait_for_log(home.path(), "kind=Landed", GRACE_S + 30.0);
    // The exit guard ends the process 2 s after the flight, the screen thread still stuck.
    assert!(pty::wait_gone(pid, 4.0), "the process outlived its flight");
    let log = pty::log_text(home.path());
    assert!(
        log.contains("the flight has ended but the screen did not"),
        "{log}"
    );
    assert!(logged_t(&log, "Landing") - lost >= GRACE_S - 0.05);
    assert_eq!(s.wait_exit(2), Some(1));
}
