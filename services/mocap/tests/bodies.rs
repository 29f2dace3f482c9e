//! Several rigid bodies of one NatNet stream, each for its own blimp, in the
//! session without sockets. The recording holds one body (RaceQuad, id 2),
//! so its frames are edited: a second body (id 7, RaceQuad's bytes moved by
//! a known offset) is added, or taken out again where a case needs it.

use crate::support;

use hint_mocap::config::{BodyConfig, MocapConfig};
use hint_mocap::natnet::{id, split_header};
use hint_mocap::session::{BodyPose, Datagram, Session};
use hint_msgs::BlimpId;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// Body two sits this far from RaceQuad, in Motive's Y-up axes.
const OFFSET: [f32; 3] = [1.0, 0.25, -0.5];
const TWO: i32 = 7;
/// A frame every 1/120 s, as Motive streams here.
const PERIOD: Duration = Duration::from_micros(8_333);

fn body(blimp: &str, name: Option<&str>, id: Option<i32>) -> BodyConfig {
    BodyConfig {
        blimp: blimp.into(),
        rigid_body: name.map(str::to_string),
        rigid_body_id: id,
    }
}

fn config(bodies: Vec<BodyConfig>) -> MocapConfig {
    MocapConfig {
        server_address: Some("10.0.0.2".parse().unwrap()),
        body: bodies,
        ..MocapConfig::default()
    }
}

fn dgram(bytes: Vec<u8>, arrival_ns: u64) -> Datagram {
    Datagram {
        bytes,
        from: "10.0.0.2:1510".parse::<SocketAddr>().unwrap(),
        arrival_ns,
    }
}

/// A session with RaceQuad for "one" by name and body 7 for "two" by id, connected.
fn connected(bodies: Vec<BodyConfig>, t0: Instant) -> Session {
    let mut s = Session::new(config(bodies), &BlimpId::default_blimp(), t0).unwrap();
    s.on_datagram(&dgram(support::packet("serverinfo_packet_v3.bin"), 1), t0);
    s.on_datagram(&dgram(support::packet("modeldef_packet_v3.bin"), 2), t0);
    s
}

fn two_bodies() -> Vec<BodyConfig> {
    vec![
        body("one", Some("RaceQuad"), None),
        body("two", None, Some(TWO)),
    ]
}

/// The recorded frame as `number`, with body two in it or not.
fn frame(number: i32, with_two: bool) -> Vec<u8> {
    let mut p = support::packet("mocapframe_packet_v3.bin");
    p[4..8].copy_from_slice(&number.to_le_bytes());
    support::with_rigid_bodies(&p, |bodies| {
        assert_eq!(bodies.len(), 1, "the recording has one rigid body");
        if with_two {
            let two = support::moved_copy(&bodies[0], TWO, OFFSET);
            bodies.push(two);
        }
    })
}

fn blimp_of(s: &Session, p: &BodyPose) -> String {
    s.bodies()[p.body].blimp.to_string()
}

/// Poses for "one", for "two", and untracked ones for "two".
fn per_blimp(s: &Session, poses: &[BodyPose]) -> (usize, usize, usize) {
    let of = |b: &'static str| poses.iter().filter(move |p| blimp_of(s, p) == b);
    let lost_two = of("two").filter(|p| !p.pose.is_tracked()).count();
    (of("one").count(), of("two").count(), lost_two)
}

#[test]
fn the_edited_frame_decodes_with_both_bodies() {
    let m = hint_mocap::natnet::decode(&frame(5, true), hint_mocap::natnet::Version::new(3, 0))
        .unwrap();
    let hint_mocap::natnet::Message::FrameOfData(f) = m else {
        panic!("{m:?}")
    };
    let ids: Vec<i32> = f.rigid_bodies.iter().map(|rb| rb.id).collect();
    assert_eq!(ids, [2, TWO]);
    assert_eq!((f.end_of_data, f.trailing_bytes), (Some(0), 0));
    let (a, b) = (&f.rigid_bodies[0], &f.rigid_bodies[1]);
    for ((pb, pa), d) in b.position.iter().zip(&a.position).zip(&OFFSET) {
        assert!((pb - pa - d).abs() < 1e-6);
    }
    assert_eq!(a.orientation, b.orientation);
}

#[test]
fn each_body_comes_out_for_its_own_blimp_at_its_own_position() {
    let t0 = Instant::now();
    let mut s = connected(two_bodies(), t0);
    assert_eq!(
        s.body("one").unwrap().tracker.body_id(),
        Some(2),
        "resolved by name"
    );
    assert_eq!(s.body("two").unwrap().tracker.body_id(), Some(TWO));
    let poses = s.on_datagram(&dgram(frame(100, true), 10), t0).poses;
    assert_eq!(poses.len(), 2);
    let (one, two) = (&poses[0], &poses[1]);
    assert_eq!(
        (blimp_of(&s, one).as_str(), one.pose.rigid_body_id),
        ("one", 2)
    );
    assert_eq!(
        (blimp_of(&s, two).as_str(), two.pose.rigid_body_id),
        ("two", TWO)
    );
    assert!(one.pose.is_tracked() && two.pose.is_tracked());
    // Y-up (x, y, z) → z-up (x, −z, y): the offset moves x by 1, y by 0.5, z by 0.25.
    let d: Vec<f64> = (0..3)
        .map(|k| two.pose.position[k] - one.pose.position[k])
        .collect();
    let want = [1.0, 0.5, 0.25];
    for k in 0..3 {
        assert!((d[k] - want[k]).abs() < 1e-6, "{d:?}");
    }
    assert!((one.pose.heading - two.pose.heading).abs() < 1e-12);
    assert_eq!(one.pose.mocap_frame_id, two.pose.mocap_frame_id);
}

#[test]
fn a_body_gone_from_the_frames_is_lost_after_stale_after_ms_and_the_other_goes_on() {
    let t0 = Instant::now();
    let mut s = connected(two_bodies(), t0);
    // Frames 100..=103 hold both; from 104 on, body two is not in them.
    let mut last_two = t0;
    let mut lost_at = None;
    for k in 0..30 {
        let now = t0 + PERIOD * k;
        let with_two = k < 4;
        if with_two {
            last_two = now;
        }
        let step = s.on_datagram(
            &dgram(frame(100 + k as i32, with_two), 10 + u64::from(k)),
            now,
        );
        let (one, two, _) = per_blimp(&s, &step.poses);
        assert_eq!(one, 1, "frame {k}: one goes on");
        assert_eq!(
            two,
            usize::from(with_two),
            "frame {k}: no pose for a body not in it"
        );
        let tick = s.on_tick(now + Duration::from_millis(1), 0);
        let (one, _, lost_two) = per_blimp(&s, &tick.poses);
        assert_eq!(one, 0, "one is never silent");
        if lost_two > 0 && lost_at.is_none() {
            lost_at = Some(now + Duration::from_millis(1));
        }
    }
    let lost_at = lost_at.expect("two published as lost");
    let away = lost_at - last_two;
    assert!(
        away >= Duration::from_millis(50) && away < Duration::from_millis(50) + PERIOD * 2,
        "lost after {away:?} away"
    );
    let two = s.body("two").unwrap();
    assert_eq!(two.tracker.stats.lost, 26, "frames without it");
    assert_eq!(s.body("one").unwrap().tracker.stats.lost, 0);
    // It comes back: tracked again, on its own stream.
    let back = s
        .on_datagram(&dgram(frame(130, true), 99), t0 + PERIOD * 30)
        .poses;
    assert_eq!(back.len(), 2);
    assert!(back.iter().all(|p| p.pose.is_tracked()));
}

#[test]
fn when_frames_stop_every_body_is_lost_on_its_own_stream() {
    let t0 = Instant::now();
    let mut s = connected(two_bodies(), t0);
    s.on_datagram(&dgram(frame(100, true), 10), t0);
    let silent = s.on_tick(t0 + Duration::from_millis(55), 99).poses;
    let mut blimps: Vec<String> = silent.iter().map(|p| blimp_of(&s, p)).collect();
    blimps.sort();
    assert_eq!(blimps, ["one", "two"]);
    assert!(silent.iter().all(|p| !p.pose.is_tracked()));
    assert_eq!(
        silent
            .iter()
            .map(|p| p.pose.rigid_body_id)
            .collect::<Vec<_>>(),
        [2, TWO]
    );
}

#[test]
fn a_name_that_resolves_to_another_blimps_body_is_not_tracked() {
    let t0 = Instant::now();
    // RaceQuad is streaming id 2: "one" by name and "two" by id are one body.
    let mut s = connected(
        vec![
            body("one", Some("RaceQuad"), None),
            body("two", None, Some(2)),
        ],
        t0,
    );
    assert_eq!(s.body("one").unwrap().tracker.body_id(), None);
    let poses = s.on_datagram(&dgram(frame(100, false), 10), t0).poses;
    assert_eq!(poses.len(), 1);
    assert_eq!(blimp_of(&s, &poses[0]), "two");
    // Still unresolved: the model definitions are asked for again.
    let sends = s.on_tick(t0 + Duration::from_secs(3), 0).send;
    assert!(sends
        .iter()
        .any(|(b, _)| split_header(b).unwrap().0 == id::REQUEST_MODELDEF));
}

#[test]
fn the_top_level_body_is_the_bus_blimps() {
    let cfg = MocapConfig {
        rigid_body: Some("RaceQuad".into()),
        ..MocapConfig::default()
    };
    let s = Session::new(cfg, &BlimpId::new("two").unwrap(), Instant::now()).unwrap();
    assert_eq!(s.bodies().len(), 1);
    assert_eq!(s.bodies()[0].blimp.as_str(), "two");
    // Both forms at once is refused, naming them.
    let both = MocapConfig {
        rigid_body: Some("RaceQuad".into()),
        body: two_bodies(),
        ..MocapConfig::default()
    };
    let e = Session::new(both, &BlimpId::default_blimp(), Instant::now())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("`[[body]]`") && e.contains("`rigid_body`"),
        "{e}"
    );
}
