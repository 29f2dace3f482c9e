//! The fake served on UDP as a software-in-the-loop Crazyflie is: one CRTP
//! packet (header byte, then data) per datagram, answers to the sender.

use super::FakeCrazyflie;
use crazyflie_link::Packet;
use std::net::SocketAddr;
use tokio::net::UdpSocket;

impl FakeCrazyflie {
    /// Serves this Crazyflie on `bind` (port 0: any free one) until the
    /// runtime ends; returns the address it listens on.
    pub async fn serve_udp(&self, bind: SocketAddr) -> std::io::Result<SocketAddr> {
        let socket = UdpSocket::bind(bind).await?;
        let addr = socket.local_addr()?;
        let fake = self.clone();
        tokio::spawn(async move {
            let mut buf = [0u8; 64];
            loop {
                let Ok((n, from)) = socket.recv_from(&mut buf).await else {
                    continue;
                };
                // An empty datagram is no packet; cut: nothing arrives.
                if n == 0 {
                    continue;
                }
                let Some(answers) = fake.handle(&Packet::from(buf[..n].to_vec())) else {
                    continue;
                };
                for answer in answers {
                    let _ = socket.send_to(&Vec::<u8>::from(answer), from).await;
                }
            }
        });
        Ok(addr)
    }

    /// [`Self::serve_udp`] on a thread of its own, for tests that drive a
    /// real `hint-radio` process (real time).
    pub fn serve_udp_in_background(&self, bind: SocketAddr) -> std::io::Result<SocketAddr> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        let addr = runtime.block_on(self.serve_udp(bind))?;
        std::thread::Builder::new()
            .name("fake-crazyflie".into())
            .spawn(move || runtime.block_on(std::future::pending::<()>()))?;
        Ok(addr)
    }
}

/// `hint-radio fake-crazyflie`: the fake of the tests as a process, on
/// UDP, logging what it received once a second. Runs until killed.
pub fn serve_and_log(listen: SocketAddr) -> anyhow::Result<()> {
    use super::{Event, Uplink};
    use anyhow::Context;
    use std::time::Duration;
    use tracing::info;
    let fake = FakeCrazyflie::new();
    let addr = fake
        .serve_udp_in_background(listen)
        .with_context(|| format!("listening on {listen}"))?;
    info!(%addr, "fake Crazyflie listening (uri = \"udp://{addr}\")");
    let mut seen = 0;
    loop {
        std::thread::sleep(Duration::from_secs(1));
        let records = fake.records();
        let new = &records[seen..];
        seen = records.len();
        let count = |f: fn(&Uplink) -> bool| {
            new.iter()
                .filter(|r| matches!(r.event, Event::Received { uplink, .. } if f(&uplink)))
                .count()
        };
        let setpoints = count(|u| matches!(u, Uplink::VelocityWorld { .. }));
        let poses = count(|u| matches!(u, Uplink::ExternalPose { .. }));
        info!(setpoints, poses, state = ?fake.state(), "fake Crazyflie: last second");
    }
}
