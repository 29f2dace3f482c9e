//! HINT's iceoryx2 plumbing: every service opens its topics through this crate.
//!
//! ```no_run
//! use hint_bus::{Bus, BusConfig};
//! use hint_msgs::{topics, Setpoint, SetpointMode};
//! use std::time::Duration;
//!
//! # fn main() -> Result<(), hint_bus::BusError> {
//! // Domain from HINT_DOMAIN, else the config's, else "lab".
//! let bus = Bus::open(&BusConfig::new("hint-radio", None))?;
//! let estimates = bus.subscriber(&topics::ESTIMATE)?;
//! let setpoints = bus.publisher(&topics::SETPOINT)?;
//! loop {
//!     // Blocks without spinning until a publisher notifies, or 20 ms pass.
//!     if estimates.wait(Duration::from_millis(20))?.publisher_died {
//!         // an upstream node was found dead: the watchdog's business
//!     }
//!     if let Some(estimate) = estimates.latest()? {
//!         let _ = estimate.committed;
//!     }
//!     setpoints.publish(Setpoint::stop(SetpointMode::Watchdog))?;
//!     bus.maintain(); // dead-node cleanup, at most once a second
//! #   break;
//! }
//! # Ok(())
//! # }
//! ```
//!
//! Several topics at once: attach each [`TopicSubscriber`] to a [`WaitSet`](iceoryx2::prelude::WaitSet)
//! made by [`Bus::waitset`], then on a wake call [`TopicSubscriber::take_events`]
//! *before* [`TopicSubscriber::receive`] (see there for why).

mod bus;
mod domain;
mod error;
mod events;
mod open;
mod publisher;
mod subscriber;
#[doc(hidden)]
pub mod testing;

pub use bus::{serve_once, Bus, NodeSummary, CLEANUP_PERIOD};
pub use domain::{stale_files, BusConfig, Domain, DEFAULT_DOMAIN, DOMAIN_ENV, ICEORYX2_CONFIG_ENV};
pub use error::BusError;
pub use events::TopicEvents;
pub use publisher::TopicPublisher;
pub use subscriber::{TopicSubscriber, Wakes};

/// The iceoryx2 service flavour HINT uses: inter-process, single-threaded ports.
pub type Ipc = iceoryx2::service::ipc::Service;

/// Re-exported so services need no direct iceoryx2 dependency for the common case.
pub use iceoryx2;
