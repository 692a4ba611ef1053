//! The terminal: raw mode and the alternate screen on the way in, and always restored on
//! the way out, whether by quit, error or panic (the guard's drop and the panic hook).

use crossterm::cursor::{Hide, Show};
use crossterm::terminal::{
    disable_raw_mode, enable_raw_mode, EnterAlternateScreen, LeaveAlternateScreen,
};
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};

static ACTIVE: AtomicBool = AtomicBool::new(false);

/// Holds the terminal in raw mode on the alternate screen until dropped.
pub(crate) struct TerminalGuard(());

impl TerminalGuard {
    /// Enters raw mode and the alternate screen, and hides the cursor.
    pub fn enter() -> io::Result<TerminalGuard> {
        install_panic_hook();
        enable_raw_mode()?;
        ACTIVE.store(true, Ordering::SeqCst);
        let mut out = io::stdout();
        if let Err(e) = crossterm::execute!(out, EnterAlternateScreen, Hide) {
            restore();
            return Err(e);
        }
        Ok(TerminalGuard(()))
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore();
    }
}

/// Lets go of ratatui's `Terminal`. On a terminal that has gone away (`dead`) it is
/// forgotten, not dropped: its drop `eprintln!`s when it cannot show the cursor, and
/// that panics on a hung-up stderr.
pub(crate) fn release<B: ratatui::backend::Backend>(term: ratatui::Terminal<B>, dead: bool) {
    if dead {
        std::mem::forget(term);
    } else {
        drop(term);
    }
}

/// Leaves the alternate screen, shows the cursor and ends raw mode. Safe to call twice,
/// and when the terminal is gone (every error is ignored).
pub fn restore() {
    if ACTIVE.swap(false, Ordering::SeqCst) {
        let mut out = io::stdout();
        let _ = crossterm::execute!(out, LeaveAlternateScreen, Show);
        let _ = out.flush();
        let _ = disable_raw_mode();
    }
}

/// The process's one panic hook, installed by `main` before anything runs (and again,
/// harmlessly, when the screen is entered): a vision worker's panic is left to the flight
/// core, which reports it as an event; any other restores the terminal, then prints.
pub fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            // A vision worker's panic is caught and reported by the flight core: the
            // screen stays up.
            if crate::vision::worker::in_worker() {
                return;
            }
            // Restore first, so the message lands on a sane terminal.
            restore();
            previous(info);
        }));
    });
}
