//! `--compare`: the live filter's estimates against the recorded ones.

use hint_bus::TopicSubscriber;
use hint_msgs::Estimate;
use hint_record::file::Recording;
use hint_record::replay;
use std::time::{Duration, Instant};

/// The estimates a live filter made of the replayed evidence.
pub struct Recomputed {
    sub: Option<TopicSubscriber<Estimate>>,
    pub estimates: Vec<Estimate>,
}

impl Recomputed {
    /// `None`: not comparing, nothing is collected.
    pub fn new(sub: Option<TopicSubscriber<Estimate>>) -> Self {
        Self {
            sub,
            estimates: Vec::new(),
        }
    }

    /// Takes what has arrived (evidence estimates only, not heartbeats).
    pub fn collect(&mut self) {
        if let Some(sub) = &self.sub {
            while let Ok(Some(e)) = sub.receive() {
                if e.evidence_kind != 0 {
                    self.estimates.push(e);
                }
            }
        }
    }

    /// Waits up to `settle` for the filter's last estimates, prints every
    /// difference and a verdict line; whether they were identical.
    /// Only the recording's first task is compared (`replay::first_task_len`:
    /// a new task begins on the poses, which the evidence does not carry).
    pub fn report(mut self, recording: &Recording, tolerance: f64, settle: Duration) -> bool {
        let mut recorded = replay::evidence_estimates(recording);
        let settle_until = Instant::now() + settle;
        while Instant::now() < settle_until && self.estimates.len() < recorded.len() {
            std::thread::sleep(Duration::from_millis(20));
            self.collect();
        }
        let first_task = replay::first_task_len(&recorded);
        if first_task < recorded.len() {
            println!(
                "the recording's next task begins at estimate {} (the robot settled at its goal, seen on the poses): the {} estimates of its first task are compared",
                first_task + 1,
                first_task
            );
            recorded.truncate(first_task);
            self.estimates.truncate(first_task);
        }
        let differences = replay::compare(&recorded, &self.estimates, tolerance);
        for d in &differences {
            println!(
                "estimate {} (recorded step {}): {}",
                d.index + 1,
                d.step,
                d.what
            );
        }
        println!(
            "compared {} recorded evidence estimates with {} recomputed: {}",
            recorded.len(),
            self.estimates.len(),
            if differences.is_empty() {
                "identical".to_string()
            } else {
                format!("{} differ", differences.len())
            }
        );
        differences.is_empty()
    }
}
