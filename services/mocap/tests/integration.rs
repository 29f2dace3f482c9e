//! hint-mocap's integration tests as one test binary: one build and one link
//! instead of one per file (each file is a module; nextest still runs
//! every test in a process of its own).

mod support;

mod bodies;
mod mutation;
mod natnet4;
mod real_packets;
mod replay_capture;
mod session;
