//! The NatNet wire protocol (OptiTrack Motive's streaming), decode side,
//! plus the few client requests we send. One module per message type.
//!
//! Layouts follow the official NatNet SDK samples (`PacketClient.cpp`,
//! `NatNetClient.py`): every field is little-endian, strings are NUL
//! terminated, counts are `i32`. Which fields a message has depends on the
//! server's NatNet version (from its SERVERINFO), so frame and model
//! decoding take that version. Nothing here panics on any input: every read
//! is bounds-checked and every count is checked against the bytes left
//! before anything is allocated for it.

mod echo;
mod error;
pub mod frame;
pub mod model_def;
mod reader;
pub mod request;
pub mod sender;
mod text;

pub use echo::{EchoRequest, EchoResponse};
pub use error::DecodeError;
pub use frame::FrameOfData;
pub use model_def::{DataDescription, ModelDefinitions, RigidBodyDescription};
pub use sender::{Sender, ServerInfo};

use reader::Reader;

/// Message ids (the SDK's `NAT_*` constants).
pub mod id {
    pub const CONNECT: u16 = 0;
    pub const SERVERINFO: u16 = 1;
    pub const REQUEST: u16 = 2;
    pub const RESPONSE: u16 = 3;
    pub const REQUEST_MODELDEF: u16 = 4;
    pub const MODELDEF: u16 = 5;
    pub const REQUEST_FRAMEOFDATA: u16 = 6;
    pub const FRAMEOFDATA: u16 = 7;
    pub const MESSAGESTRING: u16 = 8;
    pub const DISCONNECT: u16 = 9;
    pub const KEEPALIVE: u16 = 10;
    pub const DISCONNECTBYTIMEOUT: u16 = 11;
    pub const ECHOREQUEST: u16 = 12;
    pub const ECHORESPONSE: u16 = 13;
    pub const DISCOVERY: u16 = 14;
    pub const UNRECOGNIZED_REQUEST: u16 = 100;
}

/// A NatNet bitstream version `major.minor.build.revision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Version {
    pub major: u8,
    pub minor: u8,
    pub build: u8,
    pub revision: u8,
}

impl Version {
    pub const fn new(major: u8, minor: u8) -> Self {
        Self {
            major,
            minor,
            build: 0,
            revision: 0,
        }
    }

    pub const fn from_bytes(b: [u8; 4]) -> Self {
        Self {
            major: b[0],
            minor: b[1],
            build: b[2],
            revision: b[3],
        }
    }

    pub const fn to_bytes(self) -> [u8; 4] {
        [self.major, self.minor, self.build, self.revision]
    }

    /// At least `major.minor` (the SDK's `(major == M && minor >= m) || major > M`).
    pub const fn at_least(self, major: u8, minor: u8) -> bool {
        self.major > major || (self.major == major && self.minor >= minor)
    }
}

impl std::fmt::Display for Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}.{}.{}.{}",
            self.major, self.minor, self.build, self.revision
        )
    }
}

impl std::str::FromStr for Version {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let mut parts = [0u8; 4];
        let mut n = 0;
        for (i, p) in s.split('.').enumerate() {
            if i >= 4 {
                return Err(format!("`{s}`: at most four parts"));
            }
            parts[i] = p
                .parse()
                .map_err(|_| format!("`{s}`: `{p}` is not 0-255"))?;
            n += 1;
        }
        if n < 2 {
            return Err(format!("`{s}`: expected major.minor"));
        }
        Ok(Self::from_bytes(parts))
    }
}

/// One decoded NatNet datagram.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    Connect(Sender),
    ServerInfo(ServerInfo),
    Request(String),
    /// A command's reply: 4 bytes (an `i32` result) or a NUL-terminated string.
    Response(text::Response),
    RequestModelDef,
    ModelDef(ModelDefinitions),
    RequestFrameOfData,
    FrameOfData(Box<FrameOfData>),
    MessageString(String),
    Disconnect,
    KeepAlive,
    DisconnectByTimeout,
    EchoRequest(EchoRequest),
    EchoResponse(EchoResponse),
    Discovery(Sender),
    UnrecognizedRequest,
}

pub use text::Response;

impl Message {
    /// A short name for logs and counters.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Connect(_) => "connect",
            Self::ServerInfo(_) => "server info",
            Self::Request(_) => "request",
            Self::Response(_) => "response",
            Self::RequestModelDef => "model definitions request",
            Self::ModelDef(_) => "model definitions",
            Self::RequestFrameOfData => "frame request",
            Self::FrameOfData(_) => "frame of data",
            Self::MessageString(_) => "message string",
            Self::Disconnect => "disconnect",
            Self::KeepAlive => "keep-alive",
            Self::DisconnectByTimeout => "disconnect by timeout",
            Self::EchoRequest(_) => "echo request",
            Self::EchoResponse(_) => "echo response",
            Self::Discovery(_) => "discovery",
            Self::UnrecognizedRequest => "unrecognized request",
        }
    }
}

/// The 4-byte header: message id and declared payload size.
pub fn split_header(datagram: &[u8]) -> Result<(u16, &[u8]), DecodeError> {
    if datagram.len() < 4 {
        return Err(DecodeError::NoHeader {
            len: datagram.len(),
        });
    }
    let id = u16::from_le_bytes([datagram[0], datagram[1]]);
    let declared = usize::from(u16::from_le_bytes([datagram[2], datagram[3]]));
    let payload = &datagram[4..];
    // A frame past 64 KiB cannot state its size in the u16; Motive then
    // sends the low bits. Only a declared size past what arrived is an error.
    if declared > payload.len() {
        return Err(DecodeError::DeclaredTooLong {
            declared,
            available: payload.len(),
        });
    }
    Ok((id, payload))
}

/// Decodes one datagram sent by a server (or client) speaking `version`.
pub fn decode(datagram: &[u8], version: Version) -> Result<Message, DecodeError> {
    let (message_id, payload) = split_header(datagram)?;
    let empty = |m: Message, name: &'static str| {
        if payload.is_empty() {
            Ok(m)
        } else {
            Err(DecodeError::TrailingBytes {
                message: name,
                count: payload.len(),
            })
        }
    };
    Ok(match message_id {
        id::CONNECT => Message::Connect(Sender::decode(payload)?),
        id::SERVERINFO => Message::ServerInfo(ServerInfo::decode(payload)?),
        id::REQUEST => Message::Request(text::decode_string(payload, "request")?),
        id::RESPONSE => Message::Response(text::Response::decode(payload)?),
        // Some clients send a lone NUL with their empty requests.
        id::REQUEST_MODELDEF if payload.len() <= 1 => Message::RequestModelDef,
        id::REQUEST_FRAMEOFDATA if payload.len() <= 1 => Message::RequestFrameOfData,
        id::MODELDEF => Message::ModelDef(ModelDefinitions::decode(payload, version)?),
        id::FRAMEOFDATA => Message::FrameOfData(Box::new(FrameOfData::decode(payload, version)?)),
        id::MESSAGESTRING => Message::MessageString(text::decode_string(payload, "message")?),
        id::DISCONNECT => empty(Message::Disconnect, "disconnect")?,
        id::KEEPALIVE if payload.len() <= 1 => Message::KeepAlive,
        id::DISCONNECTBYTIMEOUT => empty(Message::DisconnectByTimeout, "disconnect by timeout")?,
        id::ECHOREQUEST => Message::EchoRequest(EchoRequest::decode(payload)?),
        id::ECHORESPONSE => Message::EchoResponse(EchoResponse::decode(payload)?),
        id::DISCOVERY => Message::Discovery(Sender::decode(payload)?),
        id::UNRECOGNIZED_REQUEST => Message::UnrecognizedRequest,
        id::REQUEST_MODELDEF | id::REQUEST_FRAMEOFDATA | id::KEEPALIVE => {
            return Err(DecodeError::TrailingBytes {
                message: "empty request",
                count: payload.len(),
            })
        }
        other => return Err(DecodeError::UnknownMessage { id: other }),
    })
}
