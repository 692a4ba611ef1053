//! Which graphics the terminal can show, asked of the terminal itself (yazi's habit: a
//! query, not a guess from environment variables).
//!
//! One query goes out with ratatui-image's own `Parser`: the kitty graphics query, DA1
//! (sixel is attribute 4), the cell size in pixels (CSI 16 t) and a status report that
//! every terminal answers, so the reading ends as soon as the terminal is done. We decide
//! from the answers ourselves, because ratatui-image's picker drops a sixel answer when
//! the cell size is not reported (xterm answers DA1 with sixel but refuses CSI 16 t).
//! The cell size then comes from the window's size in pixels (TIOCGWINSZ), or a default.
//!
//! Outside tmux the query also asks for the largest sixel image the terminal will show
//! (XTSMGRAPHICS, `CSI ? 2 ; 1 ; 0 S`): xterm drops, without a word, any image beyond its
//! `maxGraphicSize` (1000x1000 by default), so the preview is kept within that answer.

use ratatui_image::picker::cap_parser::{Parser, QueryStdioOptions, Response};
use ratatui_image::picker::{Picker, ProtocolType};
use ratatui_image::FontSize;
use std::io::Write;
use std::time::{Duration, Instant};

/// The cell size used when the terminal tells neither its cell nor its window size.
pub(crate) const DEFAULT_CELL: (u16, u16) = (10, 20);

/// What the terminal answered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Answers {
    /// It answered the kitty graphics query.
    pub kitty: bool,
    /// Its DA1 answer lists sixel.
    pub sixel: bool,
    /// Its cell size in pixels (width, height), when it reported one.
    pub cell: Option<(u16, u16)>,
    /// It answered anything at all before the timeout.
    pub answered: bool,
    /// The largest sixel image it shows (width, height px), when it said (XTSMGRAPHICS).
    pub sixel_max: Option<(u32, u32)>,
}

/// Asks for the largest sixel graphic (XTSMGRAPHICS: item 2, read, no value).
pub(crate) const SIXEL_MAX_QUERY: &str = "\x1b[?2;1;0S";

/// The status report request that ends ratatui-image's query (every terminal answers it).
const STATUS_QUERY: &str = "\x1b[5n";

/// The question to send: ratatui-image's, with XTSMGRAPHICS just before its closing status
/// request, outside tmux (tmux 3.3a has no sixel, and would not pass the answer through).
pub(crate) fn question(base: &str, in_tmux: bool) -> String {
    match base.rfind(STATUS_QUERY) {
        Some(at) if !in_tmux => format!("{}{SIXEL_MAX_QUERY}{}", &base[..at], &base[at..]),
        _ => base.to_string(),
    }
}

/// The XTSMGRAPHICS answer in `bytes`, `CSI ? 2 ; 0 ; W ; H S` (status 0, success), if
/// one is there; an error status, or a zero size, counts as no answer.
pub(crate) fn sixel_max_in(bytes: &[u8]) -> Option<(u32, u32)> {
    let text = String::from_utf8_lossy(bytes);
    text.match_indices("\x1b[?2;").find_map(|(at, head)| {
        let rest = &text[at + head.len()..];
        let body = &rest[..rest.find('S')?];
        let fields: Vec<&str> = body.split(';').collect();
        let [status, w, h] = fields.as_slice() else {
            return None;
        };
        let (w, h) = (w.parse::<u32>().ok()?, h.parse::<u32>().ok()?);
        (*status == "0" && w > 0 && h > 0).then_some((w, h))
    })
}

/// The environment's hints, for what no query can find out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Hints {
    /// WezTerm or Konsole: their kitty and sixel support is incomplete (ratatui-image's
    /// compatibility table); WezTerm is better served by the iTerm2 protocol.
    pub avoid_kitty_and_sixel: bool,
    /// iTerm2 or WezTerm, which speak the iTerm2 image protocol (no query tells).
    pub iterm2: bool,
}

impl Hints {
    /// The hints in this process's environment.
    pub fn from_env() -> Hints {
        let var = |k: &str| std::env::var(k).unwrap_or_default();
        let wezterm = !var("WEZTERM_EXECUTABLE").is_empty() || var("TERM_PROGRAM") == "WezTerm";
        Hints {
            avoid_kitty_and_sixel: wezterm || !var("KONSOLE_VERSION").is_empty(),
            iterm2: wezterm || var("TERM_PROGRAM") == "iTerm.app" || var("LC_TERMINAL") == "iTerm2",
        }
    }
}

/// The window's size: (columns, rows, width px, height px), as TIOCGWINSZ reports it.
pub(crate) type Window = (u16, u16, u16, u16);

/// The protocol and cell size to draw with.
pub fn decide(a: Answers, hints: Hints, window: Option<Window>) -> (ProtocolType, FontSize) {
    let protocol = if a.kitty && !hints.avoid_kitty_and_sixel {
        ProtocolType::Kitty
    } else if a.sixel && !hints.avoid_kitty_and_sixel {
        ProtocolType::Sixel
    } else if hints.iterm2 {
        ProtocolType::Iterm2
    } else {
        ProtocolType::Halfblocks
    };
    let from_window = window.and_then(|(cols, rows, w, h)| {
        (cols > 0 && rows > 0 && w >= cols && h >= rows).then(|| (w / cols, h / rows))
    });
    let (w, h) = a.cell.or(from_window).unwrap_or(DEFAULT_CELL);
    (protocol, FontSize::new(w, h))
}

/// Reads the answers to the query in `bytes` (what the terminal sent back).
pub(crate) fn parse_answers(bytes: &[u8]) -> (Answers, bool) {
    let mut parser = Parser::new();
    let mut a = Answers {
        answered: !bytes.is_empty(),
        ..Answers::default()
    };
    for &b in bytes {
        for r in parser.push(char::from(b)) {
            match r {
                Response::Kitty => a.kitty = true,
                Response::Sixel => a.sixel = true,
                Response::CellSize(Some(c)) => a.cell = Some(c),
                Response::Status => return (a, true),
                _ => {}
            }
        }
    }
    (a, false)
}

/// `parse_answers`, with the XTSMGRAPHICS answer read too.
fn read_answers(bytes: &[u8]) -> (Answers, bool) {
    let (mut a, done) = parse_answers(bytes);
    a.sixel_max = sixel_max_in(bytes);
    (a, done)
}

/// Asks the terminal on stdin/stdout, waiting at most `timeout` for its answers. A
/// terminal that answers nothing (or no terminal) gives `Answers::default()`.
pub fn query(timeout: Duration) -> Answers {
    let in_tmux = !std::env::var("TMUX").unwrap_or_default().is_empty();
    let question = question(
        &Parser::query(in_tmux, QueryStdioOptions::default()),
        in_tmux,
    );
    if crossterm::terminal::enable_raw_mode().is_err() {
        return Answers::default();
    }
    let mut got = Vec::new();
    let mut out = std::io::stdout();
    if out
        .write_all(question.as_bytes())
        .and_then(|_| out.flush())
        .is_ok()
    {
        let until = Instant::now() + timeout;
        while let Some(left) = until.checked_duration_since(Instant::now()) {
            match read_some(left) {
                Some(bytes) if !bytes.is_empty() => {
                    got.extend_from_slice(&bytes);
                    if read_answers(&got).1 {
                        break;
                    }
                }
                _ => break,
            }
        }
    }
    let _ = crossterm::terminal::disable_raw_mode();
    let answers = read_answers(&got).0;
    tracing::info!(?answers, "the terminal's graphics");
    answers
}

/// One read of stdin, waiting at most `left`: None on timeout or error.
fn read_some(left: Duration) -> Option<Vec<u8>> {
    let mut pfd = libc::pollfd {
        fd: libc::STDIN_FILENO,
        events: libc::POLLIN,
        revents: 0,
    };
    let ms = left.as_millis().clamp(1, i32::MAX as u128) as i32;
    // SAFETY: one valid pollfd, for the length given.
    if unsafe { libc::poll(&mut pfd, 1, ms) } <= 0 || pfd.revents & libc::POLLIN == 0 {
        return None;
    }
    let mut buf = [0u8; 256];
    // SAFETY: reads at most buf.len() bytes into buf; a plain read(2), unbuffered, so
    // nothing meant for the key reader later is kept here.
    let n = unsafe { libc::read(libc::STDIN_FILENO, buf.as_mut_ptr().cast(), buf.len()) };
    (n > 0).then(|| buf[..n as usize].to_vec())
}

/// The picker for this terminal, asked, then decided; and the largest sixel image it
/// shows, when it said.
pub fn picker(timeout: Duration) -> (Picker, Option<(u32, u32)>) {
    let answers = query(timeout);
    let window = crossterm::terminal::window_size()
        .ok()
        .map(|w| (w.columns, w.rows, w.width, w.height));
    let (protocol, font) = decide(answers, Hints::from_env(), window);
    tracing::info!(?protocol, ?font, ?window, "preview protocol");
    // Deprecated in favour of ratatui-image's own query, whose answer handling is what
    // this module replaces; it is the one public way to give a picker a cell size.
    #[allow(deprecated)]
    let mut picker = Picker::from_fontsize(font);
    picker.set_protocol_type(protocol);
    (picker, answers.sixel_max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xterm_answers_sixel_in_da1_and_refuses_the_cell_size() {
        let (a, done) = parse_answers(b"\x1b[?63;1;2;4;6;9;15;16;22;28c\x1b[0n");
        assert!(done && a.sixel && !a.kitty && a.cell.is_none());
        let (p, f) = decide(a, Hints::default(), Some((80, 24, 800, 480)));
        assert_eq!(p, ProtocolType::Sixel);
        assert_eq!((f.width, f.height), (10, 20), "from the window's pixels");
        let (_, f) = decide(a, Hints::default(), Some((80, 24, 0, 0)));
        assert_eq!((f.width, f.height), DEFAULT_CELL, "no pixels: the default");
    }

    #[test]
    fn xterm_tells_its_largest_sixel_and_the_question_asks_before_the_status() {
        let base = "\x1b_Gi=31;AAAA\x1b\\\x1b[c\x1b[16t\x1b[5n";
        let q = question(base, false);
        assert!(q.ends_with("\x1b[?2;1;0S\x1b[5n"), "{q:?}");
        assert_eq!(question(base, true), base, "not asked inside tmux");
        let reply = b"\x1b[?63;1;2;4;6;9;15;16;22;28c\x1b[?2;0;1000;1000S\x1b[0n";
        let (a, done) = read_answers(reply);
        assert!(done && a.sixel, "the status still ends the reading: {a:?}");
        assert_eq!(a.sixel_max, Some((1000, 1000)));
        assert_eq!(sixel_max_in(b"\x1b[?2;3;0S"), None, "status 3: failure");
        assert_eq!(sixel_max_in(b"\x1b[?2;0;0;0S"), None, "no size");
        assert_eq!(sixel_max_in(b"\x1b[?2;0;1000"), None, "cut short");
        assert_eq!(sixel_max_in(b"\x1b[?1;0;256S"), None, "colour registers");
    }

    #[test]
    fn kitty_wins_over_sixel_and_its_cell_size_over_the_window() {
        let (a, _) = parse_answers(b"\x1b_Gi=31;OK\x1b\\\x1b[?62;4c\x1b[6;18;9t\x1b[0n");
        assert!(a.kitty && a.sixel);
        assert_eq!(a.cell, Some((9, 18)));
        let (p, f) = decide(a, Hints::default(), Some((80, 24, 800, 480)));
        assert_eq!(p, ProtocolType::Kitty);
        assert_eq!((f.width, f.height), (9, 18));
    }

    #[test]
    fn no_answer_is_halfblocks_and_wezterm_gets_iterm2() {
        let (a, done) = parse_answers(b"");
        assert!(!done && !a.answered);
        assert_eq!(
            decide(a, Hints::default(), None).0,
            ProtocolType::Halfblocks
        );
        let (a, _) = parse_answers(b"\x1b[?62;4c\x1b[0n");
        let wez = Hints {
            avoid_kitty_and_sixel: true,
            iterm2: true,
        };
        assert_eq!(decide(a, wez, None).0, ProtocolType::Iterm2);
        let plain_vt220 = parse_answers(b"\x1b[?62;1;6c\x1b[0n").0;
        assert_eq!(
            decide(plain_vt220, Hints::default(), None).0,
            ProtocolType::Halfblocks
        );
    }
}
