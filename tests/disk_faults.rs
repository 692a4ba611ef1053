//! The memory card, as the real events: an ext4 image on a loop device that is frozen
//! mid-flight (`fsfreeze`), or full. Frozen, it holds the station's home (its log), its
//! recording and its photos while the drone flies: the sticks the Tello emulator
//! receives must follow the operator's keys within 50 ms all the while, Space must still
//! hover, the screen must say the disk is not answering, and once the card thaws the
//! photo taken during the freeze is saved. Full, a photo is held and saved again until
//! there is room, or lost with a word; it is never half written, and a mission never
//! hovers on for it. Needs root, loop devices, mkfs.ext4 and fsfreeze (`scripts/setup`
//! installs e2fsprogs and util-linux).

mod support;

use skyframe::compose::Style;
use skyframe::config::settings::{SaveFailure, StrategyKind};
use skyframe::drone::Stick;
use skyframe::flight::drive::Driver;
use skyframe::flight::{Intent, Mode};
use skyframe::record::photo_queue::PhotoQueue;
use skyframe::record::photos::PhotoStore;
use skyframe::sim::emulate::{Command, Protocol};
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;
use std::path::{Path, PathBuf};
use std::process::Command as Run;
use std::time::{Duration, Instant};
use support::emulator::InProcess;
use support::pty::Station;

/// One emulator at a time: they share the Tello's fixed ports.
static PORTS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn ports() -> std::sync::MutexGuard<'static, ()> {
    PORTS.lock().unwrap_or_else(|e| e.into_inner())
}

/// An ext4 image mounted on a loop device; thawed and unmounted when dropped.
struct Card {
    _dir: tempfile::TempDir,
    mnt: PathBuf,
    frozen: bool,
}

fn run(what: &str, cmd: &mut Run) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed: {}. This test freezes a real filesystem: it needs root, loop \
         devices, mkfs.ext4 and fsfreeze (scripts/setup installs e2fsprogs and util-linux)",
        String::from_utf8_lossy(&out.stderr)
    );
}

impl Card {
    /// A 400 MB card (a recording needs 200 MB free to start).
    fn mount() -> Card {
        Card::of_size("400M")
    }

    fn of_size(size: &str) -> Card {
        let dir = tempfile::tempdir().unwrap();
        let img = dir.path().join("card.img");
        let mnt = dir.path().join("card");
        std::fs::create_dir(&mnt).unwrap();
        run(
            "truncate",
            Run::new("truncate").args(["-s", size]).arg(&img),
        );
        run(
            "mkfs.ext4",
            Run::new("mkfs.ext4")
                .args(["-q", "-F", "-m", "0"])
                .arg(&img),
        );
        run(
            "mount",
            Run::new("mount").args(["-o", "loop"]).arg(&img).arg(&mnt),
        );
        Card {
            _dir: dir,
            mnt,
            frozen: false,
        }
    }

    fn path(&self, sub: &str) -> PathBuf {
        self.mnt.join(sub)
    }

    /// Fills the card to the last byte with `filler`; its path.
    fn fill(&self) -> PathBuf {
        use std::io::Write;
        let path = self.path("filler");
        let mut f = std::fs::File::create(&path).unwrap();
        let chunk = vec![0u8; 64 << 10];
        while f.write_all(&chunk).is_ok() {}
        for _ in 0..64 {
            let _ = f.write_all(&[0u8; 512]);
        }
        let _ = f.sync_all();
        path
    }

    fn freeze(&mut self) {
        run("fsfreeze -f", Run::new("fsfreeze").arg("-f").arg(&self.mnt));
        self.frozen = true;
    }

    fn thaw(&mut self) {
        if self.frozen {
            run("fsfreeze -u", Run::new("fsfreeze").arg("-u").arg(&self.mnt));
            self.frozen = false;
        }
    }
}

impl Drop for Card {
    fn drop(&mut self) {
        if self.frozen {
            let _ = Run::new("fsfreeze").arg("-u").arg(&self.mnt).status();
        }
        let _ = Run::new("umount").arg("-l").arg(&self.mnt).status();
    }
}

/// A key the operator pressed, when, and the stick it should send.
struct Press {
    at: Instant,
    key: &'static str,
    want: Stick,
}

/// The first stick the emulator read at or after `p.at` that is `p.want`; how long
/// after the key it came.
fn latency(log: &[(Instant, Command)], p: &Press) -> Option<Duration> {
    log.iter()
        .filter(|(at, _)| *at >= p.at)
        .find(|(_, c)| matches!(c, Command::Stick(s) if close(s, &p.want)))
        .map(|(at, _)| *at - p.at)
}

fn close(a: &Stick, b: &Stick) -> bool {
    [
        a.throttle - b.throttle,
        a.roll - b.roll,
        a.yaw - b.yaw,
        a.pitch - b.pitch,
    ]
    .iter()
    .all(|d| d.abs() < 0.011)
}

fn stick(axis: &str, v: f64) -> Stick {
    let mut s = Stick::HOVER;
    match axis {
        "pitch" => s.pitch = v,
        "roll" => s.roll = v,
        _ => unreachable!(),
    }
    s
}

fn files(dir: &Path, ending: &str) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(ending))
        .collect()
}

#[test]
fn a_frozen_memory_card_never_delays_a_stick_and_space_still_hovers() {
    let _p = ports();
    let mut card = Card::mount();
    let emu = InProcess::start(Protocol::Tello, "");
    let home = card.path("home");
    std::fs::create_dir_all(&home).unwrap();
    let (rec, photos) = (card.path("recordings"), card.path("photos"));
    let mut s = Station::start(
        &[
            "--link",
            "tello",
            "--addr",
            "127.0.0.1",
            "--preview",
            "ascii",
            "--record",
            "fz",
            "--record-dir",
            rec.to_str().unwrap(),
            "--photos",
            photos.to_str().unwrap(),
        ],
        &home,
        140,
        44,
    );
    s.wait_for("bat ", 20);
    s.keys("A");
    s.wait_for("ARMED", 5);
    s.keys("T");
    s.wait_for("MANUAL", 20);
    s.wait_for("REC", 5);
    std::thread::sleep(Duration::from_millis(800));
    // One press of each key, 0.6 s apart (a press holds 0.3 s, then the drone hovers).
    let keys = [
        ("w", stick("pitch", 0.5)),
        ("d", stick("roll", 0.5)),
        ("s", stick("pitch", -0.5)),
        ("a", stick("roll", -0.5)),
    ];
    let mut presses = Vec::new();
    let mut press = |s: &mut Station, key: &'static str, want: Stick| {
        let at = Instant::now();
        s.keys(key);
        presses.push(Press { at, key, want });
        std::thread::sleep(Duration::from_millis(600));
    };
    for (k, want) in keys {
        press(&mut s, k, want);
    }
    card.freeze();
    let frozen_at = Instant::now();
    // A photo while the card is frozen: taken, held until the card answers.
    s.keys("c");
    for _ in 0..2 {
        for (k, want) in keys {
            press(&mut s, k, want);
        }
    }
    // Space in the middle of a press: the hover goes out at once.
    s.keys("w");
    std::thread::sleep(Duration::from_millis(100));
    press(&mut s, " ", Stick::HOVER);
    s.wait_for("disk not answering", 5);
    let frozen_for = frozen_at.elapsed();
    card.thaw();
    s.keys("L");
    s.wait_for("on the ground", 30);
    s.keys("Q");
    assert_eq!(s.wait_exit(20), Some(0), "{}", s.screen());
    s.assert_restored();
    let log = emu.log.lock().clone();
    let mut worst = Duration::ZERO;
    for p in &presses {
        let took = latency(&log, p).unwrap_or_else(|| {
            panic!(
                "`{}` at {:?} after the freeze: its stick never reached the drone",
                p.key,
                p.at.checked_duration_since(frozen_at)
            )
        });
        worst = worst.max(took);
        assert!(
            took <= Duration::from_millis(50),
            "`{}` reached the drone after {took:?}",
            p.key
        );
    }
    eprintln!(
        "{} presses, card frozen {:.1} s, slowest key to stick {:?}",
        presses.len(),
        frozen_for.as_secs_f64(),
        worst
    );
    // The photo taken while frozen was saved once the card answered, with its sidecar.
    let jpgs = files(&photos, ".jpg");
    assert_eq!(jpgs.len(), 1, "{jpgs:?}");
    assert!(jpgs[0].with_extension("json").is_file());
    // The recording kept what came before the freeze, and says it was stopped.
    let lines = std::fs::read_to_string(rec.join("fz/events.jsonl")).unwrap();
    assert!(
        lines.lines().count() > 30,
        "{} lines",
        lines.lines().count()
    );
    let station_log = std::fs::read_to_string(home.join(".local/state/skyframe/skyframe.log"))
        .unwrap_or_default();
    assert!(
        station_log.contains("skyframe starts"),
        "the log was written before the freeze"
    );
}

/// `skyframe fly --headless --auto --json ARGS` on the simulator; its report, exit code
/// and stderr.
fn headless(args: &[&str], home: &Path) -> (serde_json::Value, Option<i32>, String) {
    let out = Run::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--max-time", "60"])
        .args(args)
        .envs(support::pty::station_env(home))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let r = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {err}"));
    (r, out.status.code(), err)
}

fn details(r: &serde_json::Value, kind: &str) -> Vec<String> {
    r["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == kind)
        .map(|e| e["detail"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn on_a_full_card_the_photo_is_held_then_lost_whole_and_the_mission_lands_at_once() {
    let card = Card::of_size("16M");
    let photos = card.path("photos");
    std::fs::create_dir_all(&photos).unwrap();
    card.fill();
    let home = tempfile::tempdir().unwrap();
    let (r, code, err) = headless(&["--photos", photos.to_str().unwrap()], home.path());
    assert_eq!(code, Some(3), "no photo, landed: {err}");
    assert_eq!(r["captured"], false);
    assert_eq!(r["landed"], true);
    let errors = details(&r, "error");
    assert!(
        errors.iter().any(|e| e.contains("photo not saved")
            && e.contains("No space left")
            && e.contains("held in memory")),
        "{errors:?}"
    );
    assert!(
        errors.iter().any(|e| e.contains("photo lost after")),
        "{errors:?}"
    );
    // It landed right after the shot, not at --max-time.
    let t = |kind: &str| {
        r["events"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["kind"] == kind)
            .and_then(|e| e["t"].as_f64())
            .unwrap_or(f64::NAN)
    };
    assert!(t("landing") - t("converged") < 2.0, "{r:#}");
    // Never half a photo: nothing of it on the card.
    let left: Vec<_> = std::fs::read_dir(&photos).unwrap().flatten().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_photo_held_for_room_is_saved_once_the_card_has_room_again() {
    let _p = ports();
    let card = Card::of_size("16M");
    let photos = card.path("photos");
    std::fs::create_dir_all(&photos).unwrap();
    let filler = card.fill();
    let home = tempfile::tempdir().unwrap();
    let emu = InProcess::start(Protocol::Tello, "");
    let child = Run::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["fly", "--headless", "--auto", "--json", "--link", "tello"])
        .args(["--addr", "127.0.0.1", "--max-time", "40", "--photos"])
        .arg(&photos)
        .envs(support::pty::station_env(home.path()))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The card has no room when the photo is taken: the log says so; then room is made.
    support::pty::wait_for_log(home.path(), "photo not saved", 40.0);
    std::fs::remove_file(filler).unwrap();
    let out = child.wait_with_output().unwrap();
    drop(emu);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["captured"], true, "{r:#}");
    let captured = details(&r, "captured");
    assert!(
        captured.iter().any(|e| e.contains("saved at try")),
        "{captured:?}"
    );
    let jpgs = files(&photos, ".jpg");
    assert_eq!(jpgs.len(), 1);
    assert!(jpgs[0].with_extension("json").is_file());
}

/// A simulated flight in the air under manual, its photos kept on `photos` by a photo
/// queue, with `capture.on_save_failure` = `policy`; after one photo: the mode, and the
/// events.
fn capture_on_a_full_card(policy: SaveFailure, photos: &Path) -> (Mode, Vec<String>) {
    use skyframe::setup::{sim_core, SimFlight, Tuning};
    let flight = SimFlight {
        tuning: Tuning {
            on_save_failure: policy,
            ..Tuning::default()
        },
        ..SimFlight::new(
            Scene::builtin("portrait").unwrap().unwrap(),
            Style::builtin("single-thirds").unwrap(),
            StrategyKind::Servo,
            Detector::Truth,
        )
    };
    let mut core = sim_core(&flight).unwrap();
    let mut queue = PhotoQueue::start(PhotoStore::open(photos).unwrap(), true).unwrap();
    let mut d = Driver::new(&mut core, Some(&mut queue), Vec::new());
    d.give(Intent::Arm);
    d.give(Intent::TakeOff);
    let mut snap = d.step(1.0 / 30.0).unwrap();
    for _ in 0..300 {
        if snap.mode == Mode::Manual {
            break;
        }
        snap = d.step(1.0 / 30.0).unwrap();
    }
    assert_eq!(snap.mode, Mode::Manual);
    for _ in 0..10 {
        d.step(1.0 / 30.0).unwrap();
    }
    d.give(Intent::Capture);
    let snap = d.step(1.0 / 30.0).unwrap();
    let events = d.core().events().iter().map(|e| e.detail.clone()).collect();
    (snap.mode, events)
}

#[test]
fn on_save_failure_retry_flies_on_and_land_lands() {
    let card = Card::of_size("16M");
    let photos = card.path("photos");
    std::fs::create_dir_all(&photos).unwrap();
    card.fill();
    let (mode, events) = capture_on_a_full_card(SaveFailure::Retry, &photos);
    assert_eq!(mode, Mode::Manual, "{events:?}");
    assert!(
        events.iter().any(|e| e.contains("held in memory")),
        "{events:?}"
    );
    let (mode, events) = capture_on_a_full_card(SaveFailure::Land, &photos);
    assert_eq!(mode, Mode::Landing, "{events:?}");
    assert!(
        events
            .iter()
            .any(|e| e.contains("landing (capture.on_save_failure = \"land\")")),
        "{events:?}"
    );
}
