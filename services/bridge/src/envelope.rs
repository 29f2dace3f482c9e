//! What travels over Zenoh: a message's bytes as they are, behind a small
//! header that says what they are, so a peer of another build refuses what
//! it cannot read instead of misreading it.
//!
//! Layout (little-endian), format version 1:
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `HNTB` |
//! | 4..6 | format version (`u16`) |
//! | 6..8 | type name length `n` (`u16`) |
//! | 8..12 | payload size (`u32`) |
//! | 12..20 | origin: the sending bridge's id (`u64`) |
//! | 20..20+n | the iceoryx2 type name (`hint.Pose.v1`), UTF-8 |
//! | 20+n.. | the payload: the `#[repr(C)]` message as in shared memory |
//!
//! The type name carries the layout version (hint-msgs bumps `.vN` on every
//! layout change), the size catches a disagreement the name missed.

use hint_msgs::Message;
use thiserror::Error;

/// Bump when the header above changes.
pub const FORMAT_VERSION: u16 = 1;
const MAGIC: [u8; 4] = *b"HNTB";
const FIXED_HEADER: usize = 20;

/// Why a received envelope was refused. Each names what differed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EnvelopeError {
    #[error("{len} bytes is too short for an envelope")]
    Truncated { len: usize },
    #[error("not a HINT bridge envelope (magic {found:02x?})")]
    BadMagic { found: [u8; 4] },
    #[error("envelope format version {found}, this build reads {FORMAT_VERSION}")]
    Version { found: u16 },
    #[error("type {found:?} on a topic of type {expected:?}")]
    TypeName {
        found: String,
        expected: &'static str,
    },
    #[error("payload of {found} bytes, {expected} expected for {type_name}")]
    Size {
        found: usize,
        expected: usize,
        type_name: &'static str,
    },
}

impl EnvelopeError {
    /// A short tag for counters and log fields.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Truncated { .. } | Self::BadMagic { .. } => "malformed",
            Self::Version { .. } => "format version",
            Self::TypeName { .. } => "type name",
            Self::Size { .. } => "size",
        }
    }
}

/// iceoryx2's type name of `T` (`#[type_name(...)]`), what a service's
/// type check compares.
pub fn type_name<T: Message>() -> &'static str {
    // SAFETY: only reads the name the derive wrote; hint-msgs guarantees the
    // layout it names.
    unsafe { <T as hint_msgs::ZeroCopySend>::type_name() }
}

/// The envelope for `msg`, sent by the bridge `origin`.
pub fn encode<T: Message>(msg: &T, origin: u64) -> Vec<u8> {
    let name = type_name::<T>().as_bytes();
    let size = core::mem::size_of::<T>();
    let mut out = Vec::with_capacity(FIXED_HEADER + name.len() + size);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(name.len() as u16).to_le_bytes());
    out.extend_from_slice(&(size as u32).to_le_bytes());
    out.extend_from_slice(&origin.to_le_bytes());
    out.extend_from_slice(name);
    // SAFETY: `T` is a `#[repr(C)]` ZeroCopySend message of plain numbers
    // with explicit reserved fields (hint-msgs asserts each size), so all
    // its bytes are initialised; we only read them.
    let bytes = unsafe { core::slice::from_raw_parts((msg as *const T).cast::<u8>(), size) };
    out.extend_from_slice(bytes);
    out
}

/// The sending bridge's id, without checking the rest.
pub fn origin(bytes: &[u8]) -> Option<u64> {
    let field = bytes.get(12..20)?;
    Some(u64::from_le_bytes(field.try_into().ok()?))
}

/// The message in `bytes` if it is a version-1 envelope of exactly `T`.
/// Not validated: the caller runs `Message::validate` before publishing.
pub fn decode<T: Message>(bytes: &[u8]) -> Result<T, EnvelopeError> {
    if bytes.len() < FIXED_HEADER {
        return Err(EnvelopeError::Truncated { len: bytes.len() });
    }
    let magic: [u8; 4] = bytes[0..4].try_into().expect("4 bytes");
    if magic != MAGIC {
        return Err(EnvelopeError::BadMagic { found: magic });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != FORMAT_VERSION {
        return Err(EnvelopeError::Version { found: version });
    }
    let name_len = u16::from_le_bytes([bytes[6], bytes[7]]) as usize;
    let size = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize;
    let expected_name = type_name::<T>();
    let name = bytes
        .get(FIXED_HEADER..FIXED_HEADER + name_len)
        .ok_or(EnvelopeError::Truncated { len: bytes.len() })?;
    if name != expected_name.as_bytes() {
        return Err(EnvelopeError::TypeName {
            found: String::from_utf8_lossy(name).into_owned(),
            expected: expected_name,
        });
    }
    let payload = &bytes[FIXED_HEADER + name_len..];
    let expected = core::mem::size_of::<T>();
    if size != expected || payload.len() != expected {
        return Err(EnvelopeError::Size {
            found: payload.len().min(size),
            expected,
            type_name: expected_name,
        });
    }
    // SAFETY: exactly size_of::<T>() bytes; every field of a hint-msgs type
    // is a plain integer or float (enumerations travel as u8 codes), so any
    // bit pattern is a value, and `validate` refuses the nonsensical ones.
    Ok(unsafe { core::ptr::read_unaligned(payload.as_ptr().cast::<T>()) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_bus::testing;
    use hint_msgs::{DirectionalHint, Pose};

    #[test]
    fn a_hint_survives_the_round_trip_bit_for_bit() {
        let hint = testing::directional_hint();
        let bytes = encode(&hint, 42);
        assert_eq!(origin(&bytes), Some(42));
        let back: DirectionalHint = decode(&bytes).unwrap();
        assert_eq!(back, hint);
    }

    #[test]
    fn a_pose_read_as_a_hint_is_refused_by_its_type_name() {
        let bytes = encode(&testing::pose(), 1);
        let err = decode::<DirectionalHint>(&bytes).unwrap_err();
        assert!(matches!(err, EnvelopeError::TypeName { .. }), "{err}");
        assert!(err.to_string().contains("hint.Pose.v1"), "{err}");
    }

    #[test]
    fn another_format_version_is_refused() {
        let mut bytes = encode(&testing::pose(), 1);
        bytes[4] = 2;
        assert_eq!(
            decode::<Pose>(&bytes).unwrap_err(),
            EnvelopeError::Version { found: 2 }
        );
    }

    #[test]
    fn a_payload_of_another_size_is_refused() {
        let mut bytes = encode(&testing::pose(), 1);
        bytes.pop();
        assert!(matches!(
            decode::<Pose>(&bytes),
            Err(EnvelopeError::Size { .. })
        ));
        let mut bytes = encode(&testing::pose(), 1);
        bytes[8] = bytes[8].wrapping_add(8);
        bytes.extend_from_slice(&[0; 8]);
        assert!(matches!(
            decode::<Pose>(&bytes),
            Err(EnvelopeError::Size { .. })
        ));
    }

    #[test]
    fn garbage_is_refused_not_read() {
        assert!(matches!(
            decode::<Pose>(b"short"),
            Err(EnvelopeError::Truncated { .. })
        ));
        assert!(matches!(
            decode::<Pose>(&[7u8; 200]),
            Err(EnvelopeError::BadMagic { .. })
        ));
        let mut bytes = encode(&testing::pose(), 1);
        bytes.truncate(FIXED_HEADER + 3);
        assert!(decode::<Pose>(&bytes).is_err());
    }
}
