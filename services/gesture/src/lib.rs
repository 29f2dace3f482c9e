//! hint-gesture's library: capture, the MediaPipe hand pipeline, the
//! gesture classifier, calibration and the hold rule. The binary
//! (`main.rs`) wires them to the bus.

pub mod calibration;
pub mod capture;
pub mod classify;
pub mod config;
pub mod crop;
pub mod debug;
pub mod hands;
pub mod hold;
pub mod models;
pub mod net;
pub mod palm;
pub mod service;
pub mod sight;
