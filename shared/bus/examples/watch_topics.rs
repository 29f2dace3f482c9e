//! A subscriber of two topics, top to bottom: one WaitSet, a tick for
//! housekeeping, no spinning while idle, a clean exit on Ctrl-C.

use hint_bus::iceoryx2::prelude::CallbackProgression;
use hint_bus::{Bus, BusConfig};
use hint_msgs::topics;
use std::time::Duration;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let bus = Bus::open(&BusConfig::new("example-monitor", None))?;
    let estimates = bus.subscriber(&topics::ESTIMATE)?;
    let estops = bus.subscriber(&topics::ESTOP)?;

    let waitset = bus.waitset()?;
    let estimate_guard = estimates.attach_to(&waitset)?;
    let estop_guard = estops.attach_to(&waitset)?;
    let tick = waitset.attach_interval(Duration::from_secs(1))?;

    // Returns on Ctrl-C or SIGTERM; the ports drop and nothing stays behind.
    waitset.wait_and_process(|woke| {
        if woke.has_event_from(&estimate_guard) {
            // Events first, then samples (see `TopicSubscriber::take_events`).
            let events = estimates.take_events().unwrap_or_default();
            if events.publisher_died {
                println!("the filter died");
            }
            while let Ok(Some(e)) = estimates.receive() {
                println!(
                    "estimate step {}: committed goal {}",
                    e.step, e.committed.goal
                );
            }
        }
        if woke.has_event_from(&estop_guard) {
            let _ = estops.take_events();
            while let Ok(Some(s)) = estops.receive() {
                println!("e-stop engaged={} by {:?}", s.is_engaged(), s.requester);
            }
        }
        if woke.has_event_from(&tick) {
            bus.maintain();
        }
        CallbackProgression::Continue
    })?;
    Ok(())
}
