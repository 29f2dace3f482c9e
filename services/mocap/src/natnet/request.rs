//! What the client sends: connect, discovery, model-definition requests and
//! keep-alives (the SDK's `NatNetClient.py` `send_request` layouts).

use super::{id, Version};

/// Our application name in connect and discovery packets.
pub const CLIENT_NAME: &str = "hint-mocap";

fn packet(message_id: u16, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 + payload.len());
    out.extend_from_slice(&message_id.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// An sSender naming this client and the NatNet version it speaks.
fn sender(natnet: Version) -> Vec<u8> {
    let mut payload = vec![0u8; super::sender::SENDER_LEN];
    payload[..CLIENT_NAME.len()].copy_from_slice(CLIENT_NAME.as_bytes());
    payload[256..260].copy_from_slice(&[0, 1, 0, 0]);
    payload[260..264].copy_from_slice(&natnet.to_bytes());
    payload
}

/// NAT_CONNECT: the server answers with NAT_SERVERINFO, and in unicast mode
/// starts streaming frames to the socket this came from.
pub fn connect(natnet: Version) -> Vec<u8> {
    packet(id::CONNECT, &sender(natnet))
}

/// NAT_DISCOVERY, broadcast to the command port: every server answers with
/// NAT_SERVERINFO.
pub fn discovery(natnet: Version) -> Vec<u8> {
    packet(id::DISCOVERY, &sender(natnet))
}

pub fn request_model_definitions() -> Vec<u8> {
    packet(id::REQUEST_MODELDEF, &[])
}

/// Unicast clients must send these, or Motive stops streaming to them.
pub fn keep_alive() -> Vec<u8> {
    packet(id::KEEPALIVE, &[])
}

pub fn disconnect() -> Vec<u8> {
    packet(id::DISCONNECT, &[])
}
