//! A real OpenSSH server on 127.0.0.1, for the tests where an operator's SSH session
//! drops. Everything it needs (host key, the client's key, its authorized_keys, its
//! configuration and pid file) lives in a temporary folder; nothing of the machine's own
//! SSH setup is read or changed. `scripts/setup` installs openssh-server.

use portable_pty::CommandBuilder;
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running sshd, stopped when dropped.
pub struct Sshd {
    /// The port it listens on, on 127.0.0.1.
    pub port: u16,
    dir: tempfile::TempDir,
    child: Child,
}

const SSHD: &str = "/usr/sbin/sshd";

fn keygen(path: &Path) {
    let ok = Command::new("ssh-keygen")
        .args(["-q", "-t", "ed25519", "-N", "", "-f"])
        .arg(path)
        .stdin(Stdio::null())
        .status()
        .expect("ssh-keygen (openssh-client; run scripts/setup)")
        .success();
    assert!(ok, "ssh-keygen failed");
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

fn user() -> String {
    let out = Command::new("id").arg("-un").output().expect("id");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

impl Sshd {
    /// Starts sshd on a free loopback port, accepting only a key made here.
    pub fn start() -> Sshd {
        assert!(
            Path::new(SSHD).exists(),
            "{SSHD} is missing: run scripts/setup (it installs openssh-server)"
        );
        // sshd insists on its privilege-separation folder, even for a test instance.
        if !Path::new("/run/sshd").exists() {
            let _ = std::fs::create_dir_all("/run/sshd");
        }
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        keygen(&d.join("host"));
        keygen(&d.join("client"));
        std::fs::copy(d.join("client.pub"), d.join("authorized_keys")).unwrap();
        let port = free_port();
        let config = format!(
            "Port {port}\nListenAddress 127.0.0.1\nHostKey {d}/host\nPidFile {d}/sshd.pid\n\
             AuthorizedKeysFile {d}/authorized_keys\nPubkeyAuthentication yes\n\
             PasswordAuthentication no\nKbdInteractiveAuthentication no\n\
             PermitRootLogin prohibit-password\nStrictModes no\nUsePAM no\n\
             PrintMotd no\nPrintLastLog no\nLogLevel ERROR\n",
            d = d.display()
        );
        std::fs::write(d.join("sshd_config"), config).unwrap();
        let child = Command::new(SSHD)
            .args(["-D", "-e", "-f"])
            .arg(d.join("sshd_config"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(d.join("sshd.err")).unwrap())
            .spawn()
            .expect("start sshd");
        let s = Sshd { port, dir, child };
        let until = Instant::now() + Duration::from_secs(10);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                Instant::now() < until,
                "sshd did not listen: {}",
                std::fs::read_to_string(s.dir.path().join("sshd.err")).unwrap_or_default()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        s
    }

    /// `ssh -tt` to this server running `remote` (a shell command line), as an operator
    /// types it: to be started in a pty.
    pub fn client(&self, remote: &str) -> CommandBuilder {
        let mut cmd = CommandBuilder::new("ssh");
        cmd.args(["-tt", "-F", "/dev/null", "-i"]);
        cmd.arg(self.key());
        for opt in [
            "StrictHostKeyChecking=no",
            "UserKnownHostsFile=/dev/null",
            "BatchMode=yes",
            "LogLevel=ERROR",
        ] {
            cmd.args(["-o", opt]);
        }
        cmd.args(["-p", &self.port.to_string()]);
        cmd.arg(format!("{}@127.0.0.1", user()));
        cmd.arg(remote);
        cmd
    }

    fn key(&self) -> PathBuf {
        self.dir.path().join("client")
    }
}

impl Drop for Sshd {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A shell command line that runs the station binary with `args`, in the environment
/// `station_env(home)` gives.
pub fn remote_station(home: &Path, args: &[&str]) -> String {
    let quote = |s: &str| format!("'{}'", s.replace('\'', r"'\''"));
    let mut line = String::from("env");
    for (k, v) in super::pty::station_env(home) {
        line.push(' ');
        line.push_str(&quote(&format!("{k}={v}")));
    }
    line.push(' ');
    line.push_str(&quote(env!("CARGO_BIN_EXE_skyframe")));
    for a in args {
        line.push(' ');
        line.push_str(&quote(a));
    }
    line
}
