//! The header every message starts with.

use iceoryx2::prelude::ZeroCopySend;

/// Identity and timing of one message, for ordering, drop counting and latency
/// attribution per hop (`hint-latency` reads only headers: docs/decisions/latency-from-headers.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Header.v1")]
pub struct Header {
    /// Per-publisher sequence number, from 0, +1 per message: a gap is a drop.
    /// Set by `hint-bus` when it publishes.
    pub seq: u64,
    /// `monotonic_ns()` when the message was published. Set by `hint-bus`.
    pub stamp_ns: u64,
    /// `stamp_ns` of the mocap sample this message was computed from (itself,
    /// for a pose), so a setpoint's age can be traced back to the camera
    /// frame. 0 when no mocap sample is at the origin (a typed hint). Set by
    /// the service, which is the only one that knows the origin.
    pub source_stamp_ns: u64,
    /// Random per publisher instance: two publishers on one topic (two voice
    /// decoders during a swap, a restarted service) have separate sequences.
    /// Set by `hint-bus`.
    pub publisher_id: u64,
}

impl Header {
    /// A header that carries only the origin stamp; `hint-bus` fills the rest.
    pub fn from_source(source_stamp_ns: u64) -> Self {
        Self {
            source_stamp_ns,
            ..Self::default()
        }
    }

    /// Nanoseconds from the originating mocap sample to this message, if known.
    pub fn age_of_source_ns(&self) -> Option<u64> {
        (self.source_stamp_ns != 0).then(|| self.stamp_ns.saturating_sub(self.source_stamp_ns))
    }
}
