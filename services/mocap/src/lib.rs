//! `hint-mocap`: an OptiTrack NatNet client that publishes the tracked
//! body's pose on `hint/mocap/pose`.
//!
//! - [`natnet`]: the wire protocol, one module per message type.
//! - [`axes`], [`velocity`], [`tracker`]: frames to z-up poses with a velocity.
//! - [`session`]: the handshake and timers, without sockets; [`sockets`]: UDP.

pub mod axes;
pub mod config;
pub mod natnet;
pub mod rate;
pub mod session;
pub mod sockets;
pub mod tracker;
pub mod velocity;
