//! Republishing a recording on a domain, with its timing, and comparing the
//! estimates a live filter recomputes with the recorded ones.

use crate::channels::hint_topic;
use crate::file::{RecordedMessage, Recording};
use hint_bus::{Bus, BusError, TopicPublisher};
use hint_msgs::topics::{visit_all, TopicVisitor};
use hint_msgs::{monotonic_ns, Estimate, Message, Topic};
use hint_observe::json;
use serde_json::Value;
use std::collections::HashMap;
use std::time::{Duration, Instant};
use tracing::warn;

/// How fast: the recorded timing scaled by `rate`, or none at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    Rate(f64),
    AsFastAsPossible,
}

/// The topics `--compare` replays by default: the filter's evidence and
/// what produces it, not its output. Cues as the filter took them, routed
/// (the raw `hint/cue/direction` would need a router, and with one running
/// would arrive twice).
pub const EVIDENCE_TOPICS: [&str; 4] = [
    hint_msgs::topics::POSE.name,
    hint_msgs::topics::PUSH_INCREMENT.name,
    hint_msgs::topics::PUSH_STATE.name,
    hint_msgs::topics::ROUTED_HINT.name,
];

trait ReplayPort {
    /// Decodes, re-times and publishes one recorded message; false if it was refused.
    fn publish_json(&self, value: &Value) -> bool;
    fn subscriber_count(&self) -> usize;
}

impl<T: Message> ReplayPort for TopicPublisher<T> {
    fn publish_json(&self, value: &Value) -> bool {
        let mut msg: T = match json::from_json(value) {
            Ok(m) => m,
            Err(e) => {
                warn!(topic = self.topic(), %e, "skipped a recorded message that does not decode");
                return false;
            }
        };
        // The bus stamps seq, stamp and publisher anew; the origin stamp moves
        // by as much as the message did, so every age stays as recorded.
        let header = *msg.header();
        if header.source_stamp_ns != 0 {
            let shift = monotonic_ns().saturating_sub(header.stamp_ns);
            msg.header_mut().source_stamp_ns = header.source_stamp_ns.saturating_add(shift);
            if T::IS_SOURCE {
                msg.header_mut().source_stamp_ns = 0;
            }
        }
        match self.publish(msg) {
            Ok(_) => true,
            Err(e) => {
                warn!(topic = self.topic(), %e, "skipped a recorded message the bus refused");
                false
            }
        }
    }

    fn subscriber_count(&self) -> usize {
        TopicPublisher::subscriber_count(self)
    }
}

/// A publisher per replayed topic.
pub struct Replayer {
    ports: HashMap<&'static str, Box<dyn ReplayPort>>,
}

/// What a replay did.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct ReplayReport {
    pub published: u64,
    pub refused: u64,
    pub per_topic: std::collections::BTreeMap<String, u64>,
}

impl Replayer {
    /// Opens a publisher on every topic `select` accepts.
    pub fn open(bus: &Bus, select: impl Fn(&str) -> bool) -> Result<Self, BusError> {
        struct Open<'b, F> {
            bus: &'b Bus,
            select: F,
            ports: HashMap<&'static str, Box<dyn ReplayPort>>,
            error: Option<BusError>,
        }
        impl<F: Fn(&str) -> bool> TopicVisitor for Open<'_, F> {
            fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
                if self.error.is_some() || !(self.select)(topic.name) {
                    return;
                }
                match self.bus.publisher(topic) {
                    Ok(p) => {
                        self.ports.insert(topic.name, Box::new(p));
                    }
                    Err(e) => self.error = Some(e),
                }
            }
        }
        let mut open = Open {
            bus,
            select,
            ports: HashMap::new(),
            error: None,
        };
        visit_all(&mut open);
        match open.error {
            Some(e) => Err(e),
            None => Ok(Self { ports: open.ports }),
        }
    }

    /// Waits until every replayed topic has a subscriber, or `timeout`;
    /// returns the topics still without one.
    pub fn wait_for_subscribers(&self, bus: &Bus, timeout: Duration) -> Vec<&'static str> {
        let start = Instant::now();
        loop {
            let mut missing: Vec<&'static str> = self
                .ports
                .iter()
                .filter(|(_, p)| p.subscriber_count() == 0)
                .map(|(t, _)| *t)
                .collect();
            missing.sort();
            if missing.is_empty() || start.elapsed() >= timeout || bus.stop_requested() {
                return missing;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Publishes the recording's messages on the replayed topics, in order,
    /// paced by their log times. `between` runs after each message (the
    /// compare mode's estimate collection). Stops on SIGINT/SIGTERM.
    pub fn run(
        &self,
        bus: &Bus,
        recording: &Recording,
        pace: Pace,
        mut between: impl FnMut(),
    ) -> ReplayReport {
        let mut report = ReplayReport::default();
        let messages: Vec<&RecordedMessage> = recording
            .messages
            .iter()
            .filter(|m| self.ports.contains_key(hint_topic(&m.topic)))
            .collect();
        let Some(first) = messages.first().map(|m| m.log_time) else {
            return report;
        };
        let start = Instant::now();
        for m in messages {
            if let Pace::Rate(rate) = pace {
                let due =
                    Duration::from_nanos(((m.log_time.saturating_sub(first)) as f64 / rate) as u64);
                loop {
                    let now = start.elapsed();
                    if now >= due || bus.stop_requested() {
                        break;
                    }
                    // Sleep in short steps so a stop request is seen.
                    std::thread::sleep((due - now).min(Duration::from_millis(50)));
                    between();
                }
            }
            if bus.stop_requested() {
                break;
            }
            let ok = match serde_json::from_slice::<Value>(&m.data) {
                Ok(value) => self.ports[hint_topic(&m.topic)].publish_json(&value),
                Err(e) => {
                    warn!(topic = %m.topic, %e, "skipped a recorded message that is not JSON");
                    false
                }
            };
            if ok {
                report.published += 1;
                *report
                    .per_topic
                    .entry(hint_topic(&m.topic).to_string())
                    .or_default() += 1;
            } else {
                report.refused += 1;
            }
            between();
            bus.maintain();
        }
        report
    }
}

/// The recorded estimates that followed evidence (heartbeats repeat them), in order.
pub fn evidence_estimates(recording: &Recording) -> Vec<Estimate> {
    recording
        .messages
        .iter()
        .filter(|m| hint_topic(&m.topic) == hint_msgs::topics::ESTIMATE.name)
        .filter_map(|m| serde_json::from_slice::<Value>(&m.data).ok())
        .filter_map(|v| json::from_json::<Estimate>(&v).ok())
        .filter(|e| e.evidence_kind != 0)
        .collect()
}

/// How many of `recorded` belong to its first task. The filter begins a new
/// task (the goals back to the prior) when the robot has settled at its
/// goal, which it sees on the poses; a replay of the evidence alone does not
/// carry them, so estimates after a task boundary cannot be recomputed.
pub fn first_task_len(recorded: &[Estimate]) -> usize {
    let first = recorded.first().map(|e| e.task);
    recorded
        .iter()
        .position(|e| Some(e.task) != first)
        .unwrap_or(recorded.len())
}

/// Where two estimates of the same evidence step differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub index: usize,
    pub step: u64,
    pub what: String,
}

/// Compares the k-th recorded evidence estimate with the k-th recomputed
/// one: committed goal, commitment count, posterior (max |Δ| over goals)
/// and the committed LDS (ϑ₁, ϑ₂, r), each within `tolerance`.
pub fn compare(recorded: &[Estimate], recomputed: &[Estimate], tolerance: f64) -> Vec<Difference> {
    let mut out = Vec::new();
    if recorded.len() != recomputed.len() {
        out.push(Difference {
            index: recorded.len().min(recomputed.len()),
            step: 0,
            what: format!(
                "{} estimates recorded, {} recomputed",
                recorded.len(),
                recomputed.len()
            ),
        });
    }
    for (index, (a, b)) in recorded.iter().zip(recomputed).enumerate() {
        let mut what = Vec::new();
        if a.committed.goal != b.committed.goal {
            what.push(format!(
                "committed goal {} → {}",
                a.committed.goal, b.committed.goal
            ));
        }
        let dp = a
            .posterior()
            .iter()
            .zip(b.posterior())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        if dp > tolerance || a.goal_count != b.goal_count {
            what.push(format!(
                "posterior {:?} → {:?} (max |Δ| {dp:.4})",
                rounded(a.posterior()),
                rounded(b.posterior())
            ));
        }
        for (name, x, y) in [
            ("theta1", a.committed.theta1, b.committed.theta1),
            ("theta2", a.committed.theta2, b.committed.theta2),
            ("r", a.committed.r, b.committed.r),
        ] {
            if (x - y).abs() > tolerance {
                what.push(format!("{name} {x:.4} → {y:.4}"));
            }
        }
        if !what.is_empty() {
            out.push(Difference {
                index,
                step: a.step,
                what: what.join("; "),
            });
        }
    }
    out
}

fn rounded(p: &[f64]) -> Vec<f64> {
    p.iter().map(|x| (x * 1000.0).round() / 1000.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_msgs::{EvidenceKind, Intent};

    fn estimate(goal: u32, posterior: &[f64]) -> Estimate {
        let i = Intent::new(goal, [1.0, 0.0], [-1.0, 0.0, 0.0, -0.5], 0.2, 1.7, 0.5);
        Estimate::new(1, i, i, 0.0, posterior, EvidenceKind::Push, 5).unwrap()
    }

    #[test]
    fn equal_estimates_do_not_differ_and_a_moved_goal_does() {
        let a = [estimate(0, &[0.6, 0.4]), estimate(1, &[0.3, 0.7])];
        assert!(compare(&a, &a, 1e-9).is_empty());
        let b = [estimate(0, &[0.6, 0.4]), estimate(0, &[0.5, 0.5])];
        let d = compare(&a, &b, 1e-3);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].index, 1);
        assert!(d[0].what.contains("committed goal 1 → 0"), "{}", d[0].what);
        assert!(d[0].what.contains("posterior"), "{}", d[0].what);
    }

    #[test]
    fn the_first_task_ends_where_the_task_number_changes() {
        let mut a = vec![estimate(0, &[0.6, 0.4]); 4];
        assert_eq!(first_task_len(&a), 4);
        a[2].task = 1;
        a[3].task = 1;
        assert_eq!(first_task_len(&a), 2);
        assert_eq!(first_task_len(&[]), 0);
    }

    #[test]
    fn a_missing_estimate_is_reported() {
        let a = [estimate(0, &[0.6, 0.4])];
        let d = compare(&a, &[], 1e-3);
        assert_eq!(d[0].what, "1 estimates recorded, 0 recomputed");
    }
}
