//! The session without sockets: handshake, keep-alives, tracking loss,
//! gaps and silence, on real packets (edited in place where a case needs it).

use crate::support;

use hint_mocap::config::{MocapConfig, StreamMode};
use hint_mocap::natnet::{id, split_header};
use hint_mocap::session::{Datagram, Session};
use hint_msgs::BlimpId;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

fn config(mode: StreamMode) -> MocapConfig {
    MocapConfig {
        server_address: Some("10.0.0.2".parse().unwrap()),
        mode,
        rigid_body: Some("RaceQuad".into()),
        ..MocapConfig::default()
    }
}

fn server() -> SocketAddr {
    "10.0.0.2:1510".parse().unwrap()
}

fn dgram(bytes: Vec<u8>, arrival_ns: u64) -> Datagram {
    Datagram {
        bytes,
        from: server(),
        arrival_ns,
    }
}

fn ids(sends: &[(Vec<u8>, SocketAddr)]) -> Vec<u16> {
    sends
        .iter()
        .map(|(b, _)| split_header(b).unwrap().0)
        .collect()
}

/// A connected session tracking RaceQuad.
fn connected(mode: StreamMode, t0: Instant) -> Session {
    let mut s = Session::new(config(mode), &BlimpId::default_blimp(), t0).unwrap();
    s.on_datagram(&dgram(support::packet("serverinfo_packet_v3.bin"), 1), t0);
    s.on_datagram(&dgram(support::packet("modeldef_packet_v3.bin"), 2), t0);
    s
}

/// The real frame with its frame number and rigid-body params edited.
fn frame(number: i32, tracked: bool) -> Vec<u8> {
    let mut p = support::packet("mocapframe_packet_v3.bin");
    p[4..8].copy_from_slice(&number.to_le_bytes());
    // header 4 + frame 4 + marker sets 4 + others 4 + 5·12 + rb count 4 + id/pos/quat/error 36
    assert_eq!(
        i16::from_le_bytes([p[116], p[117]]),
        1,
        "the rigid body's params"
    );
    p[116] = u8::from(tracked);
    p
}

#[test]
fn the_handshake_connects_asks_for_models_and_keeps_a_unicast_stream_alive() {
    let t0 = Instant::now();
    let mut s = Session::new(config(StreamMode::Unicast), &BlimpId::default_blimp(), t0).unwrap();
    let step = s.on_tick(t0, 0);
    assert_eq!(ids(&step.send), [id::CONNECT]);
    assert_eq!(step.send[0].1, server());
    assert!(
        s.on_tick(t0 + Duration::from_millis(10), 0).send.is_empty(),
        "no resend before the retry period"
    );
    assert_eq!(
        ids(&s.on_tick(t0 + Duration::from_millis(1001), 0).send),
        [id::CONNECT]
    );
    let step = s.on_datagram(&dgram(support::packet("serverinfo_packet_v3.bin"), 1), t0);
    assert_eq!(ids(&step.send), [id::REQUEST_MODELDEF, id::KEEPALIVE]);
    s.on_datagram(&dgram(support::packet("modeldef_packet_v3.bin"), 2), t0);
    assert_eq!(s.bodies()[0].tracker.body_id(), Some(2));
    let later = t0 + Duration::from_millis(1500);
    s.on_datagram(&dgram(frame(10, true), 3), later);
    assert_eq!(ids(&s.on_tick(later, 0).send), [id::KEEPALIVE]);
}

#[test]
fn multicast_sends_no_keepalives() {
    let t0 = Instant::now();
    let mut s = connected(StreamMode::Multicast, t0);
    s.on_datagram(&dgram(frame(10, true), 3), t0 + Duration::from_millis(1500));
    assert!(s
        .on_tick(t0 + Duration::from_millis(1500), 0)
        .send
        .is_empty());
}

#[test]
fn a_cleared_valid_bit_publishes_an_untracked_pose() {
    let t0 = Instant::now();
    let mut s = connected(StreamMode::Multicast, t0);
    let good = s.on_datagram(&dgram(frame(100, true), 10), t0).poses;
    assert!(good[0].pose.is_tracked() && good[0].pose.rigid_body_id == 2);
    let lost = s.on_datagram(&dgram(frame(101, false), 11), t0).poses;
    assert_eq!(lost.len(), 1);
    assert!(!lost[0].pose.is_tracked());
    assert_eq!(
        (lost[0].pose.position, lost[0].pose.mocap_frame_id),
        ([0.0; 3], 101)
    );
    assert_eq!(s.bodies()[0].tracker.stats.lost, 1);
}

#[test]
fn gaps_are_counted_duplicates_dropped_and_silence_published_as_lost() {
    let t0 = Instant::now();
    let mut s = connected(StreamMode::Multicast, t0);
    s.on_datagram(&dgram(frame(100, true), 10), t0);
    let after_gap = s
        .on_datagram(&dgram(frame(104, true), 11), t0 + Duration::from_millis(33))
        .poses;
    assert!(after_gap[0].pose.is_tracked());
    assert_eq!(s.bodies()[0].tracker.stats.dropped, 3);
    assert!(
        s.on_datagram(&dgram(frame(103, true), 12), t0)
            .poses
            .is_empty(),
        "a late datagram is not a pose"
    );
    assert_eq!(s.bodies()[0].tracker.stats.stale, 1);
    // 50 ms of silence (the default): a lost pose, then one per period.
    assert!(s
        .on_tick(t0 + Duration::from_millis(60), 99)
        .poses
        .is_empty());
    let silent = s.on_tick(t0 + Duration::from_millis(84), 99).poses;
    assert_eq!(silent.len(), 1);
    assert!(!silent[0].pose.is_tracked());
    assert!(s
        .on_tick(t0 + Duration::from_millis(90), 99)
        .poses
        .is_empty());
    assert_eq!(
        s.on_tick(t0 + Duration::from_millis(135), 99).poses.len(),
        1
    );
}

#[test]
fn frames_before_the_server_info_are_not_guessed_at() {
    let t0 = Instant::now();
    let mut s = Session::new(config(StreamMode::Multicast), &BlimpId::default_blimp(), t0).unwrap();
    assert!(s
        .on_datagram(&dgram(frame(1, true), 1), t0)
        .poses
        .is_empty());
    assert_eq!(s.counters.frames_before_server_info, 1);
    let mut other = dgram(frame(2, true), 2);
    other.from = "10.0.0.9:1511".parse().unwrap();
    s.on_datagram(&other, t0);
    assert_eq!(s.counters.foreign, 1);
}
