//! NAT_REQUEST / NAT_RESPONSE / NAT_MESSAGESTRING: commands and text.

use super::{DecodeError, Reader};

/// A command's reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Response {
    /// A 4-byte payload: the command's integer result (0 = ok).
    Code(i32),
    Text(String),
}

impl Response {
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        if payload.len() == 4 {
            let mut r = Reader::new(payload);
            return Ok(Self::Code(r.i32("response code")?));
        }
        Ok(Self::Text(decode_string(payload, "response")?))
    }
}

/// Text up to the first NUL (or the end of the payload if none).
pub fn decode_string(payload: &[u8], _what: &'static str) -> Result<String, DecodeError> {
    let end = payload
        .iter()
        .position(|&b| b == 0)
        .unwrap_or(payload.len());
    Ok(String::from_utf8_lossy(&payload[..end]).into_owned())
}

pub fn no_trailing(r: &Reader<'_>, message: &'static str) -> Result<(), DecodeError> {
    match r.remaining() {
        0 => Ok(()),
        count => Err(DecodeError::TrailingBytes { message, count }),
    }
}
