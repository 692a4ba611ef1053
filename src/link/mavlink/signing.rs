//! MAVLink 2 signing on the station's side: when to give the vehicle the key, what to
//! sign, and which received messages to take.

use crate::link::LinkNote;
use crate::proto::mavlink::common::MavMessage;
use crate::proto::mavlink_signing::{setup_message, Signer, SigningKey, Verdict};
use std::time::{Duration, Instant};

/// The station's system and component ids.
const STATION: (u8, u8) = (255, 190);

/// MAVLink 2 signing on the station's side. With a key: if the vehicle's first
/// heartbeat is unsigned, SETUP_SIGNING gives it the key; from then on everything the
/// station sends is signed, and once the vehicle's messages come signed (or
/// `SIGNING_GRACE` after the setup) an unsigned or badly signed message is dropped and
/// counted. A badly signed one is dropped at any time.
pub struct SigningState {
    signer: Option<Signer>,
    key: Option<SigningKey>,
    /// Whether outgoing messages are signed.
    signing_out: bool,
    /// When SETUP_SIGNING went to the vehicle.
    setup_at: Option<Instant>,
    /// Whether unsigned messages are refused.
    strict: bool,
    /// Messages dropped for their signature.
    rejected: u64,
    warned_at: Option<(Instant, u64)>,
}

/// How long after SETUP_SIGNING unsigned messages are still taken.
const SIGNING_GRACE: Duration = Duration::from_secs(3);
/// How often the event log hears of dropped messages again.
const SIGNING_WARN_EVERY: Duration = Duration::from_secs(5);

impl SigningState {
    /// Signing with `key`, or none.
    pub fn new(key: Option<SigningKey>) -> SigningState {
        SigningState {
            signer: key.as_ref().map(|k| Signer::new(k, 0)),
            key,
            signing_out: false,
            setup_at: None,
            strict: false,
            rejected: 0,
            warned_at: None,
        }
    }

    /// The verdict on `raw`'s signature. The check is made once a frame: the key's
    /// replay guard remembers each stream's newest timestamp, so a second look at the
    /// same frame would find it replayed.
    pub fn verdict(&self, raw: &mavlink::MAVLinkMessageRaw) -> Verdict {
        match &self.signer {
            None => Verdict::Good,
            Some(signer) => signer.check(raw),
        }
    }

    /// Whether a frame with `verdict` would be taken now, without counting it.
    pub fn would_admit(&self, verdict: Verdict) -> bool {
        match verdict {
            Verdict::Good => true,
            Verdict::Unsigned => self.signer.is_none() || !self.strict,
            Verdict::Bad => false,
        }
    }

    /// Whether to take a frame with `verdict`; a dropped one is counted.
    pub fn admit(&mut self, verdict: Verdict) -> bool {
        if self.signer.is_none() {
            return true;
        }
        if verdict == Verdict::Good {
            self.strict = true;
            self.signing_out = true;
        }
        let ok = self.would_admit(verdict);
        if !ok {
            self.rejected += 1;
        }
        ok
    }

    /// Whether a key is set.
    pub fn is_on(&self) -> bool {
        self.signer.is_some()
    }

    /// `msg` signed, once outgoing messages are signed; `None` to send it plain.
    pub fn outgoing(&self, msg: &MavMessage) -> Option<mavlink::MAVLinkMessageRaw> {
        match (&self.signer, self.signing_out) {
            (Some(signer), true) => Some(signer.sign(STATION, msg)),
            _ => None,
        }
    }

    /// The SETUP_SIGNING to send now, if the vehicle `target` has been heard unsigned
    /// and has not had the key yet; also ends the grace after one was sent.
    pub fn setup_due(&mut self, target: Option<(u8, u8)>) -> Option<MavMessage> {
        if let Some(at) = self.setup_at {
            if !self.strict && at.elapsed() >= SIGNING_GRACE {
                self.strict = true;
            }
        }
        match (&self.key, target) {
            (Some(key), Some(t)) if self.setup_at.is_none() && !self.signing_out => {
                self.setup_at = Some(Instant::now());
                Some(setup_message(key, t))
            }
            _ => None,
        }
    }

    /// From now on every outgoing message is signed.
    pub fn start_signing(&mut self) {
        self.signing_out = true;
    }

    /// The note for the event log when more were dropped since the last one.
    pub fn warning(&mut self) -> Option<LinkNote> {
        let due = self
            .warned_at
            .is_none_or(|(t, n)| self.rejected > n && t.elapsed() >= SIGNING_WARN_EVERY);
        if self.rejected == 0 || !due {
            return None;
        }
        self.warned_at = Some((Instant::now(), self.rejected));
        Some(LinkNote::Error(format!(
            "{} unsigned or badly signed MAVLink messages dropped: another sender on the link, or a vehicle without this key",
            self.rejected
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::mavlink::common::HEARTBEAT_DATA;

    #[test]
    fn unsigned_is_taken_only_until_the_vehicle_signs_and_bad_never() {
        let key = SigningKey::from_hex(&"11".repeat(32)).unwrap();
        let vehicle = Signer::new(&key, 0);
        let stranger = Signer::new(&SigningKey::from_hex(&"22".repeat(32)).unwrap(), 0);
        let mut st = SigningState::new(Some(key));
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let mut plain = mavlink::MAVLinkV2MessageRaw::new();
        plain.serialize_message(
            mavlink::MavHeader {
                system_id: 1,
                component_id: 1,
                sequence: 0,
            },
            &hb,
        );
        let plain = mavlink::MAVLinkMessageRaw::V2(plain);
        let v = st.verdict(&plain);
        assert!(st.admit(v), "before the vehicle signs, unsigned is taken");
        assert!(st.outgoing(&hb).is_none(), "and nothing is signed yet");
        assert!(
            st.setup_due(Some((1, 1))).is_some(),
            "the key goes to the vehicle"
        );
        assert!(st.setup_due(Some((1, 1))).is_none(), "once");
        st.start_signing();
        assert!(st.outgoing(&hb).is_some());
        let v = st.verdict(&stranger.sign((1, 1), &hb));
        assert!(!st.admit(v), "another key: dropped");
        let signed = vehicle.sign((1, 1), &hb);
        let v = st.verdict(&signed);
        assert!(st.admit(v));
        assert_eq!(
            st.verdict(&signed),
            Verdict::Bad,
            "the same frame again is a replay"
        );
        let v = st.verdict(&plain);
        assert!(!st.admit(v), "once it signs, unsigned is dropped");
        assert_eq!(st.rejected, 2);
        let w = st.warning().unwrap();
        assert!(matches!(w, LinkNote::Error(e) if e.starts_with("2 unsigned or badly signed")));
        assert!(
            st.warning().is_none(),
            "not again until more are dropped and 5 s pass"
        );
    }
}
