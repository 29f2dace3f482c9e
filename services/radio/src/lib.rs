//! `hint-radio` as a library: the control law, the links it drives, and the
//! fake Crazyflie its tests (and a software-in-the-loop bench) talk to.

pub mod command;
pub mod config;
pub mod crazyflie;
pub mod estop_latch;
pub mod link;
