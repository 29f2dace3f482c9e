//! hint-monitor's integration tests as one test binary: one build and one link
//! instead of one per file (each file is a module; nextest still runs
//! every test in a process of its own).

mod estop_history;
mod lab;
