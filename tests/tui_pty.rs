//! The real ground station in a real pseudo-terminal: fly a whole sortie by keys, and
//! check the terminal is restored however the program ends (quit, SIGTERM, SIGHUP).

mod support;

use skyframe::sim::emulate::{Command, Protocol};
use support::emulator::InProcess;
use support::pty::Station;

fn station(home: &std::path::Path, extra: &[&str]) -> Station {
    let photos = home.join("photos");
    let mut args = vec!["--preview", "ascii", "--photos", photos.to_str().unwrap()];
    args.extend_from_slice(extra);
    Station::start(&args, home, 100, 30)
}

/// Arms and takes off by keys; returns once the drone hovers under manual control.
fn take_off(s: &mut Station) {
    s.wait_for("DISARMED", 20);
    // The battery shows once the drone's telemetry has come (a real link takes a moment).
    s.wait_for("bat ", 20);
    s.keys("A");
    s.wait_for("ARMED", 5);
    s.keys("T");
    s.wait_for("MANUAL", 20);
}

#[test]
fn take_off_auto_abort_land_quit_and_the_terminal_is_restored() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    take_off(&mut s);
    s.keys("f");
    s.wait_for("AUTO", 5);
    // Let the search fly for a moment, then abort.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    s.keys(" ");
    s.wait_for("MANUAL · manual", 5);
    s.wait_for("abort: hovering", 5);
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0), "{}", s.screen());
    s.assert_restored();
}

#[test]
fn quit_while_flying_asks_then_lands_first() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    take_off(&mut s);
    s.keys("Q");
    s.wait_for("Land it, then quit?", 5);
    s.keys("y");
    s.wait_for("LANDING", 5);
    assert_eq!(s.wait_exit(30), Some(0), "{}", s.screen());
    s.assert_restored();
}

#[test]
fn sigterm_lands_then_restores_the_terminal() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    take_off(&mut s);
    s.signal("TERM");
    s.wait_for("SIGTERM: landing, then quitting", 5);
    assert_eq!(s.wait_exit(30), Some(0), "{}", s.screen());
    s.assert_restored();
}

#[test]
fn sighup_means_operator_lost_hover_then_land_after_the_grace() {
    let home = tempfile::tempdir().unwrap();
    let profile = home.path().join("quick.toml");
    std::fs::write(
        &profile,
        "base = \"sim\"\n[failsafe]\noperator_lost_grace_s = 2.0\n",
    )
    .unwrap();
    let mut s = station(home.path(), &["--profile", profile.to_str().unwrap()]);
    take_off(&mut s);
    s.keys("f");
    s.wait_for("AUTO", 5);
    let t0 = std::time::Instant::now();
    s.signal("HUP");
    // The process keeps flying the drone down: it ends only once landed, with exit 1.
    assert_eq!(s.wait_exit(40), Some(1));
    assert!(
        t0.elapsed().as_secs_f64() >= 2.0,
        "landed before the grace period was over"
    );
    s.assert_restored();
}

/// The two tests on the Tello's fixed ports take turns.
static TELLO_PORTS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn quick_tello_profile(home: &std::path::Path) -> std::path::PathBuf {
    let profile = home.join("quick.toml");
    std::fs::write(
        &profile,
        "base = \"tello\"\n[failsafe]\noperator_lost_grace_s = 2.0\nlanding_give_up_s = 5.0\n",
    )
    .unwrap();
    profile
}

#[test]
fn sigterm_with_the_link_gone_stops_waiting_for_the_landing_after_the_profile_s_time() {
    let _p = TELLO_PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let mut emu = InProcess::start(Protocol::Tello, "");
    let home = tempfile::tempdir().unwrap();
    let profile = quick_tello_profile(home.path());
    let mut s = station(
        home.path(),
        &[
            "--link",
            "tello",
            "--addr",
            "127.0.0.1",
            "--profile",
            profile.to_str().unwrap(),
        ],
    );
    take_off(&mut s);
    emu.stop();
    s.wait_for("link_lost", 5);
    let t0 = std::time::Instant::now();
    s.signal("TERM");
    assert_eq!(s.wait_exit(30), Some(1), "{}", s.screen());
    assert!(t0.elapsed().as_secs_f64() >= 3.0, "gave up too soon");
    s.assert_restored();
    assert!(
        s.screen().contains("did not confirm its landing within"),
        "{}",
        s.screen()
    );
    assert!(
        s.screen().contains("skyframe: the log is"),
        "an abnormal ending names the log: {}",
        s.screen()
    );
}

#[test]
fn the_motors_are_cut_only_once_the_operator_confirms_on_the_tello_emulator() {
    let _p = TELLO_PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let mut emu = InProcess::start(Protocol::Tello, "");
    let log = emu.log.clone();
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &["--link", "tello", "--addr", "127.0.0.1"]);
    take_off(&mut s);
    let cut = |log: &skyframe::sim::emulate::CommandLog| {
        log.lock().iter().any(|(_, c)| *c == Command::Emergency)
    };
    // Asked, then declined: still flying, nothing cut.
    s.keys("!");
    s.wait_for("Cut the motors now?", 5);
    s.keys("n");
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert!(s.screen().contains("MANUAL"), "{}", s.screen());
    assert!(!cut(&log), "the motors were cut without a yes");
    // Asked, then an abort: the abort wins and closes the dialog.
    s.keys("!");
    s.wait_for("Cut the motors now?", 5);
    s.keys(" ");
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert!(!s.screen().contains("Cut the motors now?"));
    assert!(!cut(&log));
    // Asked and confirmed: the drone is told.
    s.keys("!");
    s.wait_for("Cut the motors now?", 5);
    s.keys("y");
    s.wait_for("EMERGENCY", 5);
    let until = std::time::Instant::now() + std::time::Duration::from_secs(3);
    while !cut(&log) && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(cut(&log), "the emulator never read `emergency`");
    s.keys("Q");
    let _ = s.wait_exit(20);
    emu.stop();
}

#[test]
fn sighup_over_the_tello_emulator_hovers_at_once_then_lands_after_the_grace() {
    let _p = TELLO_PORTS.lock().unwrap_or_else(|e| e.into_inner());
    let mut emu = InProcess::start(Protocol::Tello, "");
    let log = emu.log.clone();
    let home = tempfile::tempdir().unwrap();
    let profile = quick_tello_profile(home.path());
    let mut s = station(
        home.path(),
        &[
            "--link",
            "tello",
            "--addr",
            "127.0.0.1",
            "--profile",
            profile.to_str().unwrap(),
        ],
    );
    take_off(&mut s);
    s.keys("w");
    std::thread::sleep(std::time::Duration::from_millis(100));
    let t0 = std::time::Instant::now();
    s.signal("HUP");
    assert_eq!(s.wait_exit(40), Some(1), "ends once landed");
    s.assert_restored();
    emu.stop();
    let after = support::emulator::commands_since(&log, t0);
    let land = after
        .iter()
        .find(|(_, c)| *c == Command::Land)
        .map(|(t, _)| *t)
        .expect("the drone was told to land");
    assert!(
        land >= 2.0,
        "landed {land:.2} s after SIGHUP, before the grace"
    );
    let sticks: Vec<&(f64, Command)> = after
        .iter()
        .filter(|(t, c)| *t < land && matches!(c, Command::Stick(_)))
        .collect();
    assert!(
        !sticks.is_empty(),
        "the command stream went on during the grace"
    );
    // The manual push may still be in flight for a moment; from the first hover on,
    // nothing but hover until the landing.
    let first_hover = sticks
        .iter()
        .position(|(_, c)| matches!(c, Command::Stick(s) if s.is_hover()))
        .expect("a hover after SIGHUP");
    assert!(sticks[first_hover..]
        .iter()
        .all(|(_, c)| matches!(c, Command::Stick(s) if s.is_hover())));
}

#[test]
fn a_terminal_too_small_gets_a_message_and_keys_still_work() {
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let mut s = Station::start(
        &["--preview", "ascii", "--photos", photos.to_str().unwrap()],
        home.path(),
        60,
        20,
    );
    s.wait_for("Terminal too small", 20);
    s.wait_for("60x20", 1);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn resizing_below_the_minimum_and_back_redraws_the_layout() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    s.wait_for("Telemetry", 20);
    s.resize(70, 20);
    s.wait_for("Terminal too small", 5);
    s.wait_for("70x20", 1);
    s.resize(160, 48);
    s.wait_for("E over time", 5);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn r_records_from_the_ground_station_and_the_recording_replays() {
    let home = tempfile::tempdir().unwrap();
    let recs = home.path().join("recs");
    let mut s = station(home.path(), &["--record-dir", recs.to_str().unwrap()]);
    take_off(&mut s);
    s.keys("r");
    s.wait_for("● REC", 5);
    std::thread::sleep(std::time::Duration::from_millis(2500));
    s.keys("r");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while s.screen().contains("● REC") {
        assert!(std::time::Instant::now() < until, "recording did not stop");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
    let dirs: Vec<_> = std::fs::read_dir(&recs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["replay", dirs[0].to_str().unwrap(), "--headless", "--json"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        r["frames"].as_u64().unwrap() >= 15,
        "about 2.5 s at 10 frames a second: {r}"
    );
    assert_eq!(r["warning"], serde_json::Value::Null);
}

#[test]
fn the_replay_screen_plays_pauses_steps_seeks_and_quits() {
    let home = tempfile::tempdir().unwrap();
    let sample = format!(
        "{}/recordings/portrait-single-thirds",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut s = Station::start(
        &["replay", &sample, "--preview", "ascii", "--speed", "0.5"],
        home.path(),
        160,
        48,
    );
    s.wait_for("replay:portrait", 20);
    s.wait_for("▶ 0.50x", 5);
    s.wait_for("E rec", 5);
    s.keys(" ");
    s.wait_for("⏸ 0.50x", 5);
    let frame = |screen: &str| -> u64 {
        let at = screen.find('#').expect("a frame number");
        screen[at + 1..]
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .collect::<String>()
            .parse()
            .unwrap()
    };
    let before = frame(&s.screen());
    s.keys("\u{1b}[C"); // Right: one frame on
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while frame(&s.screen()) == before {
        assert!(
            std::time::Instant::now() < until,
            "no step from frame {before}"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let stepped = frame(&s.screen());
    s.keys("]");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while frame(&s.screen()) <= stepped + 60 {
        assert!(
            std::time::Instant::now() < until,
            "no seek past frame {stepped}"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    s.keys("+");
    s.wait_for("⏸ 1.00x", 5);
    s.wait_for("E rec", 1);
    s.keys("q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

/// The Scores panel's E on screen: the word after `E` at the start of a panel row.
fn scores_e(screen: &str) -> Option<String> {
    screen.lines().find_map(|l| {
        let at = l.find("│E ")?;
        l[at + "│E ".len()..]
            .split_whitespace()
            .next()
            .map(String::from)
    })
}

#[test]
fn the_replay_screen_shows_today_s_and_the_recorded_scores_while_playing() {
    let home = tempfile::tempdir().unwrap();
    let sample = format!(
        "{}/recordings/portrait-single-thirds",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Station::start(
        &["replay", &sample, "--preview", "ascii"],
        home.path(),
        160,
        48,
    );
    s.wait_for("today's line, recorded dots", 20);
    let until = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while scores_e(&s.screen()).is_none_or(|e| e == "-") {
        assert!(std::time::Instant::now() < until, "no E:\n{}", s.screen());
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // Playing on: every look at the screen has a score, today's and the recorded one.
    let mut frames = std::collections::BTreeSet::new();
    for _ in 0..30 {
        let screen = s.screen();
        if !screen.contains("▶") {
            break; // the end of the recording
        }
        let e = scores_e(&screen).unwrap_or_default();
        assert!(
            e.parse::<f64>().is_ok(),
            "E is {e:?} while playing:\n{screen}"
        );
        let status = screen.lines().find(|l| l.contains("E rec")).unwrap();
        let now = status.split("now ").nth(1).unwrap_or_default();
        assert!(
            now.split_whitespace()
                .next()
                .unwrap_or("-")
                .parse::<f64>()
                .is_ok(),
            "{status}"
        );
        if let Some(at) = status.find('#') {
            frames.insert(status[at..].split_whitespace().next().unwrap().to_string());
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(frames.len() >= 3, "it played on: {frames:?}");
    let mut s = s;
    s.keys("q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn the_replay_screen_says_which_frame_vision_could_not_see() {
    let home = tempfile::tempdir().unwrap();
    let copy = tempfile::tempdir().unwrap();
    let sample =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/portrait-single-thirds");
    let rec = copy.path().join("rec");
    std::fs::create_dir_all(rec.join("frames")).unwrap();
    for name in ["recording.json", "events.jsonl"] {
        std::fs::copy(sample.join(name), rec.join(name)).unwrap();
    }
    for e in std::fs::read_dir(sample.join("frames")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), rec.join("frames").join(e.file_name())).unwrap();
    }
    // The first kept frame is not a JPEG at all: the rest of the recording is whole.
    std::fs::write(rec.join("frames/000001.jpg"), b"not a jpeg").unwrap();
    let mut s = Station::start(
        &[
            "replay",
            rec.to_str().unwrap(),
            "--preview",
            "ascii",
            "--speed",
            "0.5",
        ],
        home.path(),
        160,
        48,
    );
    s.wait_for("replay:portrait", 20);
    // The log keeps which frame could not be seen, and why.
    s.wait_for("000001.jpg", 10);
    s.keys(" ");
    s.wait_for("⏸ 0.50x", 5);
    s.keys("[");
    s.wait_for("#1 ", 5);
    s.wait_for("vision cannot see this frame", 5);
    // Stepping on, the next frame is seen and scored again.
    s.keys("\u{1b}[C");
    s.wait_for("#9 ", 5);
    s.wait_for("E rec", 5);
    let screen = s.screen();
    assert!(!screen.contains("vision cannot see this frame"), "{screen}");
    s.keys("q");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn f_during_the_climb_is_queued_and_auto_starts_at_the_hover() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    s.wait_for("DISARMED", 20);
    s.wait_for("bat ", 20);
    s.keys("A");
    s.wait_for("ARMED", 5);
    s.keys("T");
    s.wait_for("TAKING OFF", 5);
    s.keys("f");
    s.wait_for("auto queued", 5);
    s.wait_for("AUTO", 20);
    s.wait_for("flying", 1);
    s.keys(" ");
    s.wait_for("MANUAL", 5);
    s.keys("L");
    s.wait_for("LANDING", 5);
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
}

#[test]
fn the_log_keeps_intents_events_and_modes_at_info_and_only_warnings_at_warn() {
    let home = tempfile::tempdir().unwrap();
    let mut s = station(home.path(), &[]);
    take_off(&mut s);
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    let log = support::pty::log_text(home.path());
    for line in [
        "skyframe starts",
        "intent=Arm",
        "intent=TakeOff",
        "kind=Takeoff",
        "mode=Manual",
        "intent=Land",
        "kind=Landed",
        "link health",
        "skyframe ends",
    ] {
        assert!(log.contains(line), "no {line:?} in the log:\n{log}");
    }
    assert!(!log.contains("\u{1b}["), "colour codes in the log file");
    // At warn, none of that; the screen showed nothing of the log either way.
    let quiet = tempfile::tempdir().unwrap();
    let mut s = station(quiet.path(), &["--log-level", "warn"]);
    take_off(&mut s);
    assert!(!s.screen().contains("INFO"), "the log reached the screen");
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0));
    let log = support::pty::log_text(quiet.path());
    assert!(!log.contains("intent=") && !log.contains(" INFO "), "{log}");
}

#[test]
fn a_bad_user_style_file_is_refused_before_the_flight_not_on_its_key() {
    let home = tempfile::tempdir().unwrap();
    let styles = home.path().join(".config/skyframe/styles");
    std::fs::create_dir_all(&styles).unwrap();
    std::fs::write(styles.join("group.toml"), "[weights]\nvb = -1\n").unwrap();
    let mut s = station(home.path(), &[]);
    assert_eq!(s.wait_exit(20), Some(2), "{}", s.screen());
    let screen = s.screen();
    assert!(
        screen.contains("group.toml") && screen.contains("weights.vb"),
        "{screen}"
    );
}

#[test]
fn photos_are_counted_with_their_folder_in_the_events_and_at_the_end() {
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    let mut s = Station::start(
        &["--preview", "ascii", "--photos", photos.to_str().unwrap()],
        home.path(),
        200,
        50,
    );
    take_off(&mut s);
    let folder = format!("{}/", photos.display());
    s.keys("c");
    s.wait_for(&format!("photo 1 in {folder}: skyframe-"), 10);
    s.keys("c");
    s.wait_for(&format!("photo 2 in {folder}: skyframe-"), 10);
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0), "{}", s.screen());
    s.wait_for(&format!("skyframe: landed, bye; 2 photos in {folder}"), 5);
}

#[test]
fn the_photo_review_lists_this_flight_s_and_earlier_photos_and_the_drone_still_answers() {
    let home = tempfile::tempdir().unwrap();
    let photos = home.path().join("photos");
    // An earlier flight's photo, from a headless flight into the same folder.
    let earlier = std::process::Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args([
            "fly",
            "--headless",
            "--auto",
            "--detector",
            "truth",
            "--photos",
        ])
        .arg(&photos)
        .envs(support::pty::station_env(home.path()))
        .output()
        .unwrap();
    assert_eq!(earlier.status.code(), Some(0), "{earlier:?}");
    let mut s = Station::start(
        &["--preview", "ascii", "--photos", photos.to_str().unwrap()],
        home.path(),
        160,
        48,
    );
    take_off(&mut s);
    s.keys("c");
    s.wait_for("photo 1 in", 10);
    s.keys("v");
    s.wait_for("Photos · 1 this flight, 2 in all", 10);
    s.wait_for("j/k move", 5);
    let newest = s.screen();
    assert!(newest.contains("Photo · ascii · skyframe-"), "{newest}");
    // The selected photo is drawn in the preview mode (ASCII: characters, not a word).
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while s.screen().contains("drawing…") {
        assert!(
            std::time::Instant::now() < until,
            "not drawn:\n{}",
            s.screen()
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let title = |screen: &str| {
        screen
            .lines()
            .find_map(|l| l.split("Photo · ascii · ").nth(1))
            .map(|t| t.split_whitespace().next().unwrap_or("").to_string())
    };
    let first = title(&newest).unwrap();
    s.keys("j");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while title(&s.screen()).as_deref() == Some(first.as_str()) {
        assert!(
            std::time::Instant::now() < until,
            "j did not move:\n{}",
            s.screen()
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // Abort wins with the review open: it closes, and the drone hovers under the
    // operator's hand.
    s.keys(" ");
    s.wait_for("Telemetry", 5);
    s.wait_for("MANUAL", 5);
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0), "{}", s.screen());
    s.assert_restored();
}

#[test]
fn coaching_on_a_key_draws_the_advice_on_the_preview_and_the_map_over_a_real_flight() {
    let home = tempfile::tempdir().unwrap();
    let mut s = Station::start(&["--preview", "ascii"], home.path(), 160, 48);
    take_off(&mut s);
    s.wait_for("map · N↑", 5);
    s.keys("h");
    s.wait_for("coaching on", 5);
    // The portrait's subject is in view after the take-off: a move or "hold here".
    let until = std::time::Instant::now() + std::time::Duration::from_secs(10);
    loop {
        let screen = s.screen();
        let advised = screen.contains("coach: ") && screen.contains("→ E ");
        if advised && screen.contains('◎') || screen.contains("● hold here · E ") {
            break;
        }
        assert!(std::time::Instant::now() < until, "no advice:\n{screen}");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    assert!(
        s.screen().contains("MANUAL"),
        "coaching never leaves manual"
    );
    s.keys("h");
    s.wait_for("coaching off", 5);
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while s.screen().contains("coach: ") || s.screen().contains("hold here") {
        assert!(std::time::Instant::now() < until, "{}", s.screen());
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(10), Some(0), "{}", s.screen());
    s.assert_restored();
}
/// The rows of the ASCII preview's picture on screen: the lines of the Preview panel made
/// of the picture's characters only (not a word such as "drawing…").
fn preview_rows(screen: &str) -> usize {
    let mut lines = screen
        .lines()
        .skip_while(|l| !l.contains("Preview · ascii"));
    lines.next();
    lines
        .map_while(|l| l.strip_prefix('│'))
        .map(|l| l.split('│').next().unwrap_or("").trim_end())
        .filter(|row| !row.is_empty() && row.chars().all(|c| " .:-=+*#%@O~xX".contains(c)))
        .count()
}

/// The replay screen on the sample portrait recording, at 120x36 with the ASCII preview.
fn replay_sample(home: &std::path::Path) -> Station {
    let sample = format!(
        "{}/recordings/portrait-single-thirds",
        env!("CARGO_MANIFEST_DIR")
    );
    Station::start(&["replay", &sample, "--preview", "ascii"], home, 120, 36)
}

#[test]
fn the_replay_screen_answers_a_resize_and_a_sighup_restores_the_terminal() {
    let home = tempfile::tempdir().unwrap();
    let mut s = replay_sample(home.path());
    s.wait_for("replay:portrait", 20);
    // Paused, nothing on screen changes by itself: what follows is the resize's doing.
    s.keys(" ");
    s.wait_for("⏸ 1.00x", 5);
    let wait_rows = |s: &Station, more_than: usize| -> usize {
        let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
        loop {
            let rows = preview_rows(&s.screen());
            if rows > more_than {
                return rows;
            }
            assert!(
                std::time::Instant::now() < until,
                "the preview has {rows} rows, not more than {more_than}:\n{}",
                s.screen()
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    };
    let small = wait_rows(&s, 0);
    s.resize(70, 20);
    s.wait_for("Terminal too small", 5);
    s.wait_for("70x20", 1);
    // Bigger than at the start: the preview is asked for again, for the bigger panel,
    // and fills it (the first one, drawn again, would keep its rows).
    s.resize(160, 48);
    let big = wait_rows(&s, small);
    assert!(s.screen().contains("⏸ 1.00x"), "{}", s.screen());
    eprintln!("preview rows: {small} at 120x36, {big} at 160x48");
    // The terminal hangs up: the replay ends quietly, and the terminal is as it was.
    s.signal("HUP");
    assert_eq!(s.wait_exit(10), Some(0));
    s.assert_restored();
}

#[test]
fn closing_the_terminal_ends_the_replay_quietly() {
    let home = tempfile::tempdir().unwrap();
    let mut s = replay_sample(home.path());
    s.wait_for("replay:portrait", 20);
    // Every copy of the master closed: SIGHUP, and the key thread's reads end.
    s.hang_up();
    assert_eq!(s.wait_exit(10), Some(0));
    let log = support::pty::log_text(home.path());
    assert!(log.contains("the screen ends"), "{log}");
}
