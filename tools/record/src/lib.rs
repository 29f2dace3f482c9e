//! hint-record and hint-replay: a lab's topics into MCAP and back.
//!
//! [`channels`] maps HINT topics to MCAP/Foxglove channels (shared with
//! `hint-foxglove`), [`file`] writes and reads the files, [`replay`]
//! republishes a file on a domain, [`csv`] exports it.

pub mod channels;
pub mod clock;
pub mod csv;
pub mod file;
pub mod metadata;
pub mod replay;
pub mod scene;
pub mod selection;
