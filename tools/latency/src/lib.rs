//! `hint-latency`'s parts, as a library so `hint-monitor` shares the same
//! per-topic rates and the tests drive them without a bus:
//! [`hops`] (latency per hop from the headers), [`traffic`] (rate, jitter,
//! drops per publisher), [`budget`] (limits a lab gates on), [`report`]
//! (table, JSON, CSV), [`overhead`] (what watching costs).

pub mod budget;
pub mod histogram;
pub mod hops;
pub mod overhead;
pub mod report;
pub mod traffic;
pub mod watch;

pub use hops::Hop;
pub use watch::{LabWatch, Seen};
