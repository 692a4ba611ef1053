//! `skyframe emulate`: the simulator served over a drone's protocol until Ctrl-C.

use super::{Context, Failure, FailureKind};
use crate::cli::EmulateArgs;
use crate::config::input_file;
use crate::sim::emulate::{stop_on_signals, EmulatorOptions, PeerNotice, Protocol};
use crate::sim::faults::FaultPlan;
use crate::sim::scene::Scene;
use std::io::Write;

/// Serves until SIGINT or SIGTERM.
pub fn run(args: &EmulateArgs) -> Result<String, Failure> {
    let scene = Scene::load(&args.scene)?;
    if !args.bind.is_loopback() {
        eprintln!(
            "skyframe: warning: serving on {}, not loopback: anyone on that network can fly this emulator",
            args.bind
        );
    }
    let stop = stop_on_signals().runtime("cannot watch for SIGINT and SIGTERM")?;
    if let Some(f) = args.inject.iter().find(|f| !f.kind.on_drone()) {
        return Err(Failure::input(format!(
            "--inject {f}: that fault happens in the ground station; give it to `skyframe fly --inject`"
        )));
    }
    let mavlink = matches!(args.protocol, Protocol::Mavlink | Protocol::MavlinkPx4);
    if let Some(f) = args
        .inject
        .iter()
        .find(|f| f.kind.mavlink_only() && !mavlink)
    {
        return Err(Failure::input(format!(
            "--inject {f}: only a MAVLink vehicle has flight modes a pilot can switch; use --protocol mavlink or mavlink-px4"
        )));
    }
    if args.no_camera && !mavlink {
        return Err(Failure::input(
            "--no-camera: only a MAVLink vehicle has a camera component to leave out; use --protocol mavlink or mavlink-px4",
        ));
    }
    let signing_key = match &args.signing_key_file {
        None => None,
        Some(_) if !mavlink => {
            return Err(Failure::input(
                "--signing-key-file: only MAVLink signs; use --protocol mavlink or mavlink-px4",
            ))
        }
        Some(path) => {
            let text = input_file::read_text(path, input_file::KEY_MAX).with_input(|| {
                format!(
                    "--signing-key-file {}: cannot read the key file; give a file of 64 hex digits",
                    path.display()
                )
            })?;
            Some(
                crate::proto::mavlink_signing::SigningKey::from_hex(&text).map_err(|why| {
                    let said = format!(
                        "--signing-key-file {}: not a signing key: use {why}",
                        path.display()
                    );
                    Failure::of(FailureKind::Input, anyhow::Error::new(why).context(said))
                })?,
            )
        }
    };
    if args.no_gimbal && !mavlink {
        return Err(Failure::input(
            "--no-gimbal: only the MAVLink emulators have a gimbal; use --protocol mavlink or mavlink-px4",
        ));
    }
    if args.profile.is_some() && !mavlink {
        return Err(Failure::input(
            "--profile: only the MAVLink emulators have a gimbal whose rate it sets; use --protocol mavlink or mavlink-px4",
        ));
    }
    let gimbal_rate = match &args.profile {
        Some(p) => crate::config::profiles::load(p)?.gimbal.rate_deg_s,
        None => crate::config::settings::GimbalSettings::default().rate_deg_s,
    };
    let (peers_tx, peers_rx) = std::sync::mpsc::channel();
    let opts = EmulatorOptions {
        peers: PeerNotice::to(peers_tx),
        bind: args.bind,
        faults: FaultPlan(args.inject.clone()),
        gcs_port: args.gcs_port,
        video_port: args.video_port,
        signing_key,
        gimbal_rate_deg_s: (!args.no_gimbal).then_some(gimbal_rate),
        mavlink_camera: !args.no_camera,
        ..EmulatorOptions::loopback(scene, args.seed)
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let protocol = args.protocol;
    let worker = std::thread::spawn(move || protocol.serve(&opts, stop, Some(tx)));
    // stderr may be closed by whoever started us: a failed write must not panic.
    if rx.recv().is_ok() {
        let _ = writeln!(
            std::io::stderr(),
            "skyframe: emulating {} on {} ({}); Ctrl-C stops",
            protocol.describe(),
            args.bind,
            protocol.ports()
        );
    }
    // The notice's sender lives as long as the emulator: this ends when it stops.
    std::thread::spawn(move || {
        for from in peers_rx {
            let _ = writeln!(
                std::io::stderr(),
                "skyframe: a ground station is talking to the emulator from {from}"
            );
        }
    });
    match worker.join() {
        Ok(Ok(())) => Ok("skyframe: emulator stopped".into()),
        Ok(Err(e)) => Err(Failure::of(FailureKind::Runtime, e)),
        Err(_) => Err(Failure::runtime(
            "the emulator thread panicked; its message is in the log",
        )),
    }
}
