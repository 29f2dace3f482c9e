//! Watching every HINT topic from a workstation tool.
//!
//! - [`Tap`]: one subscriber per topic (from [`hint_msgs::topics::visit_all`],
//!   so a new topic reaches every tool), a single blocking wait over all of
//!   them, and each message handed out as an [`Observed`] (topic, kind,
//!   header, receive time, the typed message behind [`AnyMessage`]), with the
//!   drops counted per topic.
//! - [`json`]: every message type as JSON and back, and a JSON Schema per
//!   type, for files and viewers (MCAP, Foxglove, CSV).
//!
//! Used by `hint-record`, `hint-replay` and `hint-foxglove` (tools/record,
//! tools/foxglove); `hint-latency` and `hint-monitor` may use it too. The API
//! is small on purpose: add, don't change.

pub mod json;
mod schema;
mod tap;

pub use schema::schema_from_example;
pub use tap::{AnyMessage, Observed, Tap, TapStats, TopicInfo};

/// Every topic's name, message kind and iceoryx2 type name, in
/// [`hint_msgs::topics::ALL_NAMES`] order.
pub fn all_topics() -> Vec<TopicInfo> {
    struct Collect(Vec<TopicInfo>);
    impl hint_msgs::topics::TopicVisitor for Collect {
        fn visit<T: hint_msgs::Message>(&mut self, topic: &'static hint_msgs::Topic<T>) {
            self.0.push(TopicInfo::of(topic));
        }
    }
    let mut c = Collect(Vec::new());
    hint_msgs::topics::visit_all(&mut c);
    c.0
}
