//! Mutated real packets never panic the decoder or the session: they decode
//! or are refused with an error, and the session counts and drops them.
//! Bounded (a few thousand cases), so it runs with the normal tests.

mod support;

use hint_mocap::config::{BodyConfig, MocapConfig, StreamMode};
use hint_mocap::natnet::{decode, Version};
use hint_mocap::session::{Datagram, Session};
use proptest::prelude::*;
use std::time::Instant;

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
    }
}

/// Two bodies, by name and by id, so every tracker path sees the mutants.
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_real_packets_never_panic(which in any::<usize>(), muts in proptest::collection::vec(mutation(), 1..5)) {
        let corpus = corpus_cached();
        let mut p = corpus[which % corpus.len()].clone();
        for m in &muts {
            apply(&mut p, m);
        }
        for v in VERSIONS {
            let _ = decode(&p, v);
        }
        // And through a session that believes the server speaks 3.0.
        let mut s = session();
        let now = Instant::now();
        let from = "127.0.0.1:1510".parse().unwrap();
        let info = support::packet("serverinfo_packet_v3.bin");
        let _ = s.on_datagram(&Datagram { bytes: info, from, arrival_ns: 1 }, now);
        let _ = s.on_datagram(&Datagram { bytes: p, from, arrival_ns: 2 }, now);
    }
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
