//! HINT's system tests (they start the real binaries) as one test binary:
//! each file is a module.

mod deploy_configs;
mod filter_live;
mod lab_faults;
mod lab_gesture;
mod lab_multi;
mod lab_trial;
mod replay_pipe;
