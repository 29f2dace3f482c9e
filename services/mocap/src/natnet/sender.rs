//! NAT_CONNECT / NAT_DISCOVERY / NAT_SERVERINFO: the `sSender` block (an
//! application name in 256 bytes, its version, its NatNet version), which
//! a NatNet 3+ server follows with its clock and its data-stream settings.

use super::{DecodeError, Reader, Version};

/// The SDK's sSender: `char szName[256]; uint8 Version[4]; uint8 NatNetVersion[4]`.
pub const SENDER_LEN: usize = 256 + 4 + 4;
/// NatNet 3+ server info adds `u64 clock Hz, u16 data port, u8 multicast, u8[4] group`.
pub const SERVER_INFO_3_LEN: usize = SENDER_LEN + 8 + 2 + 1 + 4;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Sender {
    pub application: String,
    pub application_version: Version,
    pub natnet_version: Version,
}

/// Where and how the server streams frames (NatNet 3+ only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConnectionInfo {
    pub data_port: u16,
    pub multicast: bool,
    pub multicast_group: [u8; 4],
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServerInfo {
    pub sender: Sender,
    /// Ticks per second of the frame's camera timestamps (NatNet 3+).
    pub high_res_clock_frequency: Option<u64>,
    pub connection: Option<ConnectionInfo>,
}

impl Sender {
    fn read(r: &mut Reader<'_>) -> Result<Self, DecodeError> {
        let application = r.fixed_str(256, "sender name")?;
        let application_version =
            Version::from_bytes(r.bytes(4, "sender version")?.try_into().unwrap_or([0; 4]));
        let natnet_version = Version::from_bytes(
            r.bytes(4, "sender NatNet version")?
                .try_into()
                .unwrap_or([0; 4]),
        );
        Ok(Self {
            application,
            application_version,
            natnet_version,
        })
    }

    /// Connect and discovery payloads: an sSender, which NatNet 4 clients
    /// follow with connection options (ignored here).
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        Self::read(&mut Reader::new(payload))
    }
}

impl ServerInfo {
    pub fn decode(payload: &[u8]) -> Result<Self, DecodeError> {
        let mut r = Reader::new(payload);
        let sender = Sender::read(&mut r)?;
        // NatNet 2 servers stop after the sSender.
        if r.remaining() == 0 {
            return Ok(Self {
                sender,
                high_res_clock_frequency: None,
                connection: None,
            });
        }
        let clock = r.u64("server clock frequency")?;
        let data_port = r.u16("server data port")?;
        let multicast = r.u8("server multicast flag")? != 0;
        let group: [u8; 4] = r
            .bytes(4, "server multicast group")?
            .try_into()
            .unwrap_or([0; 4]);
        super::text::no_trailing(&r, "server info")?;
        Ok(Self {
            sender,
            high_res_clock_frequency: Some(clock),
            connection: Some(ConnectionInfo {
                data_port,
                multicast,
                multicast_group: group,
            }),
        })
    }
}
