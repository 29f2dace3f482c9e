//! hint-gesture's library: capture, the MediaPipe hand pipeline, the
//! gesture classifier, calibration, the hold rule, and the loop that wires
//! them to the bus (`service`); the binary (`main.rs`) only starts it.

pub mod calibration;
pub mod capture;
pub mod classify;
pub mod cli;
pub mod config;
pub mod crop;
pub mod debug;
pub mod hands;
pub mod hints;
pub mod hold;
pub mod models;
pub mod net;
pub mod offline;
pub mod palm;
pub mod report;
pub mod service;
pub mod sight;
