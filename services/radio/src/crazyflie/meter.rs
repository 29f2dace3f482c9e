//! What has actually left for the Crazyflie. crazyflie-lib queues every
//! packet in an unbounded channel of its own before the link sends it, so
//! on a slow link a session that hands it a setpoint per tick builds a
//! queue there, and an e-stop waits behind old velocities. The meter wraps
//! the connection and counts the packets sent per CRTP port; the session
//! hands the library a new setpoint (or pose) only once its previous one
//! has gone, so the library's queue holds at most one of each.

use async_trait::async_trait;
use crazyflie_link::{Connection, ConnectionStatus, ConnectionTrait, Packet, RadioLinkStatistics};
use std::sync::Arc;
use tokio::sync::watch;

/// CRTP has 16 ports.
type PortCounts = [u64; 16];

/// The generic setpoint port (velocity-world setpoints, notify-setpoint-stop).
pub const SETPOINT_PORT: u8 = 7;
/// The localization port (external poses).
pub const LOCALIZATION_PORT: u8 = 6;

/// Counts of packets sent on one connection, per port.
#[derive(Clone)]
pub struct Meter {
    sent: watch::Receiver<PortCounts>,
}

impl Meter {
    /// Waits until at least `n` packets went out on `port` (false: the
    /// connection is gone).
    pub async fn sent_at_least(&mut self, port: u8, n: u64) -> bool {
        self.sent
            .wait_for(|c| c[port as usize & 15] >= n)
            .await
            .is_ok()
    }

    pub fn sent(&self, port: u8) -> u64 {
        self.sent.borrow()[port as usize & 15]
    }
}

/// Packets the session handed the library, per port: with [`Meter`], how
/// many are still queued inside it.
#[derive(Debug, Default, Clone, Copy)]
pub struct Handed(PortCounts);

impl Handed {
    pub fn add(&mut self, port: u8, n: u64) {
        self.0[port as usize & 15] += n;
    }

    pub fn on(&self, port: u8) -> u64 {
        self.0[port as usize & 15]
    }
}

/// A connection that reports each packet it sent.
struct Metered {
    inner: Connection,
    sent: Arc<watch::Sender<PortCounts>>,
}

/// Wraps `link`; the meter counts what it sends from now on.
pub fn metered(link: Connection) -> (Connection, Meter) {
    let (tx, rx) = watch::channel([0; 16]);
    let wrapped = Metered {
        inner: link,
        sent: Arc::new(tx),
    };
    (Connection::new(Box::new(wrapped)), Meter { sent: rx })
}

#[async_trait]
impl ConnectionTrait for Metered {
    async fn wait_close(&self) -> String {
        self.inner.wait_close().await
    }

    async fn close(&self) {
        self.inner.close().await
    }

    async fn status(&self) -> ConnectionStatus {
        self.inner.status().await
    }

    async fn wait_disconnect(&self) {
        self.inner.wait_disconnect().await
    }

    async fn send_packet(&self, packet: Packet) -> Result<(), crazyflie_link::Error> {
        let port = packet.get_port() as usize & 15;
        let sent = self.inner.send_packet(packet).await;
        self.sent.send_modify(|c| c[port] += 1);
        sent
    }

    async fn recv_packet(&self) -> Result<Packet, crazyflie_link::Error> {
        self.inner.recv_packet().await
    }

    async fn link_statistics(&self) -> Option<RadioLinkStatistics> {
        self.inner.link_statistics().await
    }
}
