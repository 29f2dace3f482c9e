//! A publisher, top to bottom: join the domain, open a topic, publish on a tick.
//!
//!     HINT_DOMAIN=demo cargo run -p hint-bus --example publish_estimates
//!     HINT_DOMAIN=demo cargo run -p hint-bus --example watch_topics

use hint_bus::{testing, Bus, BusConfig};
use hint_msgs::topics;
use std::time::Duration;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let bus = Bus::open(&BusConfig::new("example-filter", None))?;
    let estimates = bus.publisher(&topics::ESTIMATE)?;
    let mut step = 0;
    while !bus.stop_requested() {
        let mut estimate = testing::estimate();
        estimate.step = step;
        let sent = estimates.publish(estimate)?;
        println!(
            "sent estimate step {} as seq {}",
            sent.step, sent.header.seq
        );
        step += 1;
        // A state topic: a subscriber that joins between two sends gets the
        // last estimate from history once we look for late joiners.
        for _ in 0..10 {
            estimates.serve_late_joiners()?;
            bus.maintain();
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    Ok(())
}
