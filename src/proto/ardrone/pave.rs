//! PaVE: the AR.Drone 2.0's video framing over TCP 5555. Each frame is a header
//! ("PaVE", version, codec, header size, payload size, sizes, frame number, timestamp,
//! frame type, ...) then an H.264 Annex-B payload. Some firmware sends 68-byte headers:
//! always skip `header size` bytes.

/// The signature.
pub(crate) const SIGNATURE: &[u8; 4] = b"PaVE";
/// Codec 4: H.264.
pub const CODEC_H264: u8 = 4;
/// The largest payload accepted (a 1280x720 I-frame is far smaller).
pub(crate) const MAX_PAYLOAD: u32 = 4 << 20;

/// A PaVE header's fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Version.
    pub version: u8,
    /// Codec (4 = H.264).
    pub codec: u8,
    /// Header size: 64, or 68 on some firmware.
    pub header_size: u16,
    /// Payload size.
    pub payload_size: u32,
    /// Encoded width.
    pub width: u16,
    /// Encoded height.
    pub height: u16,
    /// Frame number.
    pub frame_number: u32,
    /// Timestamp, ms.
    pub timestamp_ms: u32,
    /// 1 IDR, 2 I, 3 P.
    pub frame_type: u8,
}

/// Why the stream could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(crate) enum PaveError {
    /// A header field that cannot be right.
    #[error("bad PaVE header: {0}")]
    Header(&'static str),
}

impl Header {
    /// The header's bytes (`header_size` long, the rest zeros).
    pub fn encode(&self) -> Vec<u8> {
        let mut b = vec![0u8; self.header_size as usize];
        b[0..4].copy_from_slice(SIGNATURE);
        b[4] = self.version;
        b[5] = self.codec;
        b[6..8].copy_from_slice(&self.header_size.to_le_bytes());
        b[8..12].copy_from_slice(&self.payload_size.to_le_bytes());
        b[12..14].copy_from_slice(&self.width.to_le_bytes());
        b[14..16].copy_from_slice(&self.height.to_le_bytes());
        b[16..18].copy_from_slice(&self.width.to_le_bytes());
        b[18..20].copy_from_slice(&self.height.to_le_bytes());
        b[20..24].copy_from_slice(&self.frame_number.to_le_bytes());
        b[24..28].copy_from_slice(&self.timestamp_ms.to_le_bytes());
        b[28] = 1; // total chunks
        b[29] = 0; // chunk index
        b[30] = self.frame_type;
        b
    }

    fn decode(b: &[u8]) -> Result<Header, PaveError> {
        let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
        let u32_at = |i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
        let h = Header {
            version: b[4],
            codec: b[5],
            header_size: u16_at(6),
            payload_size: u32_at(8),
            width: u16_at(12),
            height: u16_at(14),
            frame_number: u32_at(20),
            timestamp_ms: u32_at(24),
            frame_type: b[30],
        };
        if h.header_size < 32 || h.header_size > 1024 {
            return Err(PaveError::Header("header size out of range"));
        }
        if h.payload_size > MAX_PAYLOAD {
            return Err(PaveError::Header("payload larger than 4 MB"));
        }
        Ok(h)
    }
}

/// Reassembles PaVE frames from TCP bytes as they come. Bytes before a signature (a
/// stream joined mid-frame, garbage) are skipped and counted.
#[derive(Debug, Default)]
pub struct Reader {
    buf: Vec<u8>,
    /// Bytes skipped looking for a signature.
    pub skipped: u64,
    /// Headers rejected.
    pub bad_headers: u64,
}

impl Reader {
    /// A new reader.
    pub fn new() -> Reader {
        Reader::default()
    }

    /// Adds bytes from the socket.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next whole frame: its header and H.264 payload.
    pub fn next_frame(&mut self) -> Option<(Header, Vec<u8>)> {
        loop {
            let at = self.buf.windows(4).position(|w| w == SIGNATURE);
            match at {
                None => {
                    // Keep the last 3 bytes: a signature may be cut across reads.
                    let keep = self.buf.len().min(3);
                    let drop = self.buf.len() - keep;
                    self.skipped += drop as u64;
                    self.buf.drain(..drop);
                    return None;
                }
                Some(0) => {}
                Some(n) => {
                    self.skipped += n as u64;
                    self.buf.drain(..n);
                }
            }
            if self.buf.len() < 32 {
                return None;
            }
            let h = match Header::decode(&self.buf) {
                Ok(h) => h,
                Err(_) => {
                    self.bad_headers += 1;
                    self.buf.drain(..4);
                    continue;
                }
            };
            let total = h.header_size as usize + h.payload_size as usize;
            if self.buf.len() < total {
                return None;
            }
            let payload = self.buf[h.header_size as usize..total].to_vec();
            self.buf.drain(..total);
            return Some((h, payload));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(size: u16, payload: u32, n: u32) -> Header {
        Header {
            version: 3,
            codec: CODEC_H264,
            header_size: size,
            payload_size: payload,
            width: 1280,
            height: 720,
            frame_number: n,
            timestamp_ms: 33 * n,
            frame_type: if n == 0 { 1 } else { 3 },
        }
    }

    #[test]
    fn frames_with_64_and_68_byte_headers_are_read() {
        let mut r = Reader::new();
        let mut stream = Vec::new();
        for (i, size) in [64u16, 68, 64].iter().enumerate() {
            let payload = vec![i as u8 + 1; 100 + i];
            stream.extend(header(*size, payload.len() as u32, i as u32).encode());
            stream.extend(&payload);
        }
        // Fed in awkward pieces.
        for chunk in stream.chunks(37) {
            r.push(chunk);
        }
        for i in 0..3u32 {
            let (h, p) = r.next_frame().unwrap();
            assert_eq!(h.frame_number, i);
            assert_eq!(p, vec![i as u8 + 1; 100 + i as usize]);
        }
        assert!(r.next_frame().is_none());
        assert_eq!(r.skipped, 0);
    }

    #[test]
    fn garbage_and_bad_headers_are_skipped_and_counted() {
        let mut r = Reader::new();
        r.push(b"junk before the frame");
        let mut bad = header(64, 10, 0).encode();
        bad[6] = 2; // header size 2: impossible
        bad[7] = 0;
        r.push(&bad);
        let good = header(64, 5, 9);
        r.push(&good.encode());
        r.push(&[7; 5]);
        let (h, p) = r.next_frame().unwrap();
        assert_eq!((h.frame_number, p), (9, vec![7; 5]));
        assert!(r.skipped >= 21);
        assert_eq!(r.bad_headers, 1);
    }
}
