//! Why a datagram could not be decoded.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    #[error("packet too short for its 4-byte header ({len} bytes)")]
    NoHeader { len: usize },
    #[error("header declares {declared} payload bytes but only {available} arrived")]
    DeclaredTooLong { declared: usize, available: usize },
    #[error("unknown message id {id}")]
    UnknownMessage { id: u16 },
    #[error("truncated in `{field}` at byte {offset}: needed {needed}, {available} left")]
    Truncated {
        field: &'static str,
        offset: usize,
        needed: usize,
        available: usize,
    },
    #[error("negative count {count} in `{field}` at byte {offset}")]
    NegativeCount {
        field: &'static str,
        count: i32,
        offset: usize,
    },
    #[error(
        "count {count} in `{field}` at byte {offset} cannot fit in the {remaining} bytes left"
    )]
    CountTooLarge {
        field: &'static str,
        count: i32,
        offset: usize,
        remaining: usize,
    },
    #[error("string `{field}` at byte {offset} has no NUL within 256 bytes")]
    UnterminatedString { field: &'static str, offset: usize },
    #[error(
        "NatNet 4.1 section `{section}` declares {declared} bytes but its entries took {consumed}"
    )]
    SectionSize {
        section: &'static str,
        declared: i32,
        consumed: usize,
    },
    #[error("unknown data description type {kind} (NatNet {version} has no size to skip it by)")]
    UnknownDescription { kind: i32, version: String },
    #[error("{count} bytes left over after the end of a {message}")]
    TrailingBytes { message: &'static str, count: usize },
    #[error("frame terminator is {value:#x}, not 0")]
    BadTerminator { value: i32 },
}
