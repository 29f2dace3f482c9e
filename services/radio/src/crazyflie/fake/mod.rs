//! A fake Crazyflie for tests and benches: the firmware model
//! ([`firmware`]) behind `crazyflie_link::ConnectionTrait`, in memory
//! ([`FakeCrazyflie::connector`]) or served on UDP like a
//! software-in-the-loop Crazyflie ([`udp`]). The link between the two can
//! be cut and restored, to test reconnecting, and slowed down (each uplink
//! packet takes a while to go out, in memory), to test what queues.

pub mod decode;
pub mod firmware;
pub mod udp;

use crate::crazyflie::connect::{ConnectError, Connector};
use async_trait::async_trait;
use crazyflie_link::{Connection, ConnectionStatus, ConnectionTrait, Packet, RadioLinkStatistics};
pub use decode::Uplink;
use firmware::Firmware;
pub use firmware::{Event, FlightState, RawPacket, Record};
use std::sync::{Arc, Mutex};
use tokio::sync::watch;
pub use udp::serve_and_log;

/// One simulated Crazyflie, shared by its connections and the test.
#[derive(Clone)]
pub struct FakeCrazyflie {
    firmware: Arc<Mutex<Firmware>>,
    /// The radio link's generation; odd while cut. A connection belongs to
    /// one generation and dies when it changes.
    link: watch::Sender<u64>,
    /// How long each uplink packet takes to go out (in-memory connections).
    packet_time: Arc<Mutex<std::time::Duration>>,
}

impl Default for FakeCrazyflie {
    fn default() -> Self {
        Self::new()
    }
}

impl FakeCrazyflie {
    /// Boots the firmware (its clock starts now).
    pub fn new() -> Self {
        Self {
            firmware: Arc::new(Mutex::new(Firmware::boot())),
            link: watch::Sender::new(0),
            packet_time: Arc::default(),
        }
    }

    /// A slow link: from now on every uplink packet of an in-memory
    /// connection takes `each` to go out, one after the other.
    pub fn slow_link(&self, each: std::time::Duration) {
        *self.packet_time.lock().unwrap_or_else(|e| e.into_inner()) = each;
    }

    fn packet_time(&self) -> std::time::Duration {
        *self.packet_time.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn firmware(&self) -> std::sync::MutexGuard<'_, Firmware> {
        // A test that panicked while holding it cannot corrupt plain records.
        self.firmware.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn records(&self) -> Vec<Record> {
        self.firmware().records()
    }

    pub fn state(&self) -> FlightState {
        self.firmware().state()
    }

    pub fn reboot(&self) {
        self.firmware().reboot();
    }

    /// The firmware's answer to one uplink packet (None while the link is cut).
    pub fn handle(&self, packet: &Packet) -> Option<Vec<Packet>> {
        if self.is_cut() {
            return None;
        }
        Some(self.firmware().handle(packet))
    }

    pub fn is_cut(&self) -> bool {
        *self.link.borrow() % 2 == 1
    }

    /// Out of range: every connection dies, new ones get no answer.
    pub fn cut_link(&self) {
        self.link
            .send_modify(|g| *g += if *g % 2 == 0 { 1 } else { 0 });
    }

    /// Back in range: new connections work again.
    pub fn restore_link(&self) {
        self.link.send_modify(|g| *g += *g % 2);
    }

    /// A connector that opens in-memory connections to this Crazyflie.
    pub fn connector(&self) -> Arc<dyn Connector> {
        Arc::new(self.clone())
    }

    /// A new in-memory connection, or None while the link is cut.
    pub fn connection(&self) -> Option<Connection> {
        let generation = *self.link.borrow();
        if generation % 2 == 1 {
            return None;
        }
        let (downlink_tx, downlink) = flume::unbounded();
        Some(Connection::new(Box::new(MemoryConnection {
            fake: self.clone(),
            generation,
            link: self.link.subscribe(),
            downlink,
            downlink_tx,
        })))
    }
}

#[async_trait]
impl Connector for FakeCrazyflie {
    fn describe(&self) -> String {
        "fake://memory".into()
    }

    async fn open(&self) -> Result<Connection, ConnectError> {
        self.connection()
            .ok_or_else(|| ConnectError::Open("the fake Crazyflie is out of range".into()))
    }
}

/// An in-memory link: uplink packets go straight to the firmware, its
/// answers come back in order.
struct MemoryConnection {
    fake: FakeCrazyflie,
    generation: u64,
    link: watch::Receiver<u64>,
    downlink: flume::Receiver<Packet>,
    downlink_tx: flume::Sender<Packet>,
}

impl MemoryConnection {
    fn alive(&self) -> bool {
        *self.link.borrow() == self.generation
    }
}

#[async_trait]
impl ConnectionTrait for MemoryConnection {
    async fn wait_close(&self) -> String {
        self.wait_disconnect().await;
        "link lost".into()
    }

    async fn close(&self) {}

    async fn status(&self) -> ConnectionStatus {
        if self.alive() {
            ConnectionStatus::Connected
        } else {
            ConnectionStatus::Disconnected("link lost".into())
        }
    }

    async fn wait_disconnect(&self) {
        let mut link = self.link.clone();
        let generation = self.generation;
        let _ = link.wait_for(|g| *g != generation).await;
    }

    async fn send_packet(&self, packet: Packet) -> Result<(), crazyflie_link::Error> {
        let each = self.fake.packet_time();
        if !each.is_zero() {
            tokio::time::sleep(each).await;
        }
        if !self.alive() {
            return Err(crazyflie_link::Error::Timeout);
        }
        for answer in self.fake.handle(&packet).unwrap_or_default() {
            let _ = self.downlink_tx.send(answer);
        }
        Ok(())
    }

    async fn recv_packet(&self) -> Result<Packet, crazyflie_link::Error> {
        tokio::select! {
            packet = self.downlink.recv_async() => Ok(packet?),
            _ = self.wait_disconnect() => Err(crazyflie_link::Error::Timeout),
        }
    }

    async fn link_statistics(&self) -> Option<RadioLinkStatistics> {
        None
    }
}
