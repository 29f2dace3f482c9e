//! HINT's message contract: every message that crosses a process boundary on
//! the hot path, the topic each travels on, and that topic's QoS.
//!
//! Every type is a fixed-size `#[repr(C)]` struct with no pointers, so iceoryx2
//! can hand it between processes in shared memory without copying. Each carries
//! a `#[type_name("hint.<Type>.v<N>")]`: iceoryx2 compares that name (plus size
//! and alignment) when a process opens a service, so two builds that disagree
//! on a layout fail to connect instead of misreading each other. Bump the
//! version in the name whenever a layout changes.
//!
//! Enumerations travel as `u8` codes, not Rust enums: a Rust enum with an
//! invalid bit pattern in shared memory is undefined behaviour, a `u8` is just
//! a value that `validate()` can refuse.
//!
//! [`graph`] says which process publishes and subscribes to which topic.

mod attention;
mod blimp;
mod clock;
mod error;
mod estimate;
mod estop;
pub mod graph;
mod header;
mod hint;
mod impulse;
mod message;
mod pose;
mod push;
mod qos;
mod question;
#[cfg(feature = "serde")]
mod serde_array;
mod setpoint;
mod text;
pub mod topics;
mod transcript;

pub use attention::{Attention, AttentionReason};
pub use blimp::{BlimpId, BlimpName, BLIMP_ENV, BLIMP_ID_CAPACITY, DEFAULT_BLIMP};
pub use clock::monotonic_ns;
pub use error::{CapacityError, InvalidMessage};
pub use estimate::{Estimate, EvidenceKind, Intent, MAX_GOALS};
pub use estop::{EStop, REASON_CAPACITY};
pub use header::Header;
pub use hint::{DirectionalHint, HintSource};
pub use impulse::Impulse;
pub use message::Message;
pub use pose::{Pose, MAX_POSITION_M, MAX_SPEED_M_S};
pub use push::{PushIncrement, PushPhase, PushSample, PushState, MAX_PUSH_SAMPLES};
pub use qos::{Scope, Topic, TopicQos};
pub use question::{Candidate, NamedGoal, Question, Spoken, SPOKEN_CAPACITY};
pub use setpoint::{Setpoint, SetpointMode, MAX_SETPOINT_SPEED_M_S};
pub use text::{FixedText, Label, LABEL_CAPACITY};
pub use transcript::{Transcript, TRANSCRIPT_CAPACITY};

/// Everything a service needs to derive `ZeroCopySend` on its own types, if it ever must.
pub use iceoryx2::prelude::ZeroCopySend;
