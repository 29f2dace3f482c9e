//! NAT_ECHOREQUEST / NAT_ECHORESPONSE: the clock-sync ping.

use super::{DecodeError, Reader};

/// A client's ping: its own timestamp, echoed back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EchoRequest {
    pub client_timestamp: u64,
}

/// The server's answer: the client's stamp, and the server's high-resolution
/// clock (ticks of `ServerInfo::high_res_clock_frequency`) when it arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EchoResponse {
    pub client_timestamp: u64,
    pub server_received: u64,
}

impl EchoRequest {
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        let client_timestamp = r.u64("echo request timestamp")?;
        super::text::no_trailing(&r, "echo request")?;
        Ok(Self { client_timestamp })
    }
}

impl EchoResponse {
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        let client_timestamp = r.u64("echo response request timestamp")?;
        let server_received = r.u64("echo response received timestamp")?;
        super::text::no_trailing(&r, "echo response")?;
        Ok(Self {
            client_timestamp,
            server_received,
        })
    }
}
