//! `skyframe emulate` as an operator starts it: it names the drone it pretends to be,
//! and says when a ground station starts talking to it.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Starts `skyframe emulate ARGS`; its stderr lines come on the channel.
fn emulate(args: &[&str]) -> (std::process::Child, mpsc::Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .arg("emulate")
        .args(args)
        .env("XDG_STATE_HOME", std::env::temp_dir())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let (tx, rx) = mpsc::channel();
    let err = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                return;
            }
        }
    });
    (child, rx)
}

fn next(rx: &mpsc::Receiver<String>) -> String {
    rx.recv_timeout(Duration::from_secs(10))
        .expect("the emulator said something within 10 s")
}

#[test]
fn emulate_names_the_drone_and_tells_when_a_ground_station_talks() {
    let (mut child, rx) = emulate(&["--protocol", "tello", "--scene", "portrait"]);
    let first = next(&rx);
    assert!(
        first.starts_with("skyframe: emulating a DJI/Ryze Tello on 127.0.0.1 (commands UDP 8889"),
        "{first}"
    );
    // A ground station's first word: the SDK's "command".
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    gcs.send_to(b"command", "127.0.0.1:8889").unwrap();
    let mut buf = [0u8; 16];
    let (n, _) = gcs.recv_from(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"ok");
    let told = next(&rx);
    assert_eq!(
        told,
        format!(
            "skyframe: a ground station is talking to the emulator from {}",
            gcs.local_addr().unwrap()
        )
    );
    // More from the same station is not told again; another station is.
    gcs.send_to(b"command", "127.0.0.1:8889").unwrap();
    let other = UdpSocket::bind("127.0.0.1:0").unwrap();
    other.send_to(b"command", "127.0.0.1:8889").unwrap();
    let told = next(&rx);
    assert!(
        told.ends_with(&other.local_addr().unwrap().to_string()),
        "{told}"
    );
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn the_ardrone_emulator_tells_when_at_commands_arrive() {
    let (mut child, rx) = emulate(&["--protocol", "ardrone", "--scene", "portrait"]);
    let first = next(&rx);
    assert!(
        first.starts_with("skyframe: emulating a Parrot AR.Drone 2.0 on 127.0.0.1"),
        "{first}"
    );
    let gcs = UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.send_to(b"AT*REF=1,290717696\r", "127.0.0.1:5556")
        .unwrap();
    assert_eq!(
        next(&rx),
        format!(
            "skyframe: a ground station is talking to the emulator from {}",
            gcs.local_addr().unwrap()
        )
    );
    let _ = child.kill();
    let _ = child.wait();
}

#[test]
fn no_gimbal_is_refused_for_a_drone_that_has_no_gimbal_to_leave_out() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(["emulate", "--protocol", "tello", "--no-gimbal"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--no-gimbal: only the MAVLink emulators have a gimbal; use --protocol mavlink or mavlink-px4"),
        "{err}"
    );
}
