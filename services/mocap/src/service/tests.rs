//! The client in-process on a mock clock, through a wire the test holds:
//! the handshake, a frame published as a pose, a silent Motive published as
//! lost after 50 ms and connected again after 3 s — on the time the test
//! sets, not slept.

use super::*;
use crate::natnet::{id, split_header};
use hint_bus::TopicSubscriber;
use hint_service::testing::TestDomain;
use hint_service::{Harness, MockClock};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::rc::Rc;

/// Datagrams the test puts on the wire, and what the client sent.
#[derive(Default)]
struct FakeWire {
    inbox: RefCell<VecDeque<Datagram>>,
    sent: RefCell<Vec<(Vec<u8>, SocketAddr)>>,
}

impl Wire for Rc<FakeWire> {
    fn wait(&self, _timeout: Duration) -> anyhow::Result<()> {
        Ok(())
    }

    fn next(&self) -> anyhow::Result<Option<Datagram>> {
        Ok(self.inbox.borrow_mut().pop_front())
    }

    fn send(&self, bytes: &[u8], to: SocketAddr) -> std::io::Result<usize> {
        self.sent.borrow_mut().push((bytes.to_vec(), to));
        Ok(bytes.len())
    }
}

struct Lab {
    wire: Rc<FakeWire>,
    poses: TopicSubscriber<Pose>,
    /// Last: the port above closes before the domain is swept.
    _bus: TestDomain,
}

fn server() -> SocketAddr {
    "10.0.0.2:1510".parse().unwrap()
}

fn packet(name: &str) -> Vec<u8> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/fixtures/natnet/python_natnet");
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The recorded frame with its frame number and valid bit edited.
fn frame(number: i32, tracked: bool) -> Vec<u8> {
    let mut p = packet("mocapframe_packet_v3.bin");
    p[4..8].copy_from_slice(&number.to_le_bytes());
    p[116] = u8::from(tracked);
    p
}

/// A unicast client of RaceQuad (the recordings' body) on a private domain.
fn mocap(name: &str) -> (Harness<Mocap>, Lab) {
    let bus = TestDomain::new("hint-mocap", &format!("mocap-{name}"));
    let cfg = MocapConfig {
        server_address: Some("10.0.0.2".parse().unwrap()),
        mode: StreamMode::Unicast,
        rigid_body: Some("RaceQuad".into()),
        ..MocapConfig::default()
    };
    let clock = MockClock::default();
    let mocap = Mocap::open(bus.service(), cfg, clock.now_ns()).unwrap();
    let wire = Rc::new(FakeWire::default());
    let lab = Lab {
        poses: bus.test().subscriber(&topics::POSE).unwrap(),
        wire: wire.clone(),
        _bus: bus,
    };
    (Harness::new(mocap, NatNet(Box::new(wire)), clock), lab)
}

impl Lab {
    fn from_motive(&self, h: &Harness<Mocap>, bytes: Vec<u8>) {
        self.wire.inbox.borrow_mut().push_back(Datagram {
            bytes,
            from: server(),
            arrival_ns: h.clock.now_ns(),
        });
    }

    /// The message ids sent since the last look, all to Motive.
    fn sent(&self) -> Vec<u16> {
        self.wire
            .sent
            .take()
            .iter()
            .map(|(b, to)| {
                assert_eq!(*to, server());
                split_header(b).unwrap().0
            })
            .collect()
    }

    fn poses(&self) -> Vec<Pose> {
        std::iter::from_fn(|| self.poses.receive().unwrap()).collect()
    }
}

const MS: Duration = Duration::from_millis(1);

#[test]
fn a_frame_is_a_pose_a_silent_motive_is_lost_at_50_ms_and_connected_again_at_3_s() {
    let (mut h, lab) = mocap("silence");
    h.step(Duration::ZERO).unwrap();
    assert_eq!(lab.sent(), [id::CONNECT]);
    lab.from_motive(&h, packet("serverinfo_packet_v3.bin"));
    h.step(MS).unwrap();
    assert_eq!(lab.sent(), [id::REQUEST_MODELDEF, id::KEEPALIVE]);
    lab.from_motive(&h, packet("modeldef_packet_v3.bin"));
    lab.from_motive(&h, frame(10, true));
    h.step(MS).unwrap();
    let p = lab.poses();
    assert_eq!(p.len(), 1);
    assert!(p[0].is_tracked() && p[0].rigid_body_id == 2, "{p:?}");
    // Motive goes quiet: nothing until the pose is 50 ms old, then lost.
    h.step(40 * MS).unwrap();
    assert!(lab.poses().is_empty());
    h.step(10 * MS).unwrap();
    let p = lab.poses();
    assert_eq!(p.len(), 1);
    assert!(!p[0].is_tracked());
    assert!(lab.sent().is_empty(), "no reconnect within 3 s");
    // Its last datagram came at 2 ms: at 2.992 s the unicast stream is still
    // kept alive; past 3 s of silence, connect again.
    h.step(2940 * MS).unwrap();
    assert_eq!(lab.sent(), [id::KEEPALIVE]);
    h.step(20 * MS).unwrap();
    assert_eq!(lab.sent(), [id::CONNECT]);
}

#[test]
fn a_unicast_client_says_goodbye_on_stop() {
    let (mut h, lab) = mocap("goodbye");
    h.step(Duration::ZERO).unwrap();
    lab.sent();
    h.service.on_stop(&h.ports).unwrap();
    assert_eq!(lab.sent(), [id::DISCONNECT]);
}
