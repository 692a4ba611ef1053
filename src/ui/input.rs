//! The ground station's inputs, each on a thread of its own, into one channel.
//!
//! Keys are read from stdin with plain blocking reads and decoded by `decode.rs`. We do
//! not use crossterm's event reader: once the tty hangs up, its mio source re-reads it
//! forever and never checks the poll timeout (crossterm issue #793, unfixed in 0.29), so
//! the loop that polls it never runs again. A blocking `read(2)` returns 0 (EOF) or EIO
//! on a hung-up tty: the thread then reports `InputEnded` and stops.
//!
//! Signals (SIGHUP, SIGTERM, SIGINT, SIGWINCH) come through signal-hook's iterator. A
//! signal that concerns the flight goes to the flight core directly, so it acts even if
//! the UI loop is stuck; the UI loop is told too, to show it and to end.

use super::decode::Decoder;
use crate::flight::live::FlightHandle;
use crate::flight::Intent;
use crossterm::event::KeyEvent;
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGWINCH};
use std::io::Read;
use std::os::fd::AsFd;
use std::sync::mpsc::Sender;

/// One thing the UI loop must react to.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum UiEvent {
    /// A key press.
    Key(KeyEvent),
    /// The terminal's input ended (EOF, or an error such as EIO after a hangup).
    InputEnded(String),
    /// The terminal changed size.
    Resize,
    /// SIGHUP: the terminal hung up.
    HangUp,
    /// SIGTERM or SIGINT (its name): land, then quit.
    Terminate(&'static str),
}

/// Starts the key reader on a duplicate of stdin. It ends after reporting `InputEnded`,
/// or when the receiver is gone.
pub(crate) fn spawn_keys(tx: Sender<UiEvent>) -> std::io::Result<()> {
    let fd = std::io::stdin().as_fd().try_clone_to_owned()?;
    let mut tty = std::fs::File::from(fd);
    std::thread::Builder::new()
        .name("ui-input".into())
        .spawn(move || {
            let mut decoder = Decoder::default();
            let mut buf = [0u8; 1024];
            let why = loop {
                match tty.read(&mut buf) {
                    Ok(0) => break "end of input".to_string(),
                    Ok(n) => {
                        for key in decoder.feed(&buf[..n]) {
                            if tx.send(UiEvent::Key(key)).is_err() {
                                return;
                            }
                        }
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => break e.to_string(),
                }
            };
            tracing::warn!("terminal input ended: {why}");
            let _ = tx.send(UiEvent::InputEnded(why));
        })?;
    Ok(())
}

/// Starts the signal watcher. With a flight, SIGHUP tells its core the operator is lost
/// and SIGTERM/SIGINT tell it to land and end, before the UI loop hears of either.
pub(crate) fn spawn_signals(
    tx: Sender<UiEvent>,
    flight: Option<FlightHandle>,
) -> std::io::Result<()> {
    let mut signals = signal_hook::iterator::Signals::new([SIGHUP, SIGTERM, SIGINT, SIGWINCH])?;
    std::thread::Builder::new()
        .name("ui-signals".into())
        .spawn(move || {
            for signal in signals.forever() {
                let event = match signal {
                    SIGWINCH => UiEvent::Resize,
                    SIGHUP => UiEvent::HangUp,
                    SIGINT => UiEvent::Terminate("SIGINT"),
                    _ => UiEvent::Terminate("SIGTERM"),
                };
                if event != UiEvent::Resize {
                    tracing::warn!(?event, "signal");
                }
                if let Some(flight) = &flight {
                    match event {
                        UiEvent::HangUp => {
                            flight.send(Intent::OperatorLost);
                        }
                        UiEvent::Terminate(_) => {
                            flight.send(Intent::Land);
                            flight.request_stop();
                        }
                        _ => {}
                    }
                }
                // The UI loop may be gone already; the flight has been told.
                let _ = tx.send(event);
            }
        })?;
    Ok(())
}
