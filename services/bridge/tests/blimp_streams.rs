//! Two blimps' poses over two bridges on loopback (mutual TLS, the deployed
//! access control): each blimp's stream arrives on that blimp's topic only,
//! and a blimp the configs do not name does not cross.

use crate::support;

use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{topics, BlimpId, Pose};
use std::time::Duration;
use support::*;

fn blimp(id: &str) -> BlimpId {
    BlimpId::new(id).unwrap()
}

#[test]
fn each_blimps_poses_cross_on_their_own_stream_and_unnamed_ones_stay() {
    let dir = run_dir("blimp-streams");
    let pki = dir.join("pki");
    let lo = || vec!["127.0.0.1".to_string()];
    make_pki(&pki, &[("lab-a", lo()), ("lab-b", lo())]);
    let (da, db): (Domain, Domain) = (domain("streams-a"), domain("streams-b"));
    // Apart from the two-host test's loopback ports (20 000–40 029) and the bench's (30 000–39 999).
    let port = 50_000 + (std::process::id() % 10_000) as u16;
    let head = "key_prefix = \"hint/streams\"\nblimps = [\"one\", \"two\"]";
    let pose = ["hint/mocap/pose"];
    let config_a = loopback_config(&dir, "a.toml", "lab-a", head, &pose, "in");
    let config_b = loopback_config(&dir, "b.toml", "lab-b", head, &pose, "out");
    let (a, b) = loopback_pair(&dir, &pki, (&da, &config_a), (&db, &config_b), port);
    let bus_a = Bus::open(&BusConfig::with_fixed_domain("test-a", &da)).unwrap();
    let at_a: Vec<_> = ["one", "two", "three"]
        .iter()
        .map(|id| bus_a.subscriber_for(&topics::POSE, &blimp(id)).unwrap())
        .collect();
    let bus_b = Bus::open(&BusConfig::with_fixed_domain("test-b", &db)).unwrap();
    let from_b: Vec<_> = ["one", "two", "three"]
        .iter()
        .map(|id| bus_b.publisher_for(&topics::POSE, &blimp(id)).unwrap())
        .collect();
    // Blimp n's poses say x = n, so a pose on the wrong stream shows.
    let mut seen: [Vec<f64>; 3] = Default::default();
    let crossed = wait_until(Duration::from_secs(20), || {
        for (n, p) in from_b.iter().enumerate() {
            p.publish(Pose::tracked([n as f64 + 1.0, 0.0, 1.0], [0.0; 3], 0.0))
                .unwrap();
        }
        std::thread::sleep(Duration::from_millis(50));
        for (n, s) in at_a.iter().enumerate() {
            while let Ok(Some(m)) = s.receive() {
                seen[n].push(m.position[0]);
            }
        }
        seen[0].len() > 5 && seen[1].len() > 5
    });
    assert!(
        crossed,
        "the poses did not cross: {seen:?}\n{}\n{}",
        a.log_text(),
        b.log_text()
    );
    assert!(
        seen[0].iter().all(|x| *x == 1.0),
        "one's stream: {:?}",
        seen[0]
    );
    assert!(
        seen[1].iter().all(|x| *x == 2.0),
        "two's stream: {:?}",
        seen[1]
    );
    assert!(
        seen[2].is_empty(),
        "three is not named, yet crossed: {:?}",
        seen[2]
    );
    for key in ["hint/streams/one/mocap/pose", "hint/streams/two/mocap/pose"] {
        assert!(a.log_text().contains(key), "A does not forward {key}");
    }
    drop((at_a, from_b, bus_a, bus_b));
    drop((a, b));
    for d in [&da, &db] {
        assert!(sweep(d).is_empty(), "{d} left shared memory");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
