//! Where the radio's commands go. Every link sits behind one trait; the
//! binary picks one by config.

use crate::command::Command;

/// A connection to the blimp.
pub trait SetpointLink {
    /// A short name for logs.
    fn name(&self) -> &'static str;
    /// Send this tick's command (a coasting command has no velocity).
    fn send(&mut self, command: &Command) -> anyhow::Result<()>;
    /// Stop the blimp for good (shutdown or e-stop).
    fn stop(&mut self) -> anyhow::Result<()>;
}

/// The simulated lab: `hint-sim` consumes the setpoint topic the radio
/// publishes on every tick anyway, so there is nothing else to send.
pub struct SimLink;

impl SetpointLink for SimLink {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn send(&mut self, _command: &Command) -> anyhow::Result<()> {
        Ok(())
    }

    fn stop(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}
