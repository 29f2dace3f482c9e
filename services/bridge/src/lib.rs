//! `hint-bridge`: chosen HINT topics between this host's iceoryx2 domain
//! and Zenoh, both ways, as raw message bytes in a small envelope
//! (type name, size, format version), over mutual TLS with Zenoh's access
//! control. See `bridge` for how it runs, `envelope` for the wire format,
//! `cli` for the flags.

pub mod bridge;
pub mod cli;
pub mod config;
pub mod counters;
pub mod envelope;
pub mod outbound;
pub mod ports;
pub mod routes;
