//! H.264 over RTP (RFC 6184), the way MAVLink vehicles usually stream video (UDP 5600):
//! single NAL unit packets and FU-A fragments, the marker bit on an access unit's last
//! packet. The packetizer serves the emulator; the depacketizer the link.

/// The dynamic payload type used for H.264.
pub(crate) const PAYLOAD_TYPE: u8 = 96;
/// Largest RTP payload sent (fits a 1500-byte MTU with IP and UDP headers).
pub(crate) const MAX_PAYLOAD: usize = 1400;
const FU_A: u8 = 28;
const STAP_A: u8 = 24;

/// Splits Annex-B bytes into NAL units (start codes removed).
pub(crate) fn nal_units(annexb: &[u8]) -> Vec<&[u8]> {
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= annexb.len() {
        if annexb[i] == 0 && annexb[i + 1] == 0 && annexb[i + 2] == 1 {
            starts.push(i + 3);
            i += 3;
        } else {
            i += 1;
        }
    }
    let mut out = Vec::new();
    for (k, &s) in starts.iter().enumerate() {
        let mut end = starts.get(k + 1).map_or(annexb.len(), |n| n - 3);
        while end > s && annexb[end - 1] == 0 {
            end -= 1; // the zero of a 4-byte start code, or trailing zeros
        }
        if end > s {
            out.push(&annexb[s..end]);
        }
    }
    out
}

/// Makes RTP packets of access units.
#[derive(Debug)]
pub struct Packetizer {
    seq: u16,
    ssrc: u32,
}

impl Packetizer {
    /// A packetizer with this stream id.
    pub fn new(ssrc: u32) -> Packetizer {
        Packetizer { seq: 0, ssrc }
    }

    fn header(&mut self, marker: bool, timestamp: u32) -> Vec<u8> {
        let mut h = Vec::with_capacity(MAX_PAYLOAD + 12);
        h.push(0x80);
        h.push(PAYLOAD_TYPE | if marker { 0x80 } else { 0 });
        h.extend_from_slice(&self.seq.to_be_bytes());
        h.extend_from_slice(&timestamp.to_be_bytes());
        h.extend_from_slice(&self.ssrc.to_be_bytes());
        self.seq = self.seq.wrapping_add(1);
        h
    }

    /// The packets of one access unit (Annex-B), stamped `timestamp` (90 kHz).
    pub fn packetize(&mut self, annexb: &[u8], timestamp: u32) -> Vec<Vec<u8>> {
        let nals = nal_units(annexb);
        let mut out = Vec::new();
        for (k, nal) in nals.iter().enumerate() {
            let last_nal = k + 1 == nals.len();
            if nal.len() <= MAX_PAYLOAD {
                let mut p = self.header(last_nal, timestamp);
                p.extend_from_slice(nal);
                out.push(p);
                continue;
            }
            let (head, body) = (nal[0], &nal[1..]);
            let chunks: Vec<&[u8]> = body.chunks(MAX_PAYLOAD - 2).collect();
            for (j, c) in chunks.iter().enumerate() {
                let (first, last) = (j == 0, j + 1 == chunks.len());
                let mut p = self.header(last_nal && last, timestamp);
                p.push((head & 0xe0) | FU_A);
                p.push((head & 0x1f) | if first { 0x80 } else { 0 } | if last { 0x40 } else { 0 });
                p.extend_from_slice(c);
                out.push(p);
            }
        }
        out
    }
}

/// Reassembles access units from RTP packets. A lost packet (a gap in sequence numbers)
/// drops the unit it was in; the decoder waits for the next key frame.
#[derive(Debug, Default)]
pub struct Depacketizer {
    unit: Vec<u8>,
    last_seq: Option<u16>,
    broken: bool,
    in_fu: bool,
    /// Packets dropped: malformed, or belonging to a unit with a gap.
    pub dropped: u64,
}

impl Depacketizer {
    /// A fresh depacketizer.
    pub fn new() -> Depacketizer {
        Depacketizer::default()
    }

    /// Takes one packet; returns a whole access unit (Annex-B) when one ends.
    pub fn push(&mut self, packet: &[u8]) -> Option<Vec<u8>> {
        if packet.len() < 13 || packet[0] >> 6 != 2 {
            self.dropped += 1;
            return None;
        }
        let cc = (packet[0] & 0x0f) as usize;
        let extension = packet[0] & 0x10 != 0;
        let marker = packet[1] & 0x80 != 0;
        let seq = u16::from_be_bytes([packet[2], packet[3]]);
        let mut at = 12 + 4 * cc;
        if extension {
            if packet.len() < at + 4 {
                self.dropped += 1;
                return None;
            }
            let words = u16::from_be_bytes([packet[at + 2], packet[at + 3]]) as usize;
            at += 4 + 4 * words;
        }
        if at >= packet.len() {
            self.dropped += 1;
            return None;
        }
        if let Some(last) = self.last_seq {
            if seq != last.wrapping_add(1) {
                self.broken = true;
            }
        }
        self.last_seq = Some(seq);
        let payload = &packet[at..];
        let kind = payload[0] & 0x1f;
        match kind {
            1..=23 => {
                self.unit.extend_from_slice(&[0, 0, 0, 1]);
                self.unit.extend_from_slice(payload);
            }
            STAP_A => {
                let mut i = 1;
                while i + 2 <= payload.len() {
                    let n = u16::from_be_bytes([payload[i], payload[i + 1]]) as usize;
                    i += 2;
                    if n == 0 || i + n > payload.len() {
                        self.broken = true;
                        break;
                    }
                    self.unit.extend_from_slice(&[0, 0, 0, 1]);
                    self.unit.extend_from_slice(&payload[i..i + n]);
                    i += n;
                }
            }
            FU_A if payload.len() >= 2 => {
                let (ind, fu) = (payload[0], payload[1]);
                if fu & 0x80 != 0 {
                    self.unit
                        .extend_from_slice(&[0, 0, 0, 1, (ind & 0xe0) | (fu & 0x1f)]);
                    self.in_fu = true;
                } else if !self.in_fu {
                    self.broken = true;
                }
                self.unit.extend_from_slice(&payload[2..]);
                if fu & 0x40 != 0 {
                    self.in_fu = false;
                }
            }
            _ => {
                self.dropped += 1;
                self.broken = true;
            }
        }
        if self.unit.len() > 4 << 20 {
            self.broken = true;
        }
        if !marker {
            return None;
        }
        let unit = std::mem::take(&mut self.unit);
        let broken = std::mem::replace(&mut self.broken, false);
        self.in_fu = false;
        if broken {
            self.dropped += 1;
            None
        } else {
            Some(unit)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Vec<u8> {
        let mut u = vec![
            0, 0, 0, 1, 0x67, 1, 2, 3, 0, 0, 1, 0x68, 4, 5, 0, 0, 0, 1, 0x65,
        ];
        u.extend((0..5000).map(|i| (i % 200 + 1) as u8));
        u
    }

    #[test]
    fn units_survive_packetizing_with_fragments() {
        let mut p = Packetizer::new(7);
        let mut d = Depacketizer::new();
        for ts in [0u32, 3000] {
            let packets = p.packetize(&unit(), ts);
            assert!(packets.len() > 3, "the big NAL is fragmented");
            assert!(packets.iter().all(|p| p.len() <= MAX_PAYLOAD + 12));
            let mut got = None;
            for (i, pk) in packets.iter().enumerate() {
                let r = d.push(pk);
                assert_eq!(r.is_some(), i + 1 == packets.len());
                got = got.or(r);
            }
            let got = got.unwrap();
            assert_eq!(nal_units(&got), nal_units(&unit()));
        }
        assert_eq!(d.dropped, 0);
    }

    #[test]
    fn a_gap_or_junk_drops_the_unit_not_the_stream() {
        let mut p = Packetizer::new(7);
        let mut d = Depacketizer::new();
        let mut packets = p.packetize(&unit(), 0);
        packets.remove(2);
        let mut any = false;
        for pk in &packets {
            any |= d.push(pk).is_some();
        }
        assert!(!any, "a unit with a lost fragment is dropped");
        assert_eq!(d.push(b"short"), None);
        assert_eq!(d.push(&[0u8; 40]), None);
        let good = p.packetize(&unit(), 3000);
        let mut out = None;
        for pk in &good {
            out = out.or(d.push(pk));
        }
        assert!(out.is_some(), "the next unit decodes");
    }
}
