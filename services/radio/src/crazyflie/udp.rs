//! The `udp://host:port` link, framed as cflib's UDP driver frames it: one
//! CRTP packet per datagram (header byte, then data, no checksum), no
//! handshake of its own. A software-in-the-loop Crazyflie listens there.
//! UDP cannot tell a lost link; the session's liveness ping does.

use async_trait::async_trait;
use crazyflie_link::{ConnectionStatus, ConnectionTrait, Packet, RadioLinkStatistics};
use std::io::ErrorKind;
use std::net::SocketAddr;
use tokio::net::UdpSocket;
use tokio::sync::watch;

pub struct UdpConnection {
    socket: UdpSocket,
    closed: watch::Sender<bool>,
}

impl UdpConnection {
    pub async fn open(host_port: &str) -> std::io::Result<Self> {
        let peer: SocketAddr = tokio::net::lookup_host(host_port)
            .await?
            .next()
            .ok_or_else(|| std::io::Error::new(ErrorKind::NotFound, "no address"))?;
        let local: SocketAddr = if peer.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(local).await?;
        socket.connect(peer).await?;
        Ok(Self {
            socket,
            closed: watch::Sender::new(false),
        })
    }

    fn is_closed(&self) -> bool {
        *self.closed.borrow()
    }
}

fn closed_error() -> crazyflie_link::Error {
    crazyflie_link::Error::ChannelRecvError(flume::RecvError::Disconnected)
}

#[async_trait]
impl ConnectionTrait for UdpConnection {
    async fn wait_close(&self) -> String {
        self.wait_disconnect().await;
        "closed".into()
    }

    async fn close(&self) {
        self.closed.send_replace(true);
    }

    async fn status(&self) -> ConnectionStatus {
        if self.is_closed() {
            ConnectionStatus::Disconnected("closed".into())
        } else {
            ConnectionStatus::Connected
        }
    }

    async fn wait_disconnect(&self) {
        let _ = self.closed.subscribe().wait_for(|c| *c).await;
    }

    async fn send_packet(&self, packet: Packet) -> Result<(), crazyflie_link::Error> {
        if self.is_closed() {
            return Err(closed_error());
        }
        match self.socket.send(&Vec::<u8>::from(packet)).await {
            Ok(_) => Ok(()),
            // Nobody listening (yet): like a radio packet without an ack.
            Err(e) if e.kind() == ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(io_failed("send", &e)),
        }
    }

    async fn recv_packet(&self) -> Result<Packet, crazyflie_link::Error> {
        let mut buf = [0u8; 64];
        loop {
            tokio::select! {
                received = self.socket.recv(&mut buf) => match received {
                    Ok(0) => continue, // an empty datagram is no packet
                    Ok(n) => return Ok(Packet::from(buf[..n].to_vec())),
                    // ICMP "port unreachable" from an earlier send: the peer
                    // is not up yet; keep listening.
                    Err(e) if e.kind() == ErrorKind::ConnectionRefused => continue,
                    Err(e) => return Err(io_failed("receive", &e)),
                },
                _ = self.wait_disconnect() => return Err(closed_error()),
            }
        }
    }

    async fn link_statistics(&self) -> Option<RadioLinkStatistics> {
        None
    }
}

/// crazyflie-link's error type has no I/O variant: log the cause, report
/// the link as gone (the session reconnects).
fn io_failed(what: &str, e: &std::io::Error) -> crazyflie_link::Error {
    tracing::warn!(error = %e, "udp link: {what} failed");
    closed_error()
}
