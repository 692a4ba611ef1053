//! A MAVLink 2 signing secret (mavlink.io/en/guide/message_signing.html), as a
//! profile holds it: 32 bytes, written as 64 hex digits, never shown.

use std::fmt;

/// A 32-byte signing secret. Its `Debug` and `Display` never show it.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey([u8; 32]);

impl fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("SigningKey(hidden)")
    }
}

/// Why a text is not a signing key: what a key is written as, never the text itself.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SigningKeyError {
    /// A character that is not a hexadecimal digit.
    #[error("64 hexadecimal digits (0-9, a-f)")]
    NotHex,
    /// Hexadecimal digits, but not 64 of them.
    #[error("64 hexadecimal digits (32 bytes), not {0} characters")]
    Length(usize),
}

impl SigningKey {
    /// From its 32 bytes.
    pub fn from_bytes(bytes: [u8; 32]) -> SigningKey {
        SigningKey(bytes)
    }

    /// Its 32 bytes, for the signature code.
    pub fn bytes(&self) -> &[u8; 32] {
        &self.0
    }

    /// From 64 hexadecimal digits; the error says what is wrong, never the key.
    pub fn from_hex(text: &str) -> Result<SigningKey, SigningKeyError> {
        let t = text.trim();
        if !t.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(SigningKeyError::NotHex);
        }
        if t.len() != 64 {
            return Err(SigningKeyError::Length(t.chars().count()));
        }
        let mut key = [0u8; 32];
        for (i, byte) in key.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&t[2 * i..2 * i + 2], 16)
                .map_err(|_| SigningKeyError::NotHex)?;
        }
        Ok(SigningKey(key))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_from_hex_and_never_print() {
        let k = SigningKey::from_hex(&"0a".repeat(32)).unwrap();
        assert_eq!(k, SigningKey::from_bytes([10; 32]));
        assert_eq!(format!("{k:?}"), "SigningKey(hidden)");
        let short = SigningKey::from_hex("abcd").unwrap_err().to_string();
        assert!(short.contains("64 hexadecimal digits"), "{short}");
        let bad = SigningKey::from_hex(&"zz".repeat(32))
            .unwrap_err()
            .to_string();
        assert!(
            !bad.contains("zz"),
            "the error never repeats the key: {bad}"
        );
        // 64 bytes that are not 64 ASCII digits: an error, not a panic.
        assert!(SigningKey::from_hex(&"é".repeat(32)).is_err());
    }
}
