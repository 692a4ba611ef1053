//! Downloading one file over MAVLink FTP, as a state machine without sockets or clocks:
//! OpenFileRO (the reply gives the session and the size), BurstReadFile from the first
//! byte missing, ReadFile for a hole a lost packet left in the middle, TerminateSession.
//! Every request has a sequence number one past the last; a reply counts only when it
//! answers the request in flight (its opcode, its session, a sequence number after the
//! request's). Duplicates and packets past the end are dropped. A timeout sends the
//! request in flight again, at most `TRIES` times; a NAK, an unexpected session or the
//! tries running out fail the download with the reason.

use crate::proto::mavlink_ftp::{FtpError, Opcode, Packet, MAX_DATA};

/// How often one request is sent before the download is given up.
pub const TRIES: u32 = 4;
/// The largest file taken (a 48 MP JPEG is well under it).
pub const MAX_FILE: u32 = 64 << 20;
/// How far past a burst request's sequence number its replies may count (a burst is
/// many replies, each one sequence number further).
const BURST_SEQ_SPAN: u16 = 4096;

/// What the client wants sent, or how the download ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// Send this request (and wait for its reply).
    Send(Packet),
    /// Nothing to send: wait for more replies.
    Wait,
    /// The file, whole.
    Done(Vec<u8>),
    /// The download failed, with why.
    Failed(String),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Opening,
    Reading,
    Closing,
    Finished,
}

/// One download.
#[derive(Debug)]
pub struct Download {
    path: String,
    phase: Phase,
    seq: u16,
    session: u8,
    data: Vec<u8>,
    /// The byte ranges received, sorted and merged.
    have: Vec<(u32, u32)>,
    /// The request in flight, and how often it was sent.
    pending: Option<(Packet, u32)>,
    /// Replies that answered nothing in flight (duplicates, strangers), dropped.
    pub dropped: u32,
    /// Requests sent, each try counted.
    pub requests: u32,
    /// Times a request in flight went unanswered for the wait.
    pub timeouts: u32,
    /// Whether the request in flight brought new bytes (a burst cut short by a loss
    /// that did is no failed try).
    progress: bool,
}

/// Why a NAK failed a request, in words.
fn nak_words(p: &Packet) -> String {
    match p.nak_error() {
        Some(FtpError::FailErrno) => format!(
            "FailErrno (errno {})",
            p.data.get(1).copied().unwrap_or_default()
        ),
        Some(e) => format!("{e:?}"),
        None => format!("error code {:?}", p.data.first()),
    }
}

fn op_name(op: u8) -> String {
    Opcode::of(op).map_or_else(|| format!("opcode {op}"), |o| format!("{o:?}"))
}

impl Download {
    /// A download of `path` (from `/` on the server); `first_seq` is the first
    /// request's sequence number.
    pub fn new(path: &str, first_seq: u16) -> Download {
        Download {
            path: path.to_string(),
            phase: Phase::Opening,
            seq: first_seq,
            session: 0,
            data: Vec::new(),
            have: Vec::new(),
            pending: None,
            dropped: 0,
            requests: 0,
            timeouts: 0,
            progress: false,
        }
    }

    /// The first request: OpenFileRO.
    pub fn start(&mut self) -> Step {
        let mut data = self.path.as_bytes().to_vec();
        data.truncate(MAX_DATA - 1);
        data.push(0);
        self.request(Opcode::OpenFileRo, 0, data)
    }

    /// The sequence number the next request takes.
    pub fn next_seq(&self) -> u16 {
        self.seq
    }

    /// The file's size, once the open was answered.
    pub fn size(&self) -> Option<usize> {
        (self.phase != Phase::Opening).then_some(self.data.len())
    }

    /// Bytes received so far.
    pub fn received(&self) -> u64 {
        self.have.iter().map(|(a, b)| (b - a) as u64).sum()
    }

    fn request(&mut self, op: Opcode, offset: u32, data: Vec<u8>) -> Step {
        let p = Packet {
            seq: self.seq,
            session: self.session,
            opcode: op.byte(),
            req_opcode: 0,
            burst_complete: false,
            offset,
            data,
        };
        self.seq = self.seq.wrapping_add(1);
        self.requests += 1;
        self.pending = Some((p.clone(), 1));
        self.progress = false;
        Step::Send(p)
    }

    fn fail(&mut self, why: String) -> Step {
        self.phase = Phase::Finished;
        self.pending = None;
        Step::Failed(why)
    }

    /// Whether `reply` answers the request in flight.
    fn answers(&self, reply: &Packet) -> bool {
        let Some((req, _)) = &self.pending else {
            return false;
        };
        let after = reply.seq.wrapping_sub(req.seq);
        let span = if req.opcode == Opcode::BurstReadFile.byte() {
            BURST_SEQ_SPAN
        } else {
            1
        };
        reply.req_opcode == req.opcode && (1..=span).contains(&after)
    }

    /// One reply from the server.
    pub fn on_reply(&mut self, reply: &Packet) -> Step {
        if self.phase == Phase::Finished || !self.answers(reply) {
            self.dropped += 1;
            return Step::Wait;
        }
        let Some((req, _)) = self.pending.clone() else {
            return Step::Wait;
        };
        let nak = reply.op() == Some(Opcode::Nak);
        if reply.op() != Some(Opcode::Ack) && !nak {
            self.dropped += 1;
            return Step::Wait;
        }
        match self.phase {
            Phase::Opening => {
                if nak {
                    let why = format!("opening {}: {}", self.path, nak_words(reply));
                    return self.fail(why);
                }
                let size = match reply.data.get(..4) {
                    Some(b) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    None => return self.fail(format!("opening {}: no size", self.path)),
                };
                if size > MAX_FILE {
                    return self.fail(format!(
                        "{} is {size} bytes, more than the {MAX_FILE} taken",
                        self.path
                    ));
                }
                self.session = reply.session;
                self.data = vec![0; size as usize];
                self.phase = Phase::Reading;
                self.next_read()
            }
            Phase::Reading => {
                if reply.session != self.session {
                    // A reply for our request naming another session: ours is lost.
                    return self.fail(format!(
                        "the server answered for session {} while reading in session {}: the session was lost",
                        reply.session, self.session
                    ));
                }
                if nak {
                    if reply.nak_error() == Some(FtpError::Eof) {
                        // Past the end: whatever is missing is asked for again.
                        self.pending = None;
                        return self.next_read();
                    }
                    let why = format!(
                        "{} of {}: {}",
                        op_name(req.opcode),
                        self.path,
                        nak_words(reply)
                    );
                    return self.fail(why);
                }
                let fresh = self.store(reply.offset, &reply.data);
                if fresh {
                    self.progress = true;
                } else {
                    self.dropped += 1;
                }
                let burst = req.opcode == Opcode::BurstReadFile.byte();
                if burst && !reply.burst_complete && self.missing().is_some() {
                    return Step::Wait;
                }
                self.pending = None;
                self.next_read()
            }
            Phase::Closing => {
                // Acknowledged or refused, the file is whole: the session is ours no more.
                self.phase = Phase::Finished;
                self.pending = None;
                Step::Done(std::mem::take(&mut self.data))
            }
            Phase::Finished => Step::Wait,
        }
    }

    /// The request in flight went unanswered: sent again, or the download given up.
    pub fn on_timeout(&mut self) -> Step {
        self.timeouts += 1;
        let Some((req, tries)) = self.pending.clone() else {
            return match self.phase {
                Phase::Reading => self.next_read(),
                _ => Step::Wait,
            };
        };
        if tries >= TRIES {
            if self.phase == Phase::Closing {
                // The file is whole; a session the server does not close it times out.
                self.phase = Phase::Finished;
                self.pending = None;
                return Step::Done(std::mem::take(&mut self.data));
            }
            let why = format!(
                "no FTP reply to {} of {} after {tries} tries",
                op_name(req.opcode),
                self.path
            );
            return self.fail(why);
        }
        if self.phase == Phase::Reading && req.opcode == Opcode::BurstReadFile.byte() {
            // A burst cut off: ask again from what is still missing, a new request (a
            // try lost only when the burst brought nothing).
            let tried = if self.progress { 0 } else { tries };
            let step = self.next_read();
            if let Some((_, t)) = self.pending.as_mut() {
                *t = tried + 1;
            }
            return step;
        }
        self.pending = Some((req.clone(), tries + 1));
        self.requests += 1;
        Step::Send(req)
    }

    /// Keeps `bytes` at `offset`; whether any of them were new.
    fn store(&mut self, offset: u32, bytes: &[u8]) -> bool {
        let size = self.data.len() as u64;
        let start = offset as u64;
        if bytes.is_empty() || start >= size {
            return false;
        }
        let end = (start + bytes.len() as u64).min(size);
        let (a, b) = (start as u32, end as u32);
        let covered = self.have.iter().any(|(x, y)| *x <= a && b <= *y);
        if covered {
            return false;
        }
        self.data[a as usize..b as usize].copy_from_slice(&bytes[..(b - a) as usize]);
        self.have.push((a, b));
        self.have.sort_unstable();
        let mut merged: Vec<(u32, u32)> = Vec::with_capacity(self.have.len());
        for (x, y) in self.have.drain(..) {
            match merged.last_mut() {
                Some(last) if x <= last.1 => last.1 = last.1.max(y),
                _ => merged.push((x, y)),
            }
        }
        self.have = merged;
        true
    }

    /// The first byte range missing: (offset, length up to the next byte held or the
    /// end), None once the file is whole.
    fn missing(&self) -> Option<(u32, u32)> {
        let size = self.data.len() as u32;
        let mut at = 0;
        for (a, b) in &self.have {
            if *a > at {
                return Some((at, a - at));
            }
            at = at.max(*b);
        }
        (at < size).then_some((at, size - at))
    }

    /// The next read: a burst from the first byte missing when nothing after it is held,
    /// a plain read of the hole otherwise; TerminateSession once the file is whole.
    fn next_read(&mut self) -> Step {
        match self.missing() {
            None => {
                self.phase = Phase::Closing;
                self.request(Opcode::TerminateSession, 0, vec![])
            }
            Some((at, len)) => {
                let tail = at + len == self.data.len() as u32;
                if tail {
                    self.request(Opcode::BurstReadFile, at, vec![0; MAX_DATA])
                } else {
                    let n = (len as usize).min(MAX_DATA);
                    self.request(Opcode::ReadFile, at, vec![0; n])
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A server as the spec has it (the emulators' own is in `sim`, which the link may
    /// not import): one session, id 2; bursts of `BURST` packets.
    #[derive(Default)]
    struct FtpServer {
        file: Option<Vec<u8>>,
        open: bool,
    }

    const BURST: usize = 100;

    impl FtpServer {
        fn put(&mut self, _name: String, bytes: Vec<u8>) {
            self.file = Some(bytes);
        }

        fn handle(&mut self, wire: &[u8], _now: f64) -> Vec<Packet> {
            let mut req = Packet::parse(wire).unwrap();
            let file = self.file.clone().unwrap_or_default();
            match req.op() {
                Some(Opcode::OpenFileRo) if self.file.is_none() => {
                    vec![req.nak(FtpError::FileNotFound)]
                }
                Some(Opcode::OpenFileRo) => {
                    self.open = true;
                    req.session = 2;
                    vec![req.ack((file.len() as u32).to_le_bytes().to_vec(), 0)]
                }
                Some(Opcode::ResetSessions) => {
                    self.open = false;
                    vec![req.ack(vec![], 0)]
                }
                _ if !self.open || req.session != 2 => vec![req.nak(FtpError::InvalidSession)],
                Some(Opcode::TerminateSession) => {
                    self.open = false;
                    vec![req.ack(vec![], 0)]
                }
                Some(Opcode::ReadFile | Opcode::BurstReadFile) => {
                    let mut at = req.offset as usize;
                    if at >= file.len() {
                        return vec![req.nak(FtpError::Eof)];
                    }
                    let burst = req.op() == Some(Opcode::BurstReadFile);
                    let mut out = Vec::new();
                    while at < file.len() && (out.is_empty() || burst && out.len() < BURST) {
                        let n = MAX_DATA.min(file.len() - at).min(req.data.len().max(1));
                        let mut p = req.ack(file[at..at + n].to_vec(), at as u32);
                        p.seq = req.seq.wrapping_add(1 + out.len() as u16);
                        out.push(p);
                        at += n;
                    }
                    if burst {
                        out.last_mut().unwrap().burst_complete = true;
                    }
                    out
                }
                _ => vec![req.nak(FtpError::UnknownCommand)],
            }
        }
    }

    fn file(n: usize) -> Vec<u8> {
        (0..n).map(|i| (i * 7 % 251) as u8).collect()
    }

    /// Runs a download against `server`, passing each reply through `wire` (which may
    /// drop, repeat or change it); the result and the requests sent.
    fn run(
        server: &mut FtpServer,
        mut wire: impl FnMut(usize, Packet) -> Vec<Packet>,
    ) -> (Result<Vec<u8>, String>, usize) {
        let mut d = Download::new("/DCIM/IMG_0000.jpg", 10);
        let mut step = d.start();
        let mut sent = 0;
        let mut n = 0;
        for _ in 0..10_000 {
            match step {
                Step::Send(p) => {
                    sent += 1;
                    let replies = server.handle(&p.encode(), 0.0);
                    let mut next = Step::Wait;
                    for r in replies {
                        n += 1;
                        for r in wire(n, r) {
                            let s = d.on_reply(&Packet::parse(&r.encode()).unwrap());
                            if s != Step::Wait {
                                next = s;
                            }
                        }
                    }
                    step = match next {
                        Step::Wait => d.on_timeout(),
                        s => s,
                    };
                }
                Step::Wait => step = d.on_timeout(),
                Step::Done(b) => return (Ok(b), sent),
                Step::Failed(w) => return (Err(w), sent),
            }
        }
        panic!("the download never ended");
    }

    fn server_with(bytes: &[u8]) -> FtpServer {
        let mut s = FtpServer::default();
        s.put("IMG_0000.jpg".into(), bytes.to_vec());
        s
    }

    #[test]
    fn a_file_comes_whole_in_bursts_and_the_session_is_closed() {
        let want = file(100_000);
        let mut s = server_with(&want);
        let (got, sent) = run(&mut s, |_, p| vec![p]);
        assert_eq!(got.unwrap(), want);
        // Open, ceil(100000 / (100 * 239)) = 5 bursts, terminate.
        assert_eq!(sent, 1 + 5 + 1);
    }

    #[test]
    fn lost_packets_leave_holes_that_are_read_again_and_duplicates_change_nothing() {
        let want = file(60_000);
        let mut s = server_with(&want);
        // Every 13th reply lost; every 7th doubled.
        let (got, _) = run(&mut s, |n, p| match (n % 13, n % 7) {
            (5, _) => vec![],
            (_, 3) => vec![p.clone(), p],
            _ => vec![p],
        });
        assert_eq!(got.unwrap(), want);
    }

    #[test]
    fn a_last_burst_packet_lost_is_asked_for_again_after_the_timeout() {
        let want = file(3_000);
        let mut s = server_with(&want);
        let mut dropped_once = false;
        let (got, _) = run(&mut s, |_, p| {
            if p.burst_complete && !dropped_once {
                dropped_once = true;
                return vec![];
            }
            vec![p]
        });
        assert_eq!(got.unwrap(), want);
    }

    #[test]
    fn an_empty_file_opens_and_closes() {
        let mut s = server_with(&[]);
        let (got, sent) = run(&mut s, |_, p| vec![p]);
        assert_eq!(got.unwrap(), Vec::<u8>::new());
        assert_eq!(sent, 2);
    }

    #[test]
    fn a_missing_file_is_a_failure_naming_the_path_and_the_error() {
        let mut s = FtpServer::default();
        let (got, _) = run(&mut s, |_, p| vec![p]);
        let why = got.unwrap_err();
        assert!(
            why.contains("/DCIM/IMG_0000.jpg") && why.contains("FileNotFound"),
            "{why}"
        );
    }

    #[test]
    fn a_session_lost_mid_transfer_is_a_failure_with_the_reason() {
        let want = file(50_000);
        let mut s = server_with(&want);
        let mut replies = 0;
        let mut d = Download::new("/DCIM/IMG_0000.jpg", 0);
        let Step::Send(open) = d.start() else {
            panic!()
        };
        let mut step = Step::Wait;
        for r in s.handle(&open.encode(), 0.0) {
            step = d.on_reply(&r);
        }
        let Step::Send(burst) = step.clone() else {
            panic!("{step:?}")
        };
        // The server forgot every session (it restarted) before the burst came.
        let reset = Packet {
            opcode: Opcode::ResetSessions.byte(),
            ..Packet::default()
        };
        s.handle(&reset.encode(), 0.0);
        for r in s.handle(&burst.encode(), 0.0) {
            replies += 1;
            step = d.on_reply(&r);
        }
        assert_eq!(replies, 1);
        let Step::Failed(why) = step else {
            panic!("{step:?}")
        };
        assert!(why.contains("InvalidSession"), "{why}");
    }

    #[test]
    fn replies_to_nothing_in_flight_wrong_sequence_or_wrong_session_are_dropped() {
        let mut d = Download::new("/a.jpg", 100);
        let Step::Send(open) = d.start() else {
            panic!()
        };
        assert_eq!(open.seq, 100);
        // A stale reply (its sequence number answers an older request).
        let mut stale = open.ack(vec![10, 0, 0, 0], 0);
        stale.seq = 100;
        assert_eq!(d.on_reply(&stale), Step::Wait);
        // A reply to another opcode.
        let mut other = open.ack(vec![10, 0, 0, 0], 0);
        other.req_opcode = Opcode::ListDirectory.byte();
        assert_eq!(d.on_reply(&other), Step::Wait);
        assert_eq!(d.dropped, 2);
        let mut ok = open.ack(vec![10, 0, 0, 0], 0);
        ok.session = 3;
        let Step::Send(burst) = d.on_reply(&ok) else {
            panic!()
        };
        assert_eq!((burst.session, burst.seq, burst.offset), (3, 101, 0));
        assert_eq!(burst.op(), Some(Opcode::BurstReadFile));
        // A burst packet in another session: ours was lost.
        let mut strange = burst.ack(vec![1; 10], 0);
        strange.session = 4;
        let Step::Failed(why) = d.on_reply(&strange) else {
            panic!()
        };
        assert!(why.contains("session was lost"), "{why}");
    }

    #[test]
    fn a_server_that_never_answers_fails_after_the_tries() {
        let mut d = Download::new("/a.jpg", 0);
        assert!(matches!(d.start(), Step::Send(_)));
        let mut sends = 1;
        loop {
            match d.on_timeout() {
                Step::Send(p) => {
                    assert_eq!(p.seq, 0, "the same request again");
                    sends += 1;
                }
                Step::Failed(why) => {
                    assert!(why.contains("after 4 tries"), "{why}");
                    break;
                }
                s => panic!("{s:?}"),
            }
        }
        assert_eq!(sends, TRIES);
        // What the debug log counts: every try a request, every wait run out a timeout.
        assert_eq!((d.requests, d.timeouts), (TRIES, TRIES));
    }

    #[test]
    fn a_size_past_the_limit_and_a_nak_while_reading_are_failures() {
        let mut d = Download::new("/a.jpg", 0);
        let Step::Send(open) = d.start() else {
            panic!()
        };
        let big = open.ack((MAX_FILE + 1).to_le_bytes().to_vec(), 0);
        assert!(matches!(d.on_reply(&big), Step::Failed(w) if w.contains("more than")));
        let mut d = Download::new("/a.jpg", 0);
        let Step::Send(open) = d.start() else {
            panic!()
        };
        let Step::Send(burst) = d.on_reply(&open.ack(vec![50, 0, 0, 0], 0)) else {
            panic!()
        };
        let Step::Failed(why) = d.on_reply(&burst.nak(FtpError::Fail)) else {
            panic!()
        };
        assert!(
            why.contains("BurstReadFile") && why.contains("Fail"),
            "{why}"
        );
    }
}
