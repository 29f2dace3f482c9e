//! Why a message was refused: at construction (too big) or on receipt (invalid).

use thiserror::Error;

/// A message would not fit its fixed capacity. We refuse (or the caller
/// splits) rather than cut data off silently.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CapacityError {
    #[error("{what}: {len} items do not fit the capacity of {capacity}")]
    TooMany {
        what: &'static str,
        len: usize,
        capacity: usize,
    },
    #[error("{what}: {len} bytes of text do not fit the capacity of {capacity} bytes")]
    TextTooLong {
        what: &'static str,
        len: usize,
        capacity: usize,
    },
    #[error("{what} is empty")]
    Empty { what: &'static str },
    #[error("{what}: {why}")]
    Invalid {
        what: &'static str,
        why: &'static str,
    },
}

/// A received message that a service must drop (and log) rather than act on.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InvalidMessage {
    #[error("{field} is not finite")]
    NonFinite { field: &'static str },
    #[error("{field} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        field: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("{field} has the unknown code {code}")]
    UnknownCode { field: &'static str, code: u8 },
    #[error("{field} = {count} exceeds the capacity {capacity}")]
    CountOverCapacity {
        field: &'static str,
        count: usize,
        capacity: usize,
    },
    #[error("{field}: {why}")]
    Inconsistent {
        field: &'static str,
        why: &'static str,
    },
    #[error("{field} holds bytes that are not UTF-8")]
    NotUtf8 { field: &'static str },
    #[error("header stamp is zero: the message was never stamped")]
    Unstamped,
}

pub(crate) fn finite(field: &'static str, values: &[f64]) -> Result<(), InvalidMessage> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(InvalidMessage::NonFinite { field })
    }
}

pub(crate) fn in_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), InvalidMessage> {
    if !value.is_finite() {
        return Err(InvalidMessage::NonFinite { field });
    }
    if value < min || value > max {
        return Err(InvalidMessage::OutOfRange {
            field,
            value,
            min,
            max,
        });
    }
    Ok(())
}

pub(crate) fn flag(field: &'static str, code: u8) -> Result<bool, InvalidMessage> {
    match code {
        0 => Ok(false),
        1 => Ok(true),
        code => Err(InvalidMessage::UnknownCode { field, code }),
    }
}
