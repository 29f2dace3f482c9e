//! hint-radio's integration tests as one test binary: one build and one link
//! instead of one per file (each file is a module; nextest still runs
//! every test in a process of its own).

mod support;

#[cfg(feature = "crazyflie")]
mod crazyflie_link;
mod estop_latch;
mod push_state;
#[cfg(feature = "crazyflie")]
mod radio_over_udp;
mod real_lab_configs;
