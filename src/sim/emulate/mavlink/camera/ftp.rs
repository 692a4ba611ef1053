//! The camera's MAVLink FTP server: its stills, read-only, in `/DCIM`. It lists
//! directories (ListDirectory), opens a file to read (OpenFileRO), reads it a packet at
//! a time (ReadFile) or in bursts (BurstReadFile), and ends sessions (TerminateSession,
//! ResetSessions). One session at a time, as PX4's server keeps; a session idle for
//! `SESSION_IDLE_S` gives way to a new open, so a client that vanished mid-transfer
//! does not lock the camera. Everything else is refused with the spec's error code.

use crate::proto::mavlink_ftp::{FtpError, Opcode, Packet, MAX_DATA};
use std::sync::Arc;

/// The folder the stills are in.
pub const DIR: &str = "DCIM";
/// How many stills the camera keeps (the oldest go first).
pub const KEEP: usize = 16;
/// Seconds after which an idle session gives way to a new open.
pub const SESSION_IDLE_S: f64 = 3.0;
/// Packets in one burst before the next is asked for.
pub const BURST_PACKETS: usize = 100;

#[derive(Debug)]
struct Session {
    id: u8,
    file: Arc<Vec<u8>>,
    used: f64,
}

/// The files and the open session.
#[derive(Debug, Default)]
pub struct FtpServer {
    files: Vec<(String, Arc<Vec<u8>>)>,
    session: Option<Session>,
}

/// A request path split into its parts, `/` and empty parts dropped.
fn parts(path: &str) -> Vec<&str> {
    path.split('/')
        .filter(|p| !p.is_empty() && *p != ".")
        .collect()
}

impl FtpServer {
    /// Keeps `bytes` as `/DCIM/name` (the oldest file goes beyond `KEEP`).
    pub fn put(&mut self, name: String, bytes: Vec<u8>) {
        self.files.retain(|(n, _)| *n != name);
        self.files.push((name, Arc::new(bytes)));
        if self.files.len() > KEEP {
            self.files.remove(0);
        }
    }

    /// The bytes of `/DCIM/name`, if kept.
    pub fn file(&self, name: &str) -> Option<&Arc<Vec<u8>>> {
        self.files.iter().find(|(n, _)| n == name).map(|(_, b)| b)
    }

    /// The replies to one request payload at time `now`, s. A payload that is no
    /// packet gets no reply (there is no sequence number to answer).
    pub fn handle(&mut self, payload: &[u8], now: f64) -> Vec<Packet> {
        let req = match Packet::parse(payload) {
            Ok(p) => p,
            Err(_) if payload.len() >= 12 => {
                // The header is there, the size is not: answer it as the spec says.
                let mut head = payload[..12].to_vec();
                head[4] = 0;
                return Packet::parse(&head)
                    .map(|p| vec![p.nak(FtpError::InvalidDataSize)])
                    .unwrap_or_default();
            }
            Err(_) => return vec![],
        };
        let reply = match req.op() {
            Some(Opcode::None) => req.ack(vec![], 0),
            Some(Opcode::TerminateSession) => self.terminate(&req),
            Some(Opcode::ResetSessions) => {
                self.session = None;
                req.ack(vec![], 0)
            }
            Some(Opcode::ListDirectory) => self.list(&req),
            Some(Opcode::OpenFileRo) => self.open(&req, now),
            Some(Opcode::ReadFile) => self.read(&req, now),
            Some(Opcode::BurstReadFile) => return self.burst(&req, now),
            _ => req.nak(FtpError::UnknownCommand),
        };
        vec![reply]
    }

    fn terminate(&mut self, req: &Packet) -> Packet {
        match &self.session {
            Some(s) if s.id == req.session => {
                self.session = None;
                req.ack(vec![], 0)
            }
            _ => req.nak(FtpError::InvalidSession),
        }
    }

    /// The entries of a directory, `F<name>\t<size>` or `D<name>`.
    fn entries(&self, path: &str) -> Option<Vec<String>> {
        match parts(path).as_slice() {
            [] => Some(vec![format!("D{DIR}")]),
            [d] if *d == DIR => Some(
                self.files
                    .iter()
                    .map(|(n, b)| format!("F{n}\t{}", b.len()))
                    .collect(),
            ),
            _ => None,
        }
    }

    fn list(&self, req: &Packet) -> Packet {
        let Some(entries) = req.path().and_then(|p| self.entries(p)) else {
            return req.nak(FtpError::FileNotFound);
        };
        let from = req.offset as usize;
        if from >= entries.len() {
            return req.nak(FtpError::Eof);
        }
        let mut data = Vec::new();
        for e in &entries[from..] {
            if data.len() + e.len() + 1 > MAX_DATA {
                break;
            }
            data.extend_from_slice(e.as_bytes());
            data.push(0);
        }
        req.ack(data, req.offset)
    }

    fn open(&mut self, req: &Packet, now: f64) -> Packet {
        let file = match req.path().map(parts).as_deref() {
            Some([d, name]) if *d == DIR => self.file(name).cloned(),
            _ => None,
        };
        let Some(file) = file else {
            return req.nak(FtpError::FileNotFound);
        };
        if self
            .session
            .as_ref()
            .is_some_and(|s| now - s.used < SESSION_IDLE_S)
        {
            return req.nak(FtpError::NoSessionsAvailable);
        }
        let size = (file.len() as u32).to_le_bytes().to_vec();
        self.session = Some(Session {
            id: 0,
            file,
            used: now,
        });
        let mut ack = req.ack(size, 0);
        ack.session = 0;
        ack
    }

    /// The open session `req` names, marked used.
    fn session_of(&mut self, req: &Packet, now: f64) -> Option<&Session> {
        let s = self.session.as_mut().filter(|s| s.id == req.session)?;
        s.used = now;
        Some(s)
    }

    fn read(&mut self, req: &Packet, now: f64) -> Packet {
        let Some(s) = self.session_of(req, now) else {
            return req.nak(FtpError::InvalidSession);
        };
        let at = req.offset as usize;
        if at >= s.file.len() {
            return req.nak(FtpError::Eof);
        }
        // A read's size byte is how much it wants (its data bytes are not data); a
        // request that says 0 gets a packet's worth.
        let want = match req.data.len() {
            0 => MAX_DATA,
            n => n,
        };
        let n = want.min(s.file.len() - at);
        req.ack(s.file[at..at + n].to_vec(), req.offset)
    }

    fn burst(&mut self, req: &Packet, now: f64) -> Vec<Packet> {
        let Some(s) = self.session_of(req, now) else {
            return vec![req.nak(FtpError::InvalidSession)];
        };
        let file = s.file.clone();
        let mut at = req.offset as usize;
        if at >= file.len() {
            return vec![req.nak(FtpError::Eof)];
        }
        let mut out = Vec::new();
        while at < file.len() && out.len() < BURST_PACKETS {
            let n = MAX_DATA.min(file.len() - at);
            let mut p = req.ack(file[at..at + n].to_vec(), at as u32);
            p.seq = req.seq.wrapping_add(1 + out.len() as u16);
            out.push(p);
            at += n;
        }
        if let Some(last) = out.last_mut() {
            last.burst_complete = true;
        }
        out
    }
}
