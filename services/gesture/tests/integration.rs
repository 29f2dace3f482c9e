//! hint-gesture's integration tests as one test binary: one build and one link
//! instead of one per file (each file is a module; nextest still runs
//! every test in a process of its own).

mod support;

mod dnn_matches_ort;
mod noise;
mod photos;
mod sweep;
mod two_hands;
mod video_service;
