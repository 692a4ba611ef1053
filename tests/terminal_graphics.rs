//! The preview protocol is found by asking the terminal: a fake terminal in a real pty
//! answers the station's query the way xterm (`-ti vt340`: sixel in DA1, no cell size),
//! kitty, or a terminal that answers nothing would.

mod support;

use std::time::{Duration, Instant};
use support::pty::Station;

/// Starts the station with `--preview auto`; once its query has been written, answers
/// with `answer` (nothing when empty). Returns the station.
fn answered(answer: &str) -> (Station, tempfile::TempDir) {
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let mut s = Station::start(
        &["--preview", "auto", "--photos", photos.to_str().unwrap()],
        home.path(),
        120,
        36,
    );
    let until = Instant::now() + Duration::from_secs(20);
    // The query ends with a status report request, which every terminal answers.
    while !String::from_utf8_lossy(&s.raw.lock().unwrap()).contains("\u{1b}[5n") {
        assert!(Instant::now() < until, "no graphics query was sent");
        std::thread::sleep(Duration::from_millis(5));
    }
    if !answer.is_empty() {
        s.keys(answer);
    }
    (s, home)
}

fn quit(mut s: Station) {
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn an_xterm_that_answers_sixel_but_no_cell_size_gets_sixel() {
    // xterm -ti vt340: DA1 lists 4 (sixel); CSI 16 t is refused, so no answer to it.
    let (s, _home) = answered("\u{1b}[?63;1;2;4;6;9;15;16;22;28c\u{1b}[0n");
    s.wait_for("Preview · sixel", 20);
    // The picture itself goes out as sixel data (DCS ... q).
    let until = Instant::now() + Duration::from_secs(10);
    while !String::from_utf8_lossy(&s.raw.lock().unwrap()).contains("\u{1b}P") {
        assert!(Instant::now() < until, "no sixel data drawn");
        std::thread::sleep(Duration::from_millis(50));
    }
    quit(s);
}

#[test]
fn a_terminal_that_answers_the_kitty_query_gets_kitty() {
    let (s, _home) = answered("\u{1b}_Gi=31;OK\u{1b}\\\u{1b}[?62;4c\u{1b}[6;20;10t\u{1b}[0n");
    s.wait_for("Preview · kitty", 20);
    quit(s);
}

#[test]
fn a_terminal_that_answers_nothing_gets_halfblocks() {
    let (s, _home) = answered("");
    s.wait_for("Preview · halfblocks", 20);
    quit(s);
}

/// A real xterm on a virtual X display (Xvfb), running the station; ended when dropped.
struct Xterm {
    xvfb: std::process::Child,
    xterm: std::process::Child,
}

impl Xterm {
    fn start(home: &std::path::Path, xterm_args: &[&str]) -> Xterm {
        // A display number of our own, free of other tests' and of a desktop's.
        let display = format!(":{}", 50 + std::process::id() % 400);
        let xvfb = std::process::Command::new("Xvfb")
            .args([
                display.as_str(),
                "-screen",
                "0",
                "1280x800x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb (run scripts/setup)");
        std::thread::sleep(Duration::from_millis(500));
        let photos = home.join("photos");
        let mut cmd = std::process::Command::new("xterm");
        cmd.env("DISPLAY", &display)
            .args(xterm_args)
            .args(["-geometry", "130x40", "-e", "env"]);
        for (k, v) in support::pty::station_env(home) {
            if k != "TERM" {
                cmd.arg(format!("{k}={v}"));
            }
        }
        cmd.args([
            env!("CARGO_BIN_EXE_skyframe"),
            "--photos",
            photos.to_str().unwrap(),
        ]);
        let xterm = cmd
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("xterm (run scripts/setup)");
        Xterm { xvfb, xterm }
    }
}

impl Drop for Xterm {
    fn drop(&mut self) {
        for c in [&mut self.xterm, &mut self.xvfb] {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn a_real_xterm_as_vt340_gets_sixel_and_a_plain_xterm_halfblocks() {
    for (args, answers, protocol) in [
        (&["-ti", "vt340"][..], "sixel: true", "protocol=Sixel"),
        (&[][..], "sixel: false", "protocol=Halfblocks"),
    ] {
        let home = tempfile::tempdir().unwrap();
        let _x = Xterm::start(home.path(), args);
        support::pty::wait_for_log(home.path(), "preview protocol", 30.0);
        let log = support::pty::log_text(home.path());
        let line = log
            .lines()
            .find(|l| l.contains("the terminal's graphics"))
            .unwrap();
        assert!(
            line.contains(answers) && line.contains("answered: true"),
            "{args:?}: {line}"
        );
        let chosen = log
            .lines()
            .find(|l| l.contains("preview protocol"))
            .unwrap();
        assert!(chosen.contains(protocol), "{args:?}: {chosen}");
    }
}
