//! `skyframe emulate` as a child process, and the project's Python venv with the
//! MAVLink peers that `scripts/setup` installs.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `skyframe emulate` as a child process, killed when dropped.
pub struct Emulator(Child);

impl Emulator {
    /// `protocol` on the portrait scene with the default ports.
    pub fn start(protocol: &str) -> Emulator {
        Emulator::start_with(&["--protocol", protocol, "--scene", "portrait"])
    }

    /// `skyframe emulate ARGS`, once it says it is serving.
    pub fn start_with(args: &[&str]) -> Emulator {
        Emulator::spawn(args, None)
    }

    /// A MAVLink emulator of `protocol` in the portrait scene, sending to `port` (its
    /// video to `port` + 1, where nobody listens), started with `extra` besides.
    pub fn mavlink_on(protocol: &str, port: u16, extra: &[&str]) -> Emulator {
        let (gcs, video) = (port.to_string(), (port + 1).to_string());
        let mut args = vec![
            "--protocol",
            protocol,
            "--scene",
            "portrait",
            "--gcs-port",
            &gcs,
            "--video-port",
            &video,
        ];
        args.extend_from_slice(extra);
        Emulator::start_with(&args)
    }

    /// `start_with`, its HOME and XDG folders (and so its log) in `home`.
    pub fn start_in(home: &std::path::Path, args: &[&str]) -> Emulator {
        Emulator::spawn(args, Some(home))
    }

    fn spawn(args: &[&str], home: Option<&std::path::Path>) -> Emulator {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_skyframe"));
        if let Some(h) = home {
            cmd.envs(super::pty::station_env(h));
        }
        let mut child = cmd
            .arg("emulate")
            .args(args)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stderr.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        assert!(line.contains("emulating"), "emulator said: {line}");
        Emulator(child)
    }

    /// Stops it as Ctrl-C would; its exit code.
    pub fn stop(mut self) -> Option<i32> {
        let pid = self.0.id().to_string();
        Command::new("kill").args(["-INT", &pid]).status().unwrap();
        let until = Instant::now() + Duration::from_secs(5);
        while Instant::now() < until {
            if let Ok(Some(s)) = self.0.try_wait() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The venv's Python, which has MAVSDK and pymavlink.
pub fn venv_python() -> PathBuf {
    let py = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        py.is_file(),
        "{} is missing: run scripts/setup (./scripts/test does), which makes the venv with the MAVLink peers from tests/peers/requirements.txt",
        py.display()
    );
    py
}

/// A peer script from tests/peers.
pub fn peer(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/peers")
        .join(name)
}

/// Runs the peer `script` from the venv with `args`, then stops `emu`: the JSON object
/// the script printed, once every one of its steps passed and the emulator stopped
/// cleanly (`against` names the emulator in a failure).
pub fn run_peer(script: &str, args: &[&str], emu: Emulator, against: &str) -> serde_json::Value {
    let out = Command::new(venv_python())
        .arg(peer(script))
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "{script} printed no JSON ({e}): {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let failed: Vec<&serde_json::Value> = report["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["ok"] != true)
        .collect();
    assert!(
        out.status.success() && failed.is_empty(),
        "{script} against {against}: failed steps {failed:?}\n{report:#}"
    );
    assert_eq!(emu.stop(), Some(0));
    report
}
