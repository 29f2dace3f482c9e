//! The tap on a real bus (a domain of its own): every topic's messages come
//! out typed, in order, invalid ones flagged and counted, gaps counted.

use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::topics;
use hint_observe::Tap;
use std::time::{Duration, Instant};

#[test]
fn the_tap_hands_out_every_message_and_counts_the_invalid_ones() {
    let domain = Domain::new(&format!("t-observe-{}", std::process::id())).unwrap();
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-tap", &domain)).unwrap();
        let tap = Tap::open(&bus, |name| name != topics::SETPOINT.name).unwrap();
        assert_eq!(tap.topics().len(), topics::ALL_NAMES.len() - 1);
        let poses = bus.publisher(&topics::POSE).unwrap();
        let hints = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
        let setpoints = bus.publisher(&topics::SETPOINT).unwrap();
        poses.publish(hint_bus::testing::pose()).unwrap();
        let mut bad = hint_bus::testing::pose();
        bad.position[0] = f64::NAN;
        poses.publish_unchecked(bad).unwrap();
        hints
            .publish(hint_bus::testing::directional_hint())
            .unwrap();
        setpoints.publish(hint_bus::testing::setpoint()).unwrap();

        let mut seen = Vec::new();
        let t0 = Instant::now();
        while seen.len() < 3 && t0.elapsed() < Duration::from_secs(5) {
            tap.drain(|o| seen.push(o)).unwrap();
            std::thread::sleep(Duration::from_millis(5));
        }
        let summary: Vec<(&str, bool)> = seen.iter().map(|o| (o.topic, o.valid)).collect();
        assert_eq!(
            summary,
            [
                (topics::POSE.name, true),
                (topics::POSE.name, false),
                (topics::DIRECTIONAL_HINT.name, true)
            ]
        );
        assert_eq!(
            seen[0]
                .downcast::<hint_msgs::Pose>()
                .unwrap()
                .mocap_frame_id,
            4242
        );
        assert_eq!(
            seen[2].message.to_json().unwrap()["decoder"],
            "pocketsphinx-en"
        );
        let pose_stats = tap
            .stats()
            .into_iter()
            .find(|s| s.topic.name == topics::POSE.name)
            .unwrap();
        assert_eq!(
            (pose_stats.received, pose_stats.invalid, pose_stats.lost),
            (2, 1, 0)
        );
    }
    let _ = Bus::sweep(&domain);
}
