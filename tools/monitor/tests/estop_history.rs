//! The monitor's e-stop publisher keeps its history in step with the lab:
//! a radio that (re)starts after someone else released an e-stop the
//! monitor engaged must not find that old engage in the monitor's history.

use hint_bus::{Bus, BusConfig, Domain};
use hint_monitor::estop::EStopButton;
use hint_msgs::{topics, EStop};
use std::time::{Duration, Instant};

/// What a radio that joins now finds: the history of every live publisher.
fn late_joiner_sees(bus: &Bus, button: &EStopButton) -> Vec<bool> {
    let sub = bus.subscriber(&topics::ESTOP).unwrap();
    let mut seen = Vec::new();
    let t0 = Instant::now();
    while seen.is_empty() && t0.elapsed() < Duration::from_secs(5) {
        button.serve_late_joiners().unwrap();
        while let Some(e) = sub.receive().unwrap() {
            seen.push(e.is_engaged());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    seen
}

#[test]
fn a_release_by_someone_else_replaces_the_monitors_engage_in_its_history() {
    let domain = Domain::new(&format!("t-monitor-estop-{}", std::process::id())).unwrap();
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-monitor-estop", &domain)).unwrap();
        let mut button = EStopButton::open(&bus).unwrap();
        button.press(true).unwrap();
        assert_eq!(late_joiner_sees(&bus, &button), [true]);

        // Someone else (the command line) releases it and leaves.
        let release = EStop::reset("hint-radio estop", "operator").unwrap();
        let released = {
            let cli = bus.publisher(&topics::ESTOP).unwrap();
            cli.publish(release).unwrap()
        };
        // The other's release is followed, once.
        assert!(button.follow(&released).unwrap());
        assert!(!button.follow(&released).unwrap());
        assert_eq!(late_joiner_sees(&bus, &button), [false]);
    }
    let _ = Bus::sweep(&domain);
}

#[test]
fn a_monitor_that_never_pressed_publishes_nothing() {
    let domain = Domain::new(&format!("t-monitor-quiet-{}", std::process::id())).unwrap();
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-monitor-quiet", &domain)).unwrap();
        let mut button = EStopButton::open(&bus).unwrap();
        let engage = EStop::engage("hint-radio estop", "operator").unwrap();
        assert!(!button.follow(&engage).unwrap());
        let sub = bus.subscriber(&topics::ESTOP).unwrap();
        button.serve_late_joiners().unwrap();
        std::thread::sleep(Duration::from_millis(50));
        assert!(sub.receive().unwrap().is_none());
    }
    let _ = Bus::sweep(&domain);
}
