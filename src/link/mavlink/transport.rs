//! Frames to and from the vehicle. Over UDP the link keeps its own socket rather than
//! the `mavlink` crate's, whose `udpin` mode answers whoever sent last: every datagram
//! is read whole into frames (each checksum checked by the crate's reader) together
//! with the address it came from, so that the peer lock can tell the vehicle from
//! strangers, and frames go only to the vehicle's address. TCP carries one
//! peer by construction and keep the crate's connection.

use crate::proto::mavlink::common::MavMessage;
use mavlink::{
    AsyncMavConnection, MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkReader,
};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use tokio::net::UdpSocket;

/// Frames read from one datagram at most; the rest of it is dropped.
const MAX_FRAMES: usize = 64;
/// The address the frames of a TCP link are said to come from.
pub(crate) const STREAM_PEER: SocketAddr =
    SocketAddr::new(std::net::IpAddr::V4(std::net::Ipv4Addr::UNSPECIFIED), 0);

/// What one read gave: the sender's address, the frames whose checksums held, and
/// whether (or how often) bytes in it were not frames.
pub(crate) struct Datagram {
    /// Where it came from.
    pub from: SocketAddr,
    /// The whole frames in it.
    pub frames: Vec<MAVLinkMessageRaw>,
    /// Malformed or cut stretches (at least one when any byte was not a frame).
    pub junk: usize,
}

/// The frames in `bytes`, and how many malformed stretches were found (at least one
/// when any byte was not part of a frame).
pub fn frames_of(bytes: &[u8]) -> (Vec<MAVLinkMessageRaw>, usize) {
    let mut reader = MavlinkReader::new(bytes);
    let mut frames = Vec::new();
    let mut junk = 0;
    for _ in 0..MAX_FRAMES {
        match reader.read_any_raw_message::<MavMessage>() {
            Ok(raw) => frames.push(raw),
            Err(mavlink::error::MessageReadError::Io(_)) => break,
            Err(_) => junk += 1,
        }
    }
    // The reader skips bytes that are not a frame without a word: whatever the frames do
    // not account for was junk.
    let framed: usize = frames.iter().map(|f| bytes_of(f).len()).sum();
    if framed < bytes.len() {
        junk = junk.max(1);
    }
    (frames, junk)
}

/// The bytes of a raw frame as they go on the wire.
pub(crate) fn bytes_of(raw: &MAVLinkMessageRaw) -> &[u8] {
    match raw {
        MAVLinkMessageRaw::V1(m) => m.raw_bytes(),
        MAVLinkMessageRaw::V2(m) => m.raw_bytes(),
    }
}

/// The link's end of the connection.
pub(crate) enum Transport {
    /// A UDP socket of our own; `fixed` is the `udpout:` destination, if one was given.
    Udp {
        /// The socket.
        sock: UdpSocket,
        /// Where every frame goes, whoever the vehicle is.
        fixed: Option<SocketAddr>,
        /// The station's sequence number.
        sequence: AtomicU8,
    },
    /// The crate's connection (TCP).
    Stream(Arc<mavlink::AsyncConnection<MavMessage>>),
}

impl Transport {
    /// The next datagram (or, on a stream, the next frame); `None` on a passing error
    /// (refused or reset: nothing at the far end yet).
    pub async fn recv(&self, buf: &mut [u8]) -> Option<Datagram> {
        match self {
            Transport::Udp { sock, .. } => {
                let (n, from) = sock.recv_from(buf).await.ok()?;
                let (frames, junk) = frames_of(&buf[..n]);
                Some(Datagram { from, frames, junk })
            }
            Transport::Stream(conn) => {
                let raw = conn.recv_raw().await.ok()?;
                Some(Datagram {
                    from: STREAM_PEER,
                    frames: vec![raw],
                    junk: 0,
                })
            }
        }
    }

    /// Sends `msg` from the station, unsigned, to `to` (UDP: where the vehicle was heard,
    /// unless the link has a fixed destination); false when it did not go.
    pub async fn send(&self, header: MavHeader, msg: &MavMessage, to: Option<SocketAddr>) -> bool {
        match self {
            Transport::Udp { sequence, .. } => {
                let mut raw = MAVLinkV2MessageRaw::new();
                let header = MavHeader {
                    sequence: sequence.fetch_add(1, Ordering::Relaxed),
                    ..header
                };
                raw.serialize_message(header, msg);
                self.send_raw(&MAVLinkMessageRaw::V2(raw), to).await
            }
            Transport::Stream(conn) => conn.send(&header, msg).await.is_ok(),
        }
    }

    /// Sends a frame already made (signed) to `to`, as `send` does.
    pub async fn send_raw(&self, raw: &MAVLinkMessageRaw, to: Option<SocketAddr>) -> bool {
        match self {
            Transport::Udp { sock, fixed, .. } => match fixed.or(to) {
                Some(at) => sock.send_to(bytes_of(raw), at).await.is_ok(),
                None => false,
            },
            Transport::Stream(conn) => conn.send_raw(raw).await.is_ok(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink::common::HEARTBEAT_DATA;

    fn frame(seq: u8) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        let header = MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: seq,
        };
        raw.serialize_message(header, &MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        raw.raw_bytes().to_vec()
    }

    #[test]
    fn a_datagram_holds_frames_and_junk_between_them_is_counted() {
        let mut bytes = frame(1);
        bytes.extend_from_slice(&[0xfd, 9, 0, 0, 1, 2, 3]);
        bytes.extend(frame(2));
        let (frames, junk) = frames_of(&bytes);
        assert_eq!(frames.len(), 2);
        assert!(junk >= 1, "{junk}");
        assert_eq!(bytes_of(&frames[1]), &frame(2)[..]);
        let (frames, junk) = frames_of(&[0x11; 40]);
        assert!(frames.is_empty());
        assert_eq!(junk, 1, "no frame at all is one piece of junk");
        // The forged frame of the field report: a valid frame, read as one.
        let forged = [
            0xfd, 0x02, 0x00, 0x00, 0xc8, 0x01, 0x01, 0xf5, 0x00, 0x00, 0x00, 0x01, 0x68, 0xb4,
        ];
        let (frames, _) = frames_of(&forged);
        assert_eq!(frames.len(), 1);
    }
}
