//! `hint-mocap`: an OptiTrack NatNet client that publishes each tracked
//! body's pose on its blimp's `hint/<blimp>/mocap/pose` (`config::Body`).
//!
//! - [`natnet`]: the wire protocol, one module per message type.
//! - [`axes`], [`velocity`], [`tracker`]: frames to z-up poses with a velocity.
//! - [`session`]: the handshake and timers, without sockets; [`sockets`]: UDP.
//! - [`service`]: the session as a service (its own loop on the sockets'
//!   channel, handlers given the time); [`cli`]: the flags.
//! - [`throttle`]: counts of per-frame trouble, logged at most once a second.

pub mod axes;
pub mod cli;
pub mod config;
pub mod natnet;
pub mod rate;
pub mod service;
pub mod session;
pub mod sockets;
pub mod throttle;
pub mod tracker;
pub mod velocity;
