//! Which blimp a per-blimp topic or an addressed cue belongs to.

use crate::{CapacityError, FixedText, InvalidMessage};

/// Bytes of a blimp id in a message: room for "blimp-12" and the like.
pub const BLIMP_ID_CAPACITY: usize = 16;

/// A blimp id as it travels inside a message; empty means "none" (an
/// unaddressed cue, a pose not taken from any blimp).
pub type BlimpName = FixedText<BLIMP_ID_CAPACITY>;

/// The blimp of a lab that flies only one, and of every process that is not
/// told otherwise (`--blimp`, then `HINT_BLIMP`).
pub const DEFAULT_BLIMP: &str = "one";

/// Environment variable naming the blimp a process serves when its command
/// line does not: a supervisor can start one program group per blimp.
pub const BLIMP_ENV: &str = "HINT_BLIMP";

/// Segments a blimp id may not take: the per-lab service names, so
/// `hint/<blimp>/<service>/<stream>` never reads as a lab-wide topic.
const RESERVED: [&str; 8] = [
    "mocap", "push", "cue", "voice", "filter", "radio", "sim", "gesture",
];

/// A validated blimp id: 1 to 16 bytes of ASCII lowercase letters, digits,
/// `-` and `_`, not a service name. It is a path segment of every per-blimp
/// topic (`hint/<blimp>/mocap/pose`) and a word people may say ("two, go left"
/// uses the roster's spoken names, which default to the id).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BlimpId(String);

impl BlimpId {
    pub fn new(id: &str) -> Result<Self, CapacityError> {
        if id.is_empty() {
            return Err(CapacityError::Empty { what: "blimp id" });
        }
        if id.len() > BLIMP_ID_CAPACITY {
            return Err(CapacityError::TextTooLong {
                what: "blimp id",
                len: id.len(),
                capacity: BLIMP_ID_CAPACITY,
            });
        }
        let ok_chars = id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_');
        if !ok_chars || RESERVED.contains(&id) {
            return Err(CapacityError::Invalid {
                what: "blimp id",
                why: "only ASCII lowercase letters, digits, '-' and '_', and not a service name \
                      (mocap, push, cue, voice, filter, radio, sim, gesture)",
            });
        }
        Ok(Self(id.to_string()))
    }

    /// [`DEFAULT_BLIMP`].
    pub fn default_blimp() -> Self {
        Self(DEFAULT_BLIMP.to_string())
    }

    /// `explicit` if given, else `$HINT_BLIMP` if set, else [`DEFAULT_BLIMP`].
    pub fn resolve(explicit: Option<&str>) -> Result<Self, CapacityError> {
        match explicit {
            Some(id) => Self::new(id),
            None => match std::env::var(BLIMP_ENV) {
                Ok(id) if !id.is_empty() => Self::new(&id),
                _ => Ok(Self::default_blimp()),
            },
        }
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// For a message field.
    pub fn to_name(&self) -> BlimpName {
        BlimpName::new("blimp id", &self.0).expect("a BlimpId fits its capacity")
    }

    /// From a message field: `None` when empty, an error when not a valid id.
    pub fn from_name(name: &BlimpName) -> Result<Option<Self>, InvalidMessage> {
        let s = name.as_str()?;
        if s.is_empty() {
            return Ok(None);
        }
        Self::new(s)
            .map(Some)
            .map_err(|_| InvalidMessage::Inconsistent {
                field: "blimp id",
                why: "not a valid blimp id",
            })
    }
}

impl std::fmt::Display for BlimpId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::str::FromStr for BlimpId {
    type Err = CapacityError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::new(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_path_segments_that_do_not_clash_with_services() {
        assert!(BlimpId::new("two").is_ok());
        assert!(BlimpId::new("blimp_3").is_ok());
        assert!(BlimpId::new("").is_err());
        assert!(BlimpId::new("Two").is_err());
        assert!(BlimpId::new("a/b").is_err());
        assert!(BlimpId::new("mocap").is_err());
        assert!(BlimpId::new("a-very-long-blimp-id").is_err());
    }

    #[test]
    fn an_empty_name_is_no_blimp_and_a_bad_one_is_invalid() {
        assert_eq!(BlimpId::from_name(&BlimpName::empty()), Ok(None));
        let two = BlimpId::new("two").unwrap();
        assert_eq!(BlimpId::from_name(&two.to_name()), Ok(Some(two)));
        let bad = BlimpName::new("t", "Bad/Id").unwrap();
        assert!(BlimpId::from_name(&bad).is_err());
    }
}
