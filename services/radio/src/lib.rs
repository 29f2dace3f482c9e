//! `hint-radio` as a library: the control law, the loop that runs it, the
//! links it drives, and the fake Crazyflie its tests (and a
//! software-in-the-loop bench) talk to.
//!
//! Layout: [`control`] the `[control]` config; [`command`] the pure
//! decision (watchdog, yield, LDS law); [`inputs`] the bus topics it reads;
//! [`service`] the event loop; [`link`] where commands go; [`crazyflie`]
//! the Crazyflie link (the default feature `crazyflie`; a sim-only build
//! leaves it and its tokio out), [`crazyflie_config`] its config table;
//! [`estop_latch`] the e-stop kept across restarts.

pub mod command;
pub mod config;
pub mod control;
#[cfg(feature = "crazyflie")]
pub mod crazyflie;
pub mod crazyflie_config;
pub mod estop_latch;
pub mod inputs;
pub mod link;
pub mod service;
