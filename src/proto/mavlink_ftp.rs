//! MAVLink FTP's wire format: the 12-byte header and the data that fill the 251-byte
//! payload of FILE_TRANSFER_PROTOCOL (mavlink.io/en/services/ftp.html): sequence
//! number (u16, little-endian), session, opcode, data size, the request's opcode in a
//! reply, burst-complete, padding, offset (u32), then up to 239 bytes of data. A reply's
//! sequence number is the request's plus one. Parsing never trusts the size byte: a
//! size past the data there is refused, and nothing panics on any 251 bytes.

/// Bytes of a FILE_TRANSFER_PROTOCOL payload.
pub const PAYLOAD_LEN: usize = 251;
/// Bytes of the header in it.
pub const HEADER_LEN: usize = 12;
/// The most data one packet carries.
pub const MAX_DATA: usize = PAYLOAD_LEN - HEADER_LEN;

/// The opcodes (requests from the client, ACK and NAK from the server).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Opcode {
    /// Ignored, always acknowledged.
    None,
    /// Closes one session.
    TerminateSession,
    /// Closes every session.
    ResetSessions,
    /// Lists a directory from an entry offset.
    ListDirectory,
    /// Opens a file to read; the reply gives the session and the file's size.
    OpenFileRo,
    /// Reads `size` bytes at `offset` of a session's file.
    ReadFile,
    /// Creates a file to write.
    CreateFile,
    /// Writes to a session's file.
    WriteFile,
    /// Removes a file.
    RemoveFile,
    /// Creates a directory.
    CreateDirectory,
    /// Removes an empty directory.
    RemoveDirectory,
    /// Opens a file to write.
    OpenFileWo,
    /// Truncates a file.
    TruncateFile,
    /// Renames a file.
    Rename,
    /// The CRC32 of a file.
    CalcFileCrc32,
    /// Streams a session's file from `offset` in many replies.
    BurstReadFile,
    /// A reply: done.
    Ack,
    /// A reply: refused, with an `FtpError` in the first data byte.
    Nak,
}

impl Opcode {
    const TABLE: [(u8, Opcode); 18] = [
        (0, Opcode::None),
        (1, Opcode::TerminateSession),
        (2, Opcode::ResetSessions),
        (3, Opcode::ListDirectory),
        (4, Opcode::OpenFileRo),
        (5, Opcode::ReadFile),
        (6, Opcode::CreateFile),
        (7, Opcode::WriteFile),
        (8, Opcode::RemoveFile),
        (9, Opcode::CreateDirectory),
        (10, Opcode::RemoveDirectory),
        (11, Opcode::OpenFileWo),
        (12, Opcode::TruncateFile),
        (13, Opcode::Rename),
        (14, Opcode::CalcFileCrc32),
        (15, Opcode::BurstReadFile),
        (128, Opcode::Ack),
        (129, Opcode::Nak),
    ];

    /// The opcode of a byte, if it is one.
    pub fn of(byte: u8) -> Option<Opcode> {
        Opcode::TABLE
            .iter()
            .find(|(b, _)| *b == byte)
            .map(|(_, o)| *o)
    }

    /// Its byte on the wire.
    pub fn byte(self) -> u8 {
        Opcode::TABLE
            .iter()
            .find(|(_, o)| *o == self)
            .map_or(0, |(b, _)| *b)
    }
}

/// The error codes a NAK carries in its first data byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FtpError {
    /// Unknown failure.
    Fail = 1,
    /// Failed with an errno in the second data byte.
    FailErrno = 2,
    /// The size byte is wrong for the opcode.
    InvalidDataSize = 3,
    /// No such session is open.
    InvalidSession = 4,
    /// Every session is in use.
    NoSessionsAvailable = 5,
    /// The offset is past the end of the file or the listing.
    Eof = 6,
    /// An opcode the server does not carry out.
    UnknownCommand = 7,
    /// The file exists already.
    FileExists = 8,
    /// The file is write-protected.
    FileProtected = 9,
    /// No such file or directory.
    FileNotFound = 10,
}

impl FtpError {
    /// The error of a NAK's first data byte, if it is one.
    pub fn of(byte: u8) -> Option<FtpError> {
        use FtpError::*;
        [
            Fail,
            FailErrno,
            InvalidDataSize,
            InvalidSession,
            NoSessionsAvailable,
            Eof,
            UnknownCommand,
            FileExists,
            FileProtected,
            FileNotFound,
        ]
        .into_iter()
        .find(|e| *e as u8 == byte)
    }
}

/// One FTP packet: a request or a reply.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Packet {
    /// Sequence number.
    pub seq: u16,
    /// Session id.
    pub session: u8,
    /// The opcode byte (see `Opcode::of`; an unknown one is kept to be refused).
    pub opcode: u8,
    /// In a reply, the opcode of the request it answers.
    pub req_opcode: u8,
    /// In a burst reply: the last packet of this burst.
    pub burst_complete: bool,
    /// Byte offset (read) or entry offset (list).
    pub offset: u32,
    /// The data, at most `MAX_DATA` bytes.
    pub data: Vec<u8>,
}

/// Why a payload is not a packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// Shorter than the header.
    #[error("{0} bytes: shorter than the 12-byte FTP header")]
    Short(usize),
    /// The size byte names more data than there is (or than a packet holds).
    #[error("size {size} with {room} bytes of data room")]
    Size {
        /// The size byte.
        size: u8,
        /// The data bytes present.
        room: usize,
    },
}

impl Packet {
    /// Reads a payload (FILE_TRANSFER_PROTOCOL's 251 bytes, or fewer).
    pub fn parse(payload: &[u8]) -> Result<Packet, ParseError> {
        if payload.len() < HEADER_LEN {
            return Err(ParseError::Short(payload.len()));
        }
        let size = payload[4];
        let room = (payload.len() - HEADER_LEN).min(MAX_DATA);
        if size as usize > room {
            return Err(ParseError::Size { size, room });
        }
        Ok(Packet {
            seq: u16::from_le_bytes([payload[0], payload[1]]),
            session: payload[2],
            opcode: payload[3],
            req_opcode: payload[5],
            burst_complete: payload[6] != 0,
            offset: u32::from_le_bytes([payload[8], payload[9], payload[10], payload[11]]),
            data: payload[HEADER_LEN..HEADER_LEN + size as usize].to_vec(),
        })
    }

    /// The payload on the wire (data beyond `MAX_DATA` is cut off).
    pub fn encode(&self) -> [u8; PAYLOAD_LEN] {
        let mut out = [0u8; PAYLOAD_LEN];
        let n = self.data.len().min(MAX_DATA);
        out[0..2].copy_from_slice(&self.seq.to_le_bytes());
        out[2] = self.session;
        out[3] = self.opcode;
        out[4] = n as u8;
        out[5] = self.req_opcode;
        out[6] = self.burst_complete as u8;
        out[8..12].copy_from_slice(&self.offset.to_le_bytes());
        out[HEADER_LEN..HEADER_LEN + n].copy_from_slice(&self.data[..n]);
        out
    }

    /// The request's opcode, if it is a known one.
    pub fn op(&self) -> Option<Opcode> {
        Opcode::of(self.opcode)
    }

    /// The data as a path: up to the first NUL, if it is UTF-8.
    pub fn path(&self) -> Option<&str> {
        let end = self
            .data
            .iter()
            .position(|b| *b == 0)
            .unwrap_or(self.data.len());
        std::str::from_utf8(&self.data[..end]).ok()
    }

    /// An ACK of `self` carrying `data` (cut to `MAX_DATA`) at `offset`.
    pub fn ack(&self, data: Vec<u8>, offset: u32) -> Packet {
        let mut data = data;
        data.truncate(MAX_DATA);
        Packet {
            seq: self.seq.wrapping_add(1),
            session: self.session,
            opcode: Opcode::Ack.byte(),
            req_opcode: self.opcode,
            burst_complete: false,
            offset,
            data,
        }
    }

    /// A NAK of `self` with `error`.
    pub fn nak(&self, error: FtpError) -> Packet {
        Packet {
            seq: self.seq.wrapping_add(1),
            session: self.session,
            opcode: Opcode::Nak.byte(),
            req_opcode: self.opcode,
            burst_complete: false,
            offset: 0,
            data: vec![error as u8],
        }
    }

    /// The error of a NAK, if this is one with a known code.
    pub fn nak_error(&self) -> Option<FtpError> {
        (self.op() == Some(Opcode::Nak))
            .then(|| self.data.first().and_then(|b| FtpError::of(*b)))
            .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packet_round_trips_through_the_wire_layout() {
        let p = Packet {
            seq: 0x1234,
            session: 2,
            opcode: Opcode::ReadFile.byte(),
            req_opcode: 0,
            burst_complete: true,
            offset: 0x0102_0304,
            data: b"abc".to_vec(),
        };
        let wire = p.encode();
        // The layout the spec gives, byte by byte.
        assert_eq!(&wire[..12], &[0x34, 0x12, 2, 5, 3, 0, 1, 0, 4, 3, 2, 1]);
        assert_eq!(&wire[12..15], b"abc");
        assert_eq!(Packet::parse(&wire).unwrap(), p);
    }

    #[test]
    fn a_size_past_the_data_is_refused_and_nothing_short_parses() {
        let mut wire = [0u8; PAYLOAD_LEN];
        wire[4] = 240;
        assert_eq!(
            Packet::parse(&wire),
            Err(ParseError::Size {
                size: 240,
                room: 239
            })
        );
        wire[4] = 5;
        assert!(matches!(
            Packet::parse(&wire[..15]),
            Err(ParseError::Size { size: 5, room: 3 })
        ));
        assert_eq!(Packet::parse(&wire[..11]), Err(ParseError::Short(11)));
        wire[4] = 239;
        assert_eq!(Packet::parse(&wire).unwrap().data.len(), 239);
    }

    #[test]
    fn replies_count_on_from_the_request_and_name_it() {
        let req = Packet {
            seq: u16::MAX,
            session: 1,
            opcode: Opcode::OpenFileRo.byte(),
            data: b"/DCIM/a.jpg\0".to_vec(),
            ..Packet::default()
        };
        assert_eq!(req.path(), Some("/DCIM/a.jpg"));
        let ack = req.ack(vec![0; 300], 7);
        assert_eq!(
            (ack.seq, ack.op(), ack.req_opcode),
            (0, Some(Opcode::Ack), 4)
        );
        assert_eq!((ack.data.len(), ack.offset, ack.session), (MAX_DATA, 7, 1));
        let nak = req.nak(FtpError::FileNotFound);
        assert_eq!(nak.op(), Some(Opcode::Nak));
        assert_eq!(nak.nak_error(), Some(FtpError::FileNotFound));
        assert_eq!(nak.data, vec![10]);
        assert_eq!(ack.nak_error(), None);
    }

    #[test]
    fn every_opcode_byte_maps_back_and_unknown_ones_do_not() {
        for b in 0..=255u8 {
            if let Some(o) = Opcode::of(b) {
                assert_eq!(o.byte(), b);
            }
        }
        assert_eq!(Opcode::of(16), None);
        assert_eq!(Opcode::of(15), Some(Opcode::BurstReadFile));
        assert_eq!(FtpError::of(6), Some(FtpError::Eof));
        assert_eq!(FtpError::of(0), None);
    }
}
