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

/// Whether sixel data (DCS ... q) went out after byte `from` of the station's output.
fn sixel_after(s: &Station, from: usize) -> bool {
    String::from_utf8_lossy(&s.raw.lock().unwrap()[from..]).contains("\u{1b}P")
}

#[test]
fn the_help_over_a_sixel_preview_is_not_drawn_over_by_the_picture() {
    // A terminal draws a sixel picture over its text cells: while the help is up the
    // station sends no picture; closed, the picture is back. The help's last line is
    // whole, not cut at the popup's edge.
    let (mut s, _home) = answered("\u{1b}[?63;1;2;4;6;9;15;16;22;28c\u{1b}[0n");
    s.wait_for("Preview · sixel", 20);
    let until = Instant::now() + Duration::from_secs(10);
    while !sixel_after(&s, 0) {
        assert!(Instant::now() < until, "no sixel data drawn");
        std::thread::sleep(Duration::from_millis(50));
    }
    s.keys("?");
    s.wait_for("any key closes this; Space/Esc still aborts", 10);
    let from = s.raw.lock().unwrap().len();
    // Five previews a second are made; two seconds would carry ten pictures.
    std::thread::sleep(Duration::from_secs(2));
    assert!(!sixel_after(&s, from), "a picture was drawn over the help");
    s.keys("x");
    let from = s.raw.lock().unwrap().len();
    let until = Instant::now() + Duration::from_secs(10);
    while !sixel_after(&s, from) {
        assert!(Instant::now() < until, "no picture once the help closed");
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
    /// `xterm_args` then `-geometry geometry`; the screen is `screen` (WxHxD), and Xvfb
    /// keeps it as an XWD file in `fbdir` when given.
    fn start(
        home: &std::path::Path,
        xterm_args: &[&str],
        geometry: &str,
        screen: &str,
        fbdir: Option<&std::path::Path>,
    ) -> Xterm {
        // A display number of our own, free of other tests' and of a desktop's.
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let display = format!(":{}", 50 + (std::process::id() * 2 + n) % 400);
        let mut xvfb = std::process::Command::new("Xvfb");
        xvfb.args([display.as_str(), "-screen", "0", screen, "-nolisten", "tcp"]);
        if let Some(dir) = fbdir {
            xvfb.arg("-fbdir").arg(dir);
        }
        let xvfb = xvfb
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb (run scripts/setup)");
        std::thread::sleep(Duration::from_millis(500));
        let photos = home.join("photos");
        let mut cmd = std::process::Command::new("xterm");
        cmd.env("DISPLAY", &display)
            .args(xterm_args)
            .args(["-geometry", geometry, "-e", "env"]);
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
        let _x = Xterm::start(home.path(), args, "130x40", "1280x800x24", None);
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

/// The screen Xvfb keeps in an XWD file (`-fbdir`): width, height and 32-bit pixels.
fn screen_pixels(fbdir: &std::path::Path) -> (usize, usize, Vec<u32>) {
    let bytes = std::fs::read(fbdir.join("Xvfb_screen0")).expect("Xvfb's screen file");
    let field = |i: usize| u32::from_be_bytes(bytes[i * 4..i * 4 + 4].try_into().unwrap());
    // XWD header fields: 0 header size, 4 width, 5 height, 11 bits per pixel, 12 bytes
    // per line, 19 colour map entries (12 bytes each) after the header.
    let (header, w, h) = (field(0) as usize, field(4) as usize, field(5) as usize);
    let (bpp, line, ncolors) = (field(11), field(12) as usize, field(19) as usize);
    assert_eq!(bpp, 32, "a 24-bit screen keeps 32-bit pixels");
    let start = header + ncolors * 12;
    let px = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let i = start + y * line + x * 4;
            u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) & 0x00ff_ffff
        })
        .collect();
    (w, h, px)
}

/// A number after `key` in `line` (`width: 8`).
fn number_after(line: &str, key: &str) -> usize {
    line.split(key)
        .nth(1)
        .and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no {key} in {line}"))
}

/// Runs the station in a real xterm as `-ti vt340` with 9-pt DejaVu Sans Mono, `cols` x
/// `rows`, and reads Xvfb's screen until the preview panel's cells 2..18 across and 3..8
/// down (inside the picture at every size) are mostly not the terminal's background, or
/// 30 s pass. Returns the share of them that is background, and the graphics log line.
fn sixel_background_share(cols: usize, rows: usize) -> (f64, String) {
    let home = tempfile::tempdir().unwrap();
    let fb = tempfile::tempdir().unwrap();
    let args = ["-ti", "vt340", "-fa", "DejaVu Sans Mono", "-fs", "9"];
    let _x = Xterm::start(
        home.path(),
        &args,
        &format!("{cols}x{rows}+0+0"),
        "2600x1300x24",
        Some(fb.path()),
    );
    support::pty::wait_for_log(home.path(), "preview protocol", 30.0);
    let log = support::pty::log_text(home.path());
    let answers = log
        .lines()
        .find(|l| l.contains("the terminal's graphics"))
        .unwrap()
        .to_string();
    let chosen = log
        .lines()
        .find(|l| l.contains("preview protocol"))
        .unwrap();
    assert!(chosen.contains("protocol=Sixel"), "{chosen}");
    let (cell_w, cell_h) = (
        number_after(chosen, "width: "),
        number_after(chosen, "height: "),
    );
    let until = Instant::now() + Duration::from_secs(30);
    let mut share = 1.0;
    while Instant::now() < until {
        std::thread::sleep(Duration::from_millis(500));
        let (w, h, px) = screen_pixels(fb.path());
        assert!(w >= cols * cell_w && h >= rows * cell_h, "screen {w}x{h}");
        // The terminal's background: the commonest colour in its window.
        let mut counts = std::collections::HashMap::new();
        for y in (0..rows * cell_h).step_by(3) {
            for x in (0..cols * cell_w).step_by(3) {
                *counts.entry(px[y * w + x]).or_insert(0usize) += 1;
            }
        }
        let bg = counts.into_iter().max_by_key(|(_, n)| *n).unwrap().0;
        let region: Vec<u32> = (3 * cell_h..8 * cell_h)
            .flat_map(|y| (2 * cell_w..18 * cell_w).map(move |x| (x, y)))
            .map(|(x, y)| px[y * w + x])
            .collect();
        share = region.iter().filter(|p| **p == bg).count() as f64 / region.len() as f64;
        if share < 0.2 {
            break;
        }
    }
    (share, answers)
}

#[test]
fn a_sixel_preview_wider_than_xterms_largest_sixel_is_drawn_within_it() {
    // 260 columns of DejaVu Sans Mono at 9 pt are 8 px each: the preview panel is about
    // 1100 px wide, beyond xterm's maxGraphicSize (1000x1000), which drops a larger image
    // without a word. Kept within the size xterm tells (XTSMGRAPHICS), it shows.
    let (share, answers) = sixel_background_share(260, 70);
    assert!(
        answers.contains("sixel_max: Some((1000, 1000))"),
        "{answers}"
    );
    assert!(
        share < 0.2,
        "the preview panel stayed blank: {:.0} % of it is the background",
        share * 100.0
    );
}

#[test]
fn the_sixel_preview_is_drawn_at_80x24_200x55_and_300x80() {
    // The compact screen, a panel just under xterm's limit, and one far over it.
    for (cols, rows) in [(80, 24), (200, 55), (300, 80)] {
        let (share, _) = sixel_background_share(cols, rows);
        assert!(
            share < 0.2,
            "{cols}x{rows}: the preview panel stayed blank: {:.0} % of it is the background",
            share * 100.0
        );
    }
}
