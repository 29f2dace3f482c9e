//! `hint-latency`'s parts, as a library so `hint-monitor` shares the same
//! per-topic rates and the tests drive them without a bus:
//! [`hops`] (latency per hop from the headers), [`traffic`] (rate, jitter,
//! drops per publisher), [`budget`] (limits a lab gates on), [`report`]
//! (table, JSON, CSV), [`overhead`] (what watching costs), [`inject`]
//! (typed hints of its own, for the hint hops on a lab where nobody speaks).

pub mod budget;
pub mod histogram;
pub mod hops;
pub mod inject;
pub mod overhead;
pub mod report;
pub mod traffic;
pub mod watch;

pub use hops::Hop;
pub use watch::{LabWatch, Seen};
