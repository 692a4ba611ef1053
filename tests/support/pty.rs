//! The real binary in a real pseudo-terminal, its screen read back through a vt100
//! parser, so that TUI tests see what an operator would see.

use portable_pty::{native_pty_system, Child, CommandBuilder, MasterPty, PtySize};
use std::io::{Read, Write};
use std::os::fd::{FromRawFd, OwnedFd};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A running ground station in a pty.
pub struct Station {
    /// The terminal as drawn.
    pub parser: Arc<Mutex<vt100::Parser>>,
    /// Every byte the program wrote.
    pub raw: Arc<Mutex<Vec<u8>>>,
    writer: Option<Box<dyn Write + Send>>,
    /// The process.
    pub child: Box<dyn Child + Send + Sync>,
    master: Option<Box<dyn MasterPty + Send>>,
    tty_name: Option<std::path::PathBuf>,
    stop_reading: Arc<AtomicBool>,
    paused: Arc<AtomicBool>,
    reader: Option<JoinHandle<()>>,
}

impl Station {
    /// Starts `skyframe ARGS` in a `cols x rows` pty with HOME (and so every config
    /// folder) in `home`.
    pub fn start(args: &[&str], home: &Path, cols: u16, rows: u16) -> Station {
        let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_skyframe"));
        cmd.args(args);
        Self::spawn(cmd, home, cols, rows)
    }

    /// Starts `cmd` (any program: `ssh`, `tmux attach`) in a `cols x rows` pty, with a
    /// clean environment whose HOME and config folders are in `home`.
    pub fn spawn(mut cmd: CommandBuilder, home: &Path, cols: u16, rows: u16) -> Station {
        let pair = native_pty_system()
            .openpty(PtySize {
                rows,
                cols,
                pixel_width: 0,
                pixel_height: 0,
            })
            .expect("a pty");
        cmd.env_clear();
        for (k, v) in station_env(home) {
            cmd.env(k, v);
        }
        cmd.env("TERM", "xterm-256color");
        cmd.env("PATH", std::env::var("PATH").unwrap_or_default());
        cmd.cwd(home);
        let child = pair.slave.spawn_command(cmd).expect("spawn skyframe");
        drop(pair.slave);
        let parser = Arc::new(Mutex::new(vt100::Parser::new(rows, cols, 0)));
        let raw = Arc::new(Mutex::new(Vec::new()));
        // Our own duplicate of the master, read with poll(2) so that `hang_up` can stop
        // the reader and really close every copy of the master.
        let fd = pair.master.as_raw_fd().expect("the master's fd");
        // Close-on-exec, or every program spawned later would hold the master open.
        let dup = unsafe { libc::fcntl(fd, libc::F_DUPFD_CLOEXEC, 0) };
        assert!(dup >= 0, "dup the master");
        let mut reader = std::fs::File::from(unsafe { OwnedFd::from_raw_fd(dup) });
        let (p, r) = (parser.clone(), raw.clone());
        let stop_reading = Arc::new(AtomicBool::new(false));
        let stop = stop_reading.clone();
        let paused = Arc::new(AtomicBool::new(false));
        let pause = paused.clone();
        let reader = std::thread::spawn(move || {
            let mut buf = [0u8; 8192];
            while !stop.load(Ordering::SeqCst) {
                if pause.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(20));
                    continue;
                }
                let mut pfd = libc::pollfd {
                    fd: dup,
                    events: libc::POLLIN,
                    revents: 0,
                };
                if unsafe { libc::poll(&mut pfd, 1, 50) } <= 0 {
                    continue;
                }
                match reader.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => {
                        p.lock().unwrap().process(&buf[..n]);
                        r.lock().unwrap().extend_from_slice(&buf[..n]);
                    }
                }
            }
        });
        let writer = pair.master.take_writer().unwrap();
        let tty_name = pair.master.tty_name();
        Station {
            parser,
            raw,
            writer: Some(writer),
            child,
            master: Some(pair.master),
            tty_name,
            stop_reading,
            paused,
            reader: Some(reader),
        }
    }

    /// Stops (or resumes) reading what the program writes, as a stalled SSH link does:
    /// once the pty's buffer is full, the program's writes block.
    pub fn pause_reading(&self, paused: bool) {
        self.paused.store(paused, Ordering::SeqCst);
    }

    /// The terminal goes away for real, as when an SSH session drops or a window is
    /// closed: every copy of the pty's master is closed. The kernel then hangs up the
    /// program's side (SIGHUP to its session, EOF/EIO on its reads).
    pub fn hang_up(&mut self) {
        self.stop_reading.store(true, Ordering::SeqCst);
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
        self.writer = None;
        self.master = None;
    }

    /// Resizes the terminal (the program gets SIGWINCH).
    pub fn resize(&self, cols: u16, rows: u16) {
        self.master
            .as_ref()
            .expect("the terminal is open")
            .resize(PtySize {
                rows,
                cols,
                pixel_width: 0,
                pixel_height: 0,
            })
            .unwrap();
        self.parser
            .lock()
            .unwrap()
            .screen_mut()
            .set_size(rows, cols);
    }

    /// The screen's text.
    pub fn screen(&self) -> String {
        self.parser.lock().unwrap().screen().contents()
    }

    /// Types `keys`.
    pub fn keys(&mut self, keys: &str) {
        let w = self.writer.as_mut().expect("the terminal is open");
        w.write_all(keys.as_bytes()).unwrap();
        w.flush().unwrap();
    }

    /// Waits until the screen shows `text`; panics with the screen after `secs`.
    pub fn wait_for(&self, text: &str, secs: u64) {
        let until = Instant::now() + Duration::from_secs(secs);
        while Instant::now() < until {
            if self.screen().contains(text) {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("no {text:?} on screen after {secs} s:\n{}", self.screen());
    }

    /// Waits for the process to end; its exit code (None: still running after `secs`).
    pub fn wait_exit(&mut self, secs: u64) -> Option<u32> {
        let until = Instant::now() + Duration::from_secs(secs);
        while Instant::now() < until {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status.exit_code());
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// Sends a signal (`HUP`, `TERM`) to the process.
    pub fn signal(&self, name: &str) {
        let pid = self.child.process_id().expect("a pid");
        let ok = std::process::Command::new("kill")
            .arg(format!("-{name}"))
            .arg(pid.to_string())
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill -{name} {pid}");
    }

    /// Whether the terminal is back as it was: main screen, cursor shown, and the line
    /// discipline cooked again (canonical input and echo).
    pub fn assert_restored(&self) {
        // Let the reader thread drain what was written last.
        std::thread::sleep(Duration::from_millis(300));
        let p = self.parser.lock().unwrap();
        assert!(
            !p.screen().alternate_screen(),
            "still on the alternate screen"
        );
        assert!(!p.screen().hide_cursor(), "cursor still hidden");
        let raw = self.raw.lock().unwrap();
        let text = String::from_utf8_lossy(&raw);
        assert!(
            text.contains("\u{1b}[?1049h"),
            "never entered the alternate screen"
        );
        assert!(
            text.contains("\u{1b}[?1049l"),
            "never left the alternate screen"
        );
        let tty = self.tty_name.clone().expect("the pty's name");
        let out = std::process::Command::new("stty")
            .arg("-F")
            .arg(&tty)
            .arg("-a")
            .output()
            .expect("stty");
        let flags = String::from_utf8_lossy(&out.stdout);
        let words: Vec<&str> = flags.split_whitespace().collect();
        assert!(words.contains(&"icanon"), "still in raw mode: {flags}");
        assert!(words.contains(&"echo"), "echo still off: {flags}");
    }
}

impl Drop for Station {
    /// A test that fails midway must not leave the ground station running (holding the
    /// drone's ports, flying the simulator).
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The environment a station runs in: HOME and every XDG folder (config, data, state,
/// and so the log) inside `home`, a known TERM and the PATH.
pub fn station_env(home: &Path) -> Vec<(String, String)> {
    share_model(home);
    let h = |sub: &str| home.join(sub).display().to_string();
    vec![
        ("HOME".into(), home.display().to_string()),
        ("XDG_CONFIG_HOME".into(), h(".config")),
        ("XDG_DATA_HOME".into(), h(".local/share")),
        ("XDG_STATE_HOME".into(), h(".local/state")),
        ("TERM".into(), "xterm-256color".into()),
        ("PATH".into(), std::env::var("PATH").unwrap_or_default()),
    ]
}

/// Links the data folder's `models/` that `scripts/setup` filled (this process's, under
/// the real HOME) into `home`'s data folder, so that a station run with HOME and the XDG
/// folders in `home` finds the learned detector's model where it looks for it.
fn share_model(home: &Path) {
    let Some(real) = skyframe::config::paths::models_dir() else {
        return;
    };
    let data = home.join(".local/share/skyframe");
    let link = data.join("models");
    if real.is_dir() && !real.starts_with(home) && link.symlink_metadata().is_err() {
        std::fs::create_dir_all(&data).unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
    }
}

/// The log a station with HOME in `home` writes.
pub fn log_path(home: &Path) -> std::path::PathBuf {
    home.join(".local/state/skyframe/skyframe.log")
}

/// The log's text so far (empty before it exists).
pub fn log_text(home: &Path) -> String {
    std::fs::read_to_string(log_path(home)).unwrap_or_default()
}

/// Waits until the log has a line containing `text`; the time it took. Panics with the
/// log after `secs`.
pub fn wait_for_log(home: &Path, text: &str, secs: f64) -> Duration {
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if log_text(home).contains(text) {
            return t0.elapsed();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("no {text:?} in the log after {secs} s:\n{}", log_text(home));
}

/// The pid the station's log gives for itself (`skyframe starts ... pid=N`).
pub fn logged_pid(home: &Path) -> u32 {
    let text = log_text(home);
    let at = text.find("pid=").expect("the log names the pid");
    text[at + 4..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect::<String>()
        .parse()
        .unwrap()
}

/// Whether process `pid` still runs (a zombie counts as ended).
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// Waits up to `secs` for `pid` to end; whether it did.
pub fn wait_gone(pid: u32, secs: f64) -> bool {
    let t0 = Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if !alive(pid) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

/// The screen's threads: the main thread, the input and signal readers, the preview
/// encoder and the exit guard (not the flight core, vision or the links).
const UI_THREADS: [&str; 4] = ["ui-input", "ui-signals", "preview", "exit-guard"];

/// CPU time (user + system, in clock ticks of 1/100 s) that `pid`'s screen threads have
/// used so far.
pub fn ui_cpu_ticks(pid: u32) -> u64 {
    let mut total = 0;
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0;
    };
    for task in tasks.flatten() {
        let tid: u32 = task.file_name().to_string_lossy().parse().unwrap_or(0);
        let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        if tid != pid && !UI_THREADS.contains(&comm.trim()) {
            continue;
        }
        let stat = std::fs::read_to_string(task.path().join("stat")).unwrap_or_default();
        let Some((_, rest)) = stat.rsplit_once(')') else {
            continue;
        };
        let fields: Vec<&str> = rest.split_whitespace().collect();
        // After the name: state is field 3, utime 14 and stime 15 (1-based, man 5 proc).
        let tick = |i: usize| {
            fields
                .get(i - 3)
                .and_then(|v| v.parse::<u64>().ok())
                .unwrap_or(0)
        };
        total += tick(14) + tick(15);
    }
    total
}
