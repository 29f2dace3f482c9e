//! `hint-monitor`'s parts: [`state`] (what is known of the lab, from the
//! bus), [`view`] (the terminal screen, testable on ratatui's TestBackend),
//! [`snapshot`] (the scene as PNG or SVG), [`keys`] and [`estop`];
//! [`pushes`] (what happened to each push).

pub mod estop;
pub mod keys;
pub mod pushes;
pub mod snapshot;
pub mod state;
pub mod view;
