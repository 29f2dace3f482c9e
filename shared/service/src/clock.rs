//! The time a service's handlers are given: the monotonic clock the message
//! headers are stamped with, or in tests a clock the test moves.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Nanoseconds on the clock of `hint_msgs::monotonic_ns` (what headers carry).
pub trait Clock {
    fn now_ns(&self) -> u64;
}

/// The real one.
#[derive(Debug, Clone, Copy, Default)]
pub struct SystemClock;

impl Clock for SystemClock {
    fn now_ns(&self) -> u64 {
        hint_msgs::monotonic_ns()
    }
}

/// A clock that moves only when a test says. What the test feeds the
/// service it stamps on this clock (`TopicPublisher::publish_stamped`), so
/// ages are exactly what the test set, whatever the machine's load. It
/// starts at the real monotonic time. Clones share the time.
#[derive(Debug, Clone)]
pub struct MockClock(Arc<AtomicU64>);

impl Default for MockClock {
    fn default() -> Self {
        Self(Arc::new(AtomicU64::new(hint_msgs::monotonic_ns())))
    }
}

impl MockClock {
    pub fn advance(&self, by: Duration) {
        self.0.fetch_add(by.as_nanos() as u64, Ordering::SeqCst);
    }
}

impl Clock for MockClock {
    fn now_ns(&self) -> u64 {
        self.0.load(Ordering::SeqCst)
    }
}
