//! The cue router's policy and its frame change, apart from the bus so both
//! are tested without processes.
//!
//! Policy (documented in the README, "Several blimps"):
//! 1. A cue that names a blimp ("two, go left") goes to that blimp, and
//!    that blimp now holds the person's attention.
//! 2. A push on a blimp gives it the person's attention.
//! 3. A cue that names no blimp goes to the blimp holding the attention.
//! 4. Before anyone has interacted with any blimp, an unaddressed cue in a
//!    lab of several blimps is dropped and logged (guessing would fly the
//!    wrong blimp); in a lab of one it goes to that one.
//! 5. A cue naming a blimp the roster does not list is dropped and logged,
//!    and the attention does not move.
//! 6. A restarted router carries on with the attention it had (its
//!    `--state` file); without one, or with one it cannot use, it starts
//!    with nobody.

pub mod config;
pub mod policy;
pub mod restamp;
pub mod router;
pub mod saved;
#[doc(hidden)]
pub mod testing;

pub use policy::{Policy, Unrouted};
pub use restamp::{for_blimp, Restamped};
