//! Mutated real packets never panic the decoder or the session: they decode
//! or are refused with an error, and the session counts and drops them.
//! What the session publishes around a mutant is held to the pose contract:
//! every pose is one the bus takes, a lost pose carries no position, and
//! every frame is accounted for in the counters. Bounded (a few thousand
//! cases), so it runs with the normal tests.

use crate::support;

use hint_mocap::config::{BodyConfig, MocapConfig, StreamMode};
use hint_mocap::natnet::{decode, id, split_header, Version};
use hint_mocap::session::{BodyPose, Datagram, Session};
use hint_msgs::{Message, MAX_POSITION_M, MAX_SPEED_M_S};
use proptest::prelude::*;
use std::time::{Duration, Instant};

const VERSIONS: [Version; 5] = [
    Version::new(2, 10),
    Version::new(3, 0),
    Version::new(3, 1),
    Version::new(4, 0),
    Version::new(4, 1),
];

fn corpus() -> Vec<Vec<u8>> {
    let mut c: Vec<Vec<u8>> = support::packet_files()
        .iter()
        .map(|n| support::packet(n))
        .collect();
    // A few distinct packets of the capture (responses, unrecognized request).
    let mut seen = std::collections::BTreeSet::new();
    for p in support::capture() {
        if seen.insert(p.payload.get(..2).map(<[u8]>::to_vec)) {
            c.push(p.payload);
        }
    }
    c
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip {
        at: usize,
        bit: u8,
    },
    Set {
        at: usize,
        value: u8,
    },
    /// An i32 count overwritten with a large or negative value.
    Word {
        at: usize,
        value: i32,
    },
    Truncate {
        at: usize,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    Remove {
        at: usize,
        len: usize,
    },
    /// An f32 written anywhere: in a rigid body it is a coordinate Motive
    /// got wrong (a marker swap, a unit slip, a jump).
    Float {
        at: usize,
        value: f32,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, value)| Mutation::Set { at, value }),
        (
            any::<usize>(),
            prop_oneof![
                Just(-1),
                Just(i32::MAX),
                Just(i32::MIN),
                Just(65_536),
                any::<i32>()
            ]
        )
            .prop_map(|(at, value)| Mutation::Word { at, value }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        (
            any::<usize>(),
            proptest::collection::vec(any::<u8>(), 1..16)
        )
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| Mutation::Remove { at, len }),
        (
            any::<usize>(),
            prop_oneof![
                Just(1.0e4f32),
                Just(-2.5e3),
                Just(999.0),
                Just(f32::MAX),
                Just(f32::NAN),
                Just(f32::INFINITY),
                -2.0e3f32..2.0e3,
            ]
        )
            .prop_map(|(at, value)| Mutation::Float { at, value }),
    ]
}

fn apply(p: &mut Vec<u8>, m: &Mutation) {
    let n = p.len().max(1);
    match m {
        Mutation::Flip { at, bit } => {
            if !p.is_empty() {
                p[at % n] ^= 1 << bit
            }
        }
        Mutation::Set { at, value } => {
            if !p.is_empty() {
                p[at % n] = *value
            }
        }
        Mutation::Word { at, value } => {
            if p.len() >= 4 {
                let at = at % (p.len() - 3);
                p[at..at + 4].copy_from_slice(&value.to_le_bytes());
            }
        }
        Mutation::Truncate { at } => p.truncate(at % n),
        Mutation::Insert { at, bytes } => {
            let at = at % (p.len() + 1);
            p.splice(at..at, bytes.iter().copied());
        }
        Mutation::Remove { at, len } => {
            let at = at % n;
            let end = (at + len).min(p.len());
            if at < end {
                p.drain(at..end);
            }
        }
        Mutation::Float { at, value } => {
            if p.len() >= 4 {
                let at = at % (p.len() - 3);
                p[at..at + 4].copy_from_slice(&value.to_le_bytes());
            }
        }
    }
}

/// Two bodies, by name and by id, so every tracker path sees the mutants.
/// The recording streams one body (RaceQuad, id 2): "one" resolves to it
/// once the model definitions arrive, "two" (id 7) is never in the frames.
fn session() -> Session {
    let body = |blimp: &str, name: Option<&str>, id: Option<i32>| BodyConfig {
        blimp: blimp.into(),
        rigid_body: name.map(str::to_string),
        rigid_body_id: id,
    };
    let cfg = MocapConfig {
        server_address: Some("127.0.0.1".parse().unwrap()),
        mode: StreamMode::Unicast,
        body: vec![
            body("one", Some("RaceQuad"), None),
            body("two", None, Some(7)),
        ],
        ..MocapConfig::default()
    };
    Session::new(cfg, &hint_msgs::BlimpId::default_blimp(), Instant::now()).unwrap()
}

const FROM: &str = "127.0.0.1:1510";
/// Motive streams a frame every 1/120 s here.
const PERIOD: Duration = Duration::from_micros(8_333);

fn dgram(bytes: Vec<u8>, arrival_ns: u64) -> Datagram {
    Datagram {
        bytes,
        from: FROM.parse().unwrap(),
        arrival_ns,
    }
}

/// The captured session's handshake and its first frames, in order (each
/// with its own frame number and camera time, so the velocity fit runs).
struct Captured {
    server_info: Vec<u8>,
    model_def: Vec<u8>,
    frames: Vec<Vec<u8>>,
}

fn captured() -> &'static Captured {
    static CAPTURED: std::sync::OnceLock<Captured> = std::sync::OnceLock::new();
    CAPTURED.get_or_init(|| {
        let packets = support::capture();
        let kind = |c: &support::Captured| split_header(&c.payload).unwrap().0;
        let find = |id: u16| {
            packets
                .iter()
                .find(|c| kind(c) == id)
                .unwrap()
                .payload
                .clone()
        };
        Captured {
            server_info: find(id::SERVERINFO),
            model_def: find(id::MODELDEF),
            frames: packets
                .iter()
                .filter(|c| kind(c) == id::FRAMEOFDATA)
                .take(12)
                .map(|c| c.payload.clone())
                .collect(),
        }
    })
}

/// Connected (server info, model definitions), then the first four
/// captured frames, so a mutant meets a velocity fit in progress.
fn session_in_flight(t0: Instant) -> (Session, Vec<BodyPose>) {
    let c = captured();
    let mut s = session();
    s.on_datagram(&dgram(c.server_info.clone(), 1), t0);
    s.on_datagram(&dgram(c.model_def.clone(), 2), t0);
    let mut published = Vec::new();
    for k in 0..4 {
        published.extend(feed(&mut s, c.frames[k].clone(), t0, k));
    }
    (s, published)
}

/// Datagram `k` of the run, arriving at its time.
fn feed(s: &mut Session, bytes: Vec<u8>, t0: Instant, k: usize) -> Vec<BodyPose> {
    let at = t0 + PERIOD * k as u32;
    s.on_datagram(&dgram(bytes, 10 + k as u64), at).poses
}

/// Everything published is what the contract allows, and the counters add
/// up: each frame a body took is a tracked pose, a lost one, or absent.
fn check_published(s: &Session, published: &[BodyPose]) -> Result<(), TestCaseError> {
    for p in published {
        let pose = &p.pose;
        prop_assert!(
            pose.validate().is_ok(),
            "the bus would refuse {pose:?}: {:?}",
            pose.validate()
        );
        if pose.is_tracked() {
            prop_assert!(
                pose.position.iter().all(|v| v.abs() <= MAX_POSITION_M),
                "{pose:?}"
            );
            let speed = pose.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
            prop_assert!(speed <= MAX_SPEED_M_S, "{pose:?}");
        } else {
            prop_assert_eq!(
                (pose.position, pose.velocity),
                ([0.0; 3], [0.0; 3]),
                "a lost pose carries no position"
            );
        }
    }
    for (i, b) in s.bodies().iter().enumerate() {
        let st = &b.tracker.stats;
        let of_body = || published.iter().filter(move |p| p.body == i);
        let tracked = of_body().filter(|p| p.pose.is_tracked()).count() as u64;
        let untracked = of_body().count() as u64 - tracked;
        prop_assert_eq!(
            tracked + untracked + st.missing,
            st.frames,
            "{}: {:?}",
            b.blimp,
            st
        );
        prop_assert!(
            st.refused <= untracked && untracked <= st.lost,
            "{}: {:?}",
            b.blimp,
            st
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_real_packets_never_panic_or_publish_outside_the_contract(
        which in any::<usize>(),
        muts in proptest::collection::vec(mutation(), 1..5),
    ) {
        let corpus = corpus_cached();
        let mut p = corpus[which % corpus.len()].clone();
        for m in &muts {
            apply(&mut p, m);
        }
        for v in VERSIONS {
            let _ = decode(&p, v);
        }
        // And through a session in flight, going on with real frames after it.
        let t0 = Instant::now();
        let (mut s, mut published) = session_in_flight(t0);
        published.extend(feed(&mut s, p, t0, 4));
        for k in 5..9 {
            published.extend(feed(&mut s, captured().frames[k].clone(), t0, k));
        }
        check_published(&s, &published)?;
    }

    /// A coordinate Motive got wrong in an otherwise good frame: a pose
    /// within the contract, or refused and counted; the next good frame is
    /// tracked again either way.
    #[test]
    fn a_wrong_coordinate_is_refused_or_within_the_contract(
        axis in 0usize..3,
        value in prop_oneof![Just(1.0e4f32), Just(-1.0e3 - 0.5), Just(f32::MAX), -50.0f32..50.0],
    ) {
        let t0 = Instant::now();
        let (mut s, mut published) = session_in_flight(t0);
        let bad = support::with_rigid_bodies(&captured().frames[4], |bodies| {
            // A rigid body's bytes: id, then x, y, z.
            let at = 4 + 4 * axis;
            bodies[0][at..at + 4].copy_from_slice(&value.to_le_bytes());
        });
        let step = feed(&mut s, bad, t0, 4);
        prop_assert_eq!(step.len(), 1, "one pose for the body in the frame");
        let refused = !step[0].pose.is_tracked();
        published.extend(step);
        check_published(&s, &published)?;
        prop_assert_eq!(s.bodies()[0].tracker.stats.refused, u64::from(refused));
        if value.abs() > 1.0e3 {
            prop_assert!(refused, "{value} m is outside any lab");
        }
        let next = feed(&mut s, captured().frames[5].clone(), t0, 5);
        prop_assert!(next[0].pose.is_tracked());
    }
}

#[test]
fn a_jump_is_refused_by_its_speed_counted_and_the_body_tracked_again() {
    let t0 = Instant::now();
    let (mut s, _) = session_in_flight(t0);
    // 2 m in one frame: in the room, but 2 m / 8.3 ms through the velocity fit
    // is far beyond any blimp's speed.
    let jumped = support::with_rigid_bodies(&captured().frames[4], |bodies| {
        let x = f32::from_le_bytes(bodies[0][4..8].try_into().unwrap());
        bodies[0][4..8].copy_from_slice(&(x + 2.0).to_le_bytes());
    });
    let poses = feed(&mut s, jumped, t0, 4);
    assert!(!poses[0].pose.is_tracked(), "{:?}", poses[0].pose);
    assert_eq!(
        poses[0].pose.mocap_frame_id, 162_738,
        "the frame it refused"
    );
    let stats = &s.bodies()[0].tracker.stats;
    assert_eq!((stats.refused, stats.lost), (1, 1));
    // The fit restarted without the jump: the next frames are tracked, slow.
    for k in 5..9 {
        let p = feed(&mut s, captured().frames[k].clone(), t0, k)[0].pose;
        assert!(p.is_tracked());
        assert!(p.velocity.iter().all(|v| v.abs() < 1.0), "{p:?}");
    }
}

#[test]
fn frame_numbers_that_start_again_are_followed_not_dropped_as_stale() {
    let t0 = Instant::now();
    let (mut s, _) = session_in_flight(t0);
    // Motive restarted: its numbering starts again far below the last frame.
    let mut restarted = captured().frames[4].clone();
    restarted[4..8].copy_from_slice(&7i32.to_le_bytes());
    assert!(feed(&mut s, restarted, t0, 4)[0].pose.is_tracked());
    // A few frames back is still a late datagram.
    let mut late = captured().frames[5].clone();
    late[4..8].copy_from_slice(&5i32.to_le_bytes());
    assert!(feed(&mut s, late, t0, 5).is_empty());
    let stats = &s.bodies()[0].tracker.stats;
    assert_eq!((stats.renumbered, stats.stale), (1, 1));
}

fn corpus_cached() -> &'static [Vec<u8>] {
    static CORPUS: std::sync::OnceLock<Vec<Vec<u8>>> = std::sync::OnceLock::new();
    CORPUS.get_or_init(corpus)
}

#[test]
fn every_prefix_of_every_real_packet_is_refused_or_decoded_without_panic() {
    let mut refused = 0;
    for p in corpus_cached() {
        for len in 0..p.len() {
            for v in VERSIONS {
                if decode(&p[..len], v).is_err() {
                    refused += 1;
                }
            }
        }
    }
    assert!(refused > 10_000, "{refused}");
}

#[test]
fn a_session_counts_and_drops_garbage() {
    let mut s = session();
    let from = "127.0.0.1:1510".parse().unwrap();
    let now = Instant::now();
    let info = support::packet("serverinfo_packet_v3.bin");
    s.on_datagram(
        &Datagram {
            bytes: info,
            from,
            arrival_ns: 1,
        },
        now,
    );
    let mut frame = support::packet("mocapframe_packet_v3.bin");
    frame.truncate(100);
    let step = s.on_datagram(
        &Datagram {
            bytes: frame,
            from,
            arrival_ns: 2,
        },
        now,
    );
    assert!(step.poses.is_empty());
    let step = s.on_datagram(
        &Datagram {
            bytes: vec![0xff, 0x7f, 0, 0],
            from,
            arrival_ns: 3,
        },
        now,
    );
    assert!(step.poses.is_empty());
    assert_eq!(s.counters.malformed, 2);
}
