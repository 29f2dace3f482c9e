//! The UDP side: a command socket (requests out; replies, and in unicast
//! mode the frames, in) and in multicast mode a data socket joined to the
//! group. One reader thread per socket feeds a channel with each datagram
//! and its arrival time; the service waits on that channel.

use crate::config::{MocapConfig, StreamMode};
use crate::session::Datagram;
use anyhow::{Context, Result};
use socket2::{Domain, Protocol, Socket, Type};
use std::cell::RefCell;
use std::net::{SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Largest NatNet datagram (the SDK's MAX_PACKETSIZE is 65503).
const MAX_DATAGRAM: usize = 65_536;
const READ_TIMEOUT: Duration = Duration::from_millis(100);

pub struct NatNetSockets {
    command: UdpSocket,
    received: Receiver<Datagram>,
    /// The datagram that ended a wait, until it is taken.
    waiting: RefCell<Option<Datagram>>,
    stop: Arc<AtomicBool>,
    readers: Vec<JoinHandle<()>>,
}

fn multicast_socket(cfg: &MocapConfig) -> Result<UdpSocket> {
    let s = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    // Several clients on one host (a monitor beside the service) share the port.
    s.set_reuse_address(true)?;
    s.bind(
        &SocketAddr::V4(SocketAddrV4::new(
            std::net::Ipv4Addr::UNSPECIFIED,
            cfg.data_port,
        ))
        .into(),
    )
    .with_context(|| format!("binding the NatNet data port {}", cfg.data_port))?;
    s.join_multicast_v4(&cfg.multicast_group, &cfg.local_address)
        .with_context(|| format!("joining {} on {}", cfg.multicast_group, cfg.local_address))?;
    let _ = s.set_recv_buffer_size(4 << 20);
    Ok(s.into())
}

fn reader(
    socket: UdpSocket,
    tx: std::sync::mpsc::Sender<Datagram>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        while !stop.load(Ordering::Relaxed) {
            match socket.recv_from(&mut buf) {
                Ok((n, from)) => {
                    let d = Datagram {
                        bytes: buf[..n].to_vec(),
                        from,
                        arrival_ns: hint_msgs::monotonic_ns(),
                    };
                    if tx.send(d).is_err() {
                        return;
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                // ICMP port unreachable from a server not up yet, and the like.
                Err(e) => {
                    tracing::debug!(error = %e, "NatNet socket read failed");
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
        }
    })
}

impl NatNetSockets {
    pub fn open(cfg: &MocapConfig) -> Result<Self> {
        let command =
            UdpSocket::bind(SocketAddrV4::new(cfg.local_address, 0)).with_context(|| {
                format!("opening the NatNet command socket on {}", cfg.local_address)
            })?;
        command
            .set_broadcast(true)
            .context("enabling broadcast for discovery")?;
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, received) = channel();
        let mut readers = Vec::new();
        let c = command.try_clone()?;
        c.set_read_timeout(Some(READ_TIMEOUT))?;
        readers.push(reader(c, tx.clone(), stop.clone()));
        if cfg.mode == StreamMode::Multicast {
            let data = multicast_socket(cfg)?;
            data.set_read_timeout(Some(READ_TIMEOUT))?;
            readers.push(reader(data, tx, stop.clone()));
        }
        Ok(Self {
            command,
            received,
            waiting: RefCell::new(None),
            stop,
            readers,
        })
    }

    pub fn local_command_addr(&self) -> Option<SocketAddr> {
        self.command.local_addr().ok()
    }

    pub fn send(&self, bytes: &[u8], to: SocketAddr) -> std::io::Result<usize> {
        self.command.send_to(bytes, to)
    }

    /// Block until a datagram waits or `timeout` passes (the datagram stays
    /// for [`Self::next_datagram`]).
    pub fn wait_for_datagram(&self, timeout: Duration) -> Result<()> {
        if self.waiting.borrow().is_some() {
            return Ok(());
        }
        match self.received.recv_timeout(timeout) {
            Ok(d) => *self.waiting.borrow_mut() = Some(d),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                anyhow::bail!("the NatNet socket readers stopped")
            }
        }
        Ok(())
    }

    /// The next datagram received, if any, without blocking.
    pub fn next_datagram(&self) -> Result<Option<Datagram>> {
        if let Some(d) = self.waiting.borrow_mut().take() {
            return Ok(Some(d));
        }
        match self.received.try_recv() {
            Ok(d) => Ok(Some(d)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => anyhow::bail!("the NatNet socket readers stopped"),
        }
    }
}

impl Drop for NatNetSockets {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for r in self.readers.drain(..) {
            let _ = r.join();
        }
    }
}
