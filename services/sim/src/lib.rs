//! `hint-sim` as a library: the simulated world as a service on the bus.
//!
//! Layout: [`cli`] the flags; [`config`] the `--config` file (the sim's parameters) and the
//! other flags' checks; [`world`] the blimps, their ports and the stepping,
//! a `hint_service::Service` whose tick is the mocap frame.

pub mod cli;
pub mod config;
pub mod world;
