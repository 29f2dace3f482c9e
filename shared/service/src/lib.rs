//! The runtime every HINT service runs on. A service's `main` parses its
//! flags (with [`ServiceArgs`] flattened in), loads and validates its config
//! ([`ServiceArgs::config`]: before anything opens), opens the bus
//! ([`ServiceArgs::open_bus`]) and its ports, and hands them to [`serve`],
//! which owns the loop: wait on the inputs until one arrives or the
//! service's next deadline, handle, tick, `maintain`, stop on SIGTERM.
//!
//! The service itself is a [`Service`]: handlers that take the time as an
//! argument. So a test runs the same service in-process with a
//! [`MockClock`] it advances ([`Harness`]), on a private domain, without
//! sleeping.

mod args;
pub mod cadence;
mod clock;
mod serve;
pub mod testing;

pub use args::{ServiceArgs, ServiceConfig};
pub use cadence::Cadence;
pub use clock::{Clock, MockClock, SystemClock};
pub use serve::{serve, turn, wait_ns, Harness, Ports, Service};
