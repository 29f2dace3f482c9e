//! Fixed-capacity UTF-8 text for messages (decoder names, transcripts, reasons).

use crate::{CapacityError, InvalidMessage};
use core::fmt;
use iceoryx2::prelude::ZeroCopySend;

/// Bytes of a [`Label`]: room for "pocketsphinx-en-us-2" and the like.
pub const LABEL_CAPACITY: usize = 32;

/// A short identifier: a decoder id, a requester's name.
pub type Label = FixedText<LABEL_CAPACITY>;

/// UTF-8 text of at most `N` bytes, stored inline.
///
/// Construction refuses text that does not fit instead of cutting it (a cut
/// can split a character, and a cut transcript reads as another command).
#[derive(Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("hint.FixedText.v1")]
pub struct FixedText<const N: usize> {
    /// Bytes in use; u64 so the struct has no implicit padding before `bytes`.
    len: u64,
    bytes: [u8; N],
}

impl<const N: usize> FixedText<N> {
    pub const CAPACITY: usize = N;

    pub const fn empty() -> Self {
        Self {
            len: 0,
            bytes: [0; N],
        }
    }

    /// `what` names the field in the error ("transcript text").
    pub fn new(what: &'static str, text: &str) -> Result<Self, CapacityError> {
        if text.len() > N {
            return Err(CapacityError::TextTooLong {
                what,
                len: text.len(),
                capacity: N,
            });
        }
        let mut out = Self::empty();
        out.bytes[..text.len()].copy_from_slice(text.as_bytes());
        out.len = text.len() as u64;
        Ok(out)
    }

    /// The text, or an error if the length or bytes were corrupted in transit.
    pub fn as_str(&self) -> Result<&str, InvalidMessage> {
        let len = self.len as usize;
        if len > N {
            return Err(InvalidMessage::CountOverCapacity {
                field: "text length",
                count: len,
                capacity: N,
            });
        }
        core::str::from_utf8(&self.bytes[..len])
            .map_err(|_| InvalidMessage::NotUtf8 { field: "text" })
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub(crate) fn validate(&self) -> Result<(), InvalidMessage> {
        self.as_str().map(|_| ())
    }
}

impl<const N: usize> Default for FixedText<N> {
    fn default() -> Self {
        Self::empty()
    }
}

impl<const N: usize> fmt::Debug for FixedText<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.as_str() {
            Ok(s) => write!(f, "{s:?}"),
            Err(e) => write!(f, "<{e}>"),
        }
    }
}

/// As a JSON string; text corrupted in transit is written lossily (it is
/// for people and files, never read back as the original bytes).
#[cfg(feature = "serde")]
impl<const N: usize> serde::Serialize for FixedText<N> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self.as_str() {
            Ok(s) => serializer.serialize_str(s),
            Err(_) => {
                let len = (self.len as usize).min(N);
                serializer.serialize_str(&String::from_utf8_lossy(&self.bytes[..len]))
            }
        }
    }
}

/// From a string that fits; a longer one is refused, as by [`FixedText::new`].
#[cfg(feature = "serde")]
impl<'de, const N: usize> serde::Deserialize<'de> for FixedText<N> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = <std::borrow::Cow<'de, str>>::deserialize(deserializer)?;
        Self::new("text", &text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_that_fits_round_trips() {
        let t = FixedText::<8>::new("t", "왼쪽").unwrap();
        assert_eq!(t.as_str().unwrap(), "왼쪽");
    }

    #[test]
    fn text_one_byte_too_long_is_refused_not_cut() {
        assert_eq!(
            FixedText::<4>::new("t", "abcde"),
            Err(CapacityError::TextTooLong {
                what: "t",
                len: 5,
                capacity: 4
            })
        );
        // "왼" is 3 bytes: a cut at 4 would split the second character.
        assert!(FixedText::<4>::new("t", "왼쪽").is_err());
    }

    #[test]
    fn a_corrupted_length_is_reported_not_read_past() {
        let mut t = FixedText::<4>::new("t", "ab").unwrap();
        t.len = 9;
        assert!(matches!(
            t.as_str(),
            Err(InvalidMessage::CountOverCapacity { .. })
        ));
    }
}
