//! What can go wrong on the bus, with the topic and the iceoryx2 cause.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum BusError {
    #[error("HINT domain {domain:?} is invalid: {why}")]
    InvalidDomain { domain: String, why: &'static str },
    #[error("blimp id {blimp:?} is invalid: {cause}")]
    InvalidBlimp { blimp: String, cause: String },
    #[error("node name {name:?} is invalid for iceoryx2")]
    InvalidNodeName { name: String },
    #[error("reading the iceoryx2 config {path}: {cause}")]
    Config { path: String, cause: String },
    #[error("creating the iceoryx2 node {name:?} in domain {domain:?}: {cause}")]
    NodeCreation {
        name: String,
        domain: String,
        cause: String,
    },
    /// The lab's graph (`hint_msgs::graph`) does not list this port for
    /// this process: the code and the table have drifted apart.
    #[error("{node} may not {verb} {topic}: hint_msgs::graph does not list that port for it")]
    PortNotInGraph {
        node: String,
        verb: &'static str,
        topic: &'static str,
    },
    #[error("topic name {name:?} is not a valid iceoryx2 service name")]
    InvalidTopicName { name: String },
    /// A mismatch (another build's layout, a QoS the creator set differently)
    /// fails at once; transient states (a concurrent cleanup) only after
    /// `attempts` tries.
    #[error(
        "opening the {pattern} service of {topic} failed after {attempts} attempt(s): {cause}"
    )]
    OpenService {
        topic: &'static str,
        pattern: &'static str,
        attempts: u32,
        cause: String,
    },
    #[error("creating a {port} on {topic}: {cause}")]
    CreatePort {
        topic: &'static str,
        port: &'static str,
        cause: String,
    },
    #[error("refusing to publish an invalid {kind} on {topic}: {cause}")]
    InvalidOutgoing {
        topic: &'static str,
        kind: &'static str,
        cause: hint_msgs::InvalidMessage,
    },
    #[error("publishing on {topic}: {cause}")]
    Publish { topic: &'static str, cause: String },
    #[error("receiving on {topic}: {cause}")]
    Receive { topic: &'static str, cause: String },
    #[error("waiting on {topic}: {cause}")]
    Wait { topic: &'static str, cause: String },
    #[error("creating a WaitSet: {cause}")]
    WaitSet { cause: String },
}
