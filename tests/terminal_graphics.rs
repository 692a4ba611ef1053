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
