//! Terminal input bytes to key events, the way xterm-compatible terminals send them:
//! UTF-8 text, control bytes, CSI and SS3 sequences for the arrows and the editing and
//! function keys. Pure, so it is tested on byte strings; the reader thread in
//! `input.rs` feeds it.
//!
//! A lone ESC at the end of what one read returned is the Esc key: terminals write a
//! whole escape sequence at once, so an ESC with nothing after it was typed alone.
//! Sequences we do not bind (mouse reports, late answers to terminal queries) are
//! consumed whole and dropped.

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyEventState, KeyModifiers};

const ESC: u8 = 0x1b;
/// Longer than any sequence a key sends.
const MAX_SEQUENCE: usize = 32;

/// Turns input bytes into key events, keeping an unfinished sequence for the next read.
#[derive(Debug, Default)]
pub struct Decoder {
    pending: Vec<u8>,
}

impl Decoder {
    /// Decodes one read's bytes (appended to what an earlier read left unfinished).
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<KeyEvent> {
        self.pending.extend_from_slice(bytes);
        let mut keys = Vec::new();
        let mut at = 0;
        while at < self.pending.len() {
            match parse(&self.pending[at..]) {
                Parsed::Key(key, used) => {
                    keys.push(key);
                    at += used;
                }
                Parsed::Skip(used) => at += used,
                // No key sequence is this long: not one at all; drop its first byte.
                Parsed::Incomplete if self.pending.len() - at > MAX_SEQUENCE => at += 1,
                Parsed::Incomplete => break,
            }
        }
        self.pending.drain(..at);
        keys
    }

    /// How many bytes of an unfinished sequence wait for the next read.
    pub fn pending_len(&self) -> usize {
        self.pending.len()
    }
}

enum Parsed {
    Key(KeyEvent, usize),
    Skip(usize),
    Incomplete,
}

fn key(code: KeyCode, modifiers: KeyModifiers) -> KeyEvent {
    KeyEvent {
        code,
        modifiers,
        kind: KeyEventKind::Press,
        state: KeyEventState::NONE,
    }
}

fn parse(b: &[u8]) -> Parsed {
    match b[0] {
        ESC => parse_escape(b),
        b'\r' | b'\n' => Parsed::Key(key(KeyCode::Enter, KeyModifiers::NONE), 1),
        b'\t' => Parsed::Key(key(KeyCode::Tab, KeyModifiers::NONE), 1),
        0x7f | 0x08 => Parsed::Key(key(KeyCode::Backspace, KeyModifiers::NONE), 1),
        0x00 => Parsed::Key(key(KeyCode::Char(' '), KeyModifiers::CONTROL), 1),
        c @ 0x01..=0x1a => Parsed::Key(
            key(KeyCode::Char((c - 1 + b'a') as char), KeyModifiers::CONTROL),
            1,
        ),
        0x1c..=0x1f => Parsed::Skip(1),
        _ => parse_text(b),
    }
}

/// One UTF-8 character; uppercase letters carry SHIFT, as crossterm reports them.
fn parse_text(b: &[u8]) -> Parsed {
    let len = match b[0] {
        0x00..=0x7f => 1,
        0xc0..=0xdf => 2,
        0xe0..=0xef => 3,
        0xf0..=0xf7 => 4,
        _ => return Parsed::Skip(1),
    };
    if b.len() < len {
        return Parsed::Incomplete;
    }
    match std::str::from_utf8(&b[..len])
        .ok()
        .and_then(|s| s.chars().next())
    {
        Some(c) => {
            let mods = if c.is_uppercase() {
                KeyModifiers::SHIFT
            } else {
                KeyModifiers::NONE
            };
            Parsed::Key(key(KeyCode::Char(c), mods), len)
        }
        None => Parsed::Skip(1),
    }
}

fn parse_escape(b: &[u8]) -> Parsed {
    let Some(&next) = b.get(1) else {
        return Parsed::Key(key(KeyCode::Esc, KeyModifiers::NONE), 1);
    };
    match next {
        b'[' => parse_csi(b),
        b'O' => match b.get(2) {
            None => Parsed::Incomplete,
            Some(&f) => match final_key(f) {
                Some(code) => Parsed::Key(key(code, KeyModifiers::NONE), 3),
                None => Parsed::Skip(3),
            },
        },
        ESC => Parsed::Key(key(KeyCode::Esc, KeyModifiers::NONE), 1),
        _ => match parse_text(&b[1..]) {
            Parsed::Key(mut k, used) => {
                k.modifiers |= KeyModifiers::ALT;
                Parsed::Key(k, used + 1)
            }
            Parsed::Skip(used) => Parsed::Skip(used + 1),
            Parsed::Incomplete => Parsed::Incomplete,
        },
    }
}

/// The key a CSI or SS3 sequence's final byte names, when it names one by itself.
fn final_key(f: u8) -> Option<KeyCode> {
    Some(match f {
        b'A' => KeyCode::Up,
        b'B' => KeyCode::Down,
        b'C' => KeyCode::Right,
        b'D' => KeyCode::Left,
        b'H' => KeyCode::Home,
        b'F' => KeyCode::End,
        b'Z' => KeyCode::BackTab,
        b'P' => KeyCode::F(1),
        b'Q' => KeyCode::F(2),
        b'R' => KeyCode::F(3),
        b'S' => KeyCode::F(4),
        _ => return None,
    })
}

/// `ESC [ params intermediates final`; xterm's `1;5A` carries modifiers as 1 + bits.
fn parse_csi(b: &[u8]) -> Parsed {
    let mut end = 2;
    while end < b.len() && !(0x40..=0x7e).contains(&b[end]) {
        if !(0x20..=0x3f).contains(&b[end]) {
            // Not a CSI sequence after all: drop the ESC and read on.
            return Parsed::Skip(1);
        }
        end += 1;
    }
    if end >= b.len() {
        return Parsed::Incomplete;
    }
    let used = end + 1;
    let params: Vec<u16> = std::str::from_utf8(&b[2..end])
        .unwrap_or("")
        .split(';')
        .map(|p| p.parse().unwrap_or(0))
        .collect();
    let mods = modifiers(params.get(1).copied().unwrap_or(1));
    let code = match b[end] {
        b'~' => match params.first().copied().unwrap_or(0) {
            1 | 7 => Some(KeyCode::Home),
            2 => Some(KeyCode::Insert),
            3 => Some(KeyCode::Delete),
            4 | 8 => Some(KeyCode::End),
            5 => Some(KeyCode::PageUp),
            6 => Some(KeyCode::PageDown),
            n @ 11..=15 => Some(KeyCode::F((n - 10) as u8)),
            n @ 17..=21 => Some(KeyCode::F((n - 11) as u8)),
            n @ 23..=24 => Some(KeyCode::F((n - 12) as u8)),
            _ => None,
        },
        // A key here is `CSI A` or `CSI 1;MOD A` (MOD 2..=16); anything else with this
        // final byte (a cursor report `CSI row;col R`) is not a key.
        f => match params.as_slice() {
            [0] | [1] => final_key(f),
            [1, m] if (1..=16).contains(m) => final_key(f),
            _ => None,
        },
    };
    match code {
        Some(c) => Parsed::Key(key(c, mods), used),
        None => Parsed::Skip(used),
    }
}

fn modifiers(p: u16) -> KeyModifiers {
    let bits = p.saturating_sub(1);
    let mut m = KeyModifiers::NONE;
    if bits & 1 != 0 {
        m |= KeyModifiers::SHIFT;
    }
    if bits & 2 != 0 {
        m |= KeyModifiers::ALT;
    }
    if bits & 4 != 0 {
        m |= KeyModifiers::CONTROL;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn codes(bytes: &[u8]) -> Vec<(KeyCode, KeyModifiers)> {
        Decoder::default()
            .feed(bytes)
            .into_iter()
            .map(|k| (k.code, k.modifiers))
            .collect()
    }

    #[test]
    fn letters_space_and_uppercase_with_shift() {
        assert_eq!(
            codes(b"aT "),
            vec![
                (KeyCode::Char('a'), KeyModifiers::NONE),
                (KeyCode::Char('T'), KeyModifiers::SHIFT),
                (KeyCode::Char(' '), KeyModifiers::NONE),
            ]
        );
    }

    #[test]
    fn arrows_in_csi_and_ss3_form_and_with_modifiers() {
        assert_eq!(
            codes(b"\x1b[A\x1bOB\x1b[1;5C\x1b[D"),
            vec![
                (KeyCode::Up, KeyModifiers::NONE),
                (KeyCode::Down, KeyModifiers::NONE),
                (KeyCode::Right, KeyModifiers::CONTROL),
                (KeyCode::Left, KeyModifiers::NONE),
            ]
        );
    }

    #[test]
    fn a_lone_esc_is_the_esc_key_and_ctrl_c_is_a_key() {
        assert_eq!(codes(b"\x1b"), vec![(KeyCode::Esc, KeyModifiers::NONE)]);
        assert_eq!(
            codes(b"\x03"),
            vec![(KeyCode::Char('c'), KeyModifiers::CONTROL)]
        );
        assert_eq!(
            codes(b"\x1b\x1b[A"),
            vec![
                (KeyCode::Esc, KeyModifiers::NONE),
                (KeyCode::Up, KeyModifiers::NONE)
            ]
        );
    }

    #[test]
    fn a_sequence_split_across_reads_is_joined() {
        let mut d = Decoder::default();
        assert!(d.feed(b"\x1b[1;").is_empty());
        let k = d.feed(b"2A");
        assert_eq!(k.len(), 1);
        assert_eq!(
            (k[0].code, k[0].modifiers),
            (KeyCode::Up, KeyModifiers::SHIFT)
        );
        assert!(d.feed("é".as_bytes()[..1].as_ref()).is_empty());
        assert_eq!(d.feed(&"é".as_bytes()[1..])[0].code, KeyCode::Char('é'));
    }

    #[test]
    fn query_answers_and_unknown_sequences_are_dropped_whole() {
        // A late DA1 answer, a cursor report and an SGR mouse report, then a key.
        assert_eq!(
            codes(b"\x1b[?62;4;22c\x1b[12;40R\x1b[<0;3;4Mf"),
            vec![(KeyCode::Char('f'), KeyModifiers::NONE)]
        );
        assert_eq!(
            codes(b"\x1b[5~\x1b[15~"),
            vec![
                (KeyCode::PageUp, KeyModifiers::NONE),
                (KeyCode::F(5), KeyModifiers::NONE)
            ]
        );
    }

    #[test]
    fn any_bytes_decode_without_panicking() {
        let mut d = Decoder::default();
        let mut state = 12345u32;
        for _ in 0..20_000 {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let n = (state >> 24) as usize % 9;
            let bytes: Vec<u8> = (0..n)
                .map(|i| (state.rotate_left(i as u32 * 5) & 0xff) as u8)
                .collect();
            d.feed(&bytes);
        }
        assert!(d.pending.len() < 64, "pending grew: {}", d.pending.len());
    }
}
