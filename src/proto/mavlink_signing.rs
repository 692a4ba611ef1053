//! MAVLink 2 message signing (mavlink.io/en/guide/message_signing.html), on the
//! `mavlink` crate's signature code: outgoing messages are signed here, and incoming
//! ones checked here rather than inside the crate's reader, so that what is dropped can
//! be counted.

use super::mavlink::common::{MavMessage, SETUP_SIGNING_DATA};
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader, MavlinkVersion, Message};
use mavlink::{SigningConfig, SigningData};
use std::fmt;

pub use crate::drone::SigningKey;

/// The SETUP_SIGNING that gives `key` to system `target`, starting the timestamps at
/// now.
pub fn setup_message(key: &SigningKey, target: (u8, u8)) -> MavMessage {
    MavMessage::SETUP_SIGNING(SETUP_SIGNING_DATA {
        initial_timestamp: timestamp_now(),
        target_system: target.0,
        target_component: target.1,
        secret_key: *key.bytes(),
    })
}

/// The key a SETUP_SIGNING carries; `None` for all zeros, which turns signing off.
pub fn key_from_setup(m: &SETUP_SIGNING_DATA) -> Option<SigningKey> {
    (m.secret_key != [0; 32]).then_some(SigningKey::from_bytes(m.secret_key))
}

/// MAVLink's signature time: tens of microseconds since 2015-01-01.
fn timestamp_now() -> u64 {
    let us = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros());
    (us.saturating_sub(1_420_070_400_000_000) / 10) as u64
}

/// What a received message's signature says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Signed with our key, and newer than the last from its stream.
    Good,
    /// Not signed (or MAVLink 1, which cannot be).
    Unsigned,
    /// Signed, but not with our key, or replayed.
    Bad,
}

/// Signs what one side sends and checks what it receives, with one key.
pub struct Signer {
    data: SigningData,
    sequence: std::sync::atomic::AtomicU8,
    /// Held from signing to sending in `sign_then`.
    order: std::sync::Mutex<()>,
}

impl fmt::Debug for Signer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Signer(key hidden)")
    }
}

impl Signer {
    /// Signing with `key` on link `link_id`.
    pub fn new(key: &SigningKey, link_id: u8) -> Signer {
        Signer {
            data: SigningData::from_config(SigningConfig::new(*key.bytes(), link_id, true, false)),
            sequence: Default::default(),
            order: Default::default(),
        }
    }

    /// Signs `msg` and hands it to `send` before any other message is signed here.
    /// Signed messages must leave in the order of their timestamps: a receiver takes
    /// one older than the last it took for a replay and drops it (pymavlink dropped a
    /// COMMAND_ACK signed on one thread and overtaken by a heartbeat from another).
    pub fn sign_then<T>(
        &self,
        from: (u8, u8),
        msg: &MavMessage,
        send: impl FnOnce(&MAVLinkMessageRaw) -> T,
    ) -> T {
        let _turn = self.order.lock().unwrap_or_else(|e| e.into_inner());
        send(&self.sign(from, msg))
    }

    /// `msg` from `from` (system, component) as a signed MAVLink 2 frame.
    pub fn sign(&self, from: (u8, u8), msg: &MavMessage) -> MAVLinkMessageRaw {
        let header = MavHeader {
            system_id: from.0 as u32,
            component_id: from.1,
            sequence: self
                .sequence
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        };
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(header, msg);
        self.data.sign_message(&mut raw);
        MAVLinkMessageRaw::V2(raw)
    }

    /// Whether `raw` is signed with our key.
    pub fn check(&self, raw: &MAVLinkMessageRaw) -> Verdict {
        match raw {
            MAVLinkMessageRaw::V1(_) => Verdict::Unsigned,
            MAVLinkMessageRaw::V2(m) if m.incompatibility_flags() & SIGNED == 0 => {
                Verdict::Unsigned
            }
            MAVLinkMessageRaw::V2(m) => {
                if self.data.verify_signature(m) {
                    Verdict::Good
                } else {
                    Verdict::Bad
                }
            }
        }
    }
}

/// MAVLink 2's "signed" incompatibility flag.
const SIGNED: u8 = 0x01;

/// The message in a raw frame, with its sender (system, component); `None` when it does
/// not parse as the common dialect.
pub fn parse(raw: &MAVLinkMessageRaw) -> Option<((u8, u8), MavMessage)> {
    let (version, id, payload, sys, comp) = match raw {
        MAVLinkMessageRaw::V1(m) => (
            MavlinkVersion::V1,
            m.message_id() as u32,
            m.payload(),
            m.system_id(),
            m.component_id(),
        ),
        MAVLinkMessageRaw::V2(m) => (
            MavlinkVersion::V2,
            m.message_id(),
            m.payload(),
            m.system_id() as u8,
            m.component_id(),
        ),
    };
    MavMessage::parse(version, id, payload)
        .ok()
        .map(|m| ((sys, comp), m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink::common::{MavMessage, HEARTBEAT_DATA};

    fn key(b: u8) -> SigningKey {
        SigningKey::from_bytes([b; 32])
    }

    #[test]
    fn messages_signed_and_sent_from_many_threads_leave_in_timestamp_order() {
        let signer = Signer::new(&key(7), 1);
        let sent = std::sync::Mutex::new(Vec::new());
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        std::thread::scope(|scope| {
            for _ in 0..4 {
                scope.spawn(|| {
                    for _ in 0..500 {
                        signer.sign_then((1, 1), &hb, |raw| {
                            let MAVLinkMessageRaw::V2(m) = raw else {
                                panic!("signed frames are MAVLink 2")
                            };
                            sent.lock().unwrap().push(m.signature_timestamp());
                        });
                    }
                });
            }
        });
        let sent = sent.into_inner().unwrap();
        assert_eq!(sent.len(), 2000);
        assert!(sent.windows(2).all(|w| w[0] < w[1]), "out of order");
    }

    #[test]
    fn a_signed_message_checks_with_the_key_and_not_without_it_nor_twice() {
        let ours = Signer::new(&key(7), 1);
        let theirs = Signer::new(&key(7), 2);
        let stranger = Signer::new(&key(9), 1);
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let raw = ours.sign((255, 190), &hb);
        assert_eq!(theirs.check(&raw), Verdict::Good);
        assert_eq!(theirs.check(&raw), Verdict::Bad, "a replay is refused");
        assert_eq!(stranger.check(&ours.sign((255, 190), &hb)), Verdict::Bad);
        let (from, back) = parse(&raw).unwrap();
        assert_eq!(from, (255, 190));
        assert!(matches!(back, MavMessage::HEARTBEAT(_)));
        let mut plain = MAVLinkV2MessageRaw::new();
        plain.serialize_message(
            MavHeader {
                system_id: 1,
                component_id: 1,
                sequence: 0,
            },
            &hb,
        );
        assert_eq!(
            theirs.check(&MAVLinkMessageRaw::V2(plain)),
            Verdict::Unsigned
        );
    }

    #[test]
    fn setup_signing_carries_the_key_and_zeros_turn_it_off() {
        match setup_message(&key(10), (1, 1)) {
            MavMessage::SETUP_SIGNING(s) => {
                assert_eq!(key_from_setup(&s), Some(key(10)));
                assert!(s.initial_timestamp > 0);
                assert_eq!((s.target_system, s.target_component), (1, 1));
            }
            _ => unreachable!(),
        }
        let off = SETUP_SIGNING_DATA::default();
        assert_eq!(key_from_setup(&off), None, "all zeros turns it off");
    }
}
