//! Where the radio's commands go. Every link sits behind one trait; the
//! binary picks one by config (`link = "sim" | "crazyflie"`).

use crate::command::Command;
use hint_msgs::Pose;

/// A connection to the blimp. Every call returns at once: a link that talks
/// to hardware does so on its own thread, so the loop never blocks.
pub trait SetpointLink {
    /// A short name for logs.
    fn name(&self) -> &'static str;
    /// The newest command (a coasting command has no velocity); called on
    /// every decision, so a link keeps its own rate (the newest wins).
    fn send(&mut self, command: &Command) -> anyhow::Result<()>;
    /// A new tracked mocap pose, for a link whose robot estimates its own
    /// state from it (called at the mocap rate).
    fn forward_pose(&mut self, _pose: &Pose) -> anyhow::Result<()> {
        Ok(())
    }
    /// The e-stop was engaged (stop the blimp, refuse setpoints) or released.
    fn estop(&mut self, engaged: bool) -> anyhow::Result<()>;
    /// Stop the blimp for good and close the link (the service is leaving).
    fn shutdown(&mut self) -> anyhow::Result<()>;
}

/// The simulated lab: `hint-sim` consumes the setpoint topic the radio
/// publishes on every decision anyway, so there is nothing else to send.
pub struct SimLink;

impl SetpointLink for SimLink {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn send(&mut self, _command: &Command) -> anyhow::Result<()> {
        Ok(())
    }

    fn estop(&mut self, _engaged: bool) -> anyhow::Result<()> {
        Ok(())
    }

    fn shutdown(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// The link `config` asks for (its checks passed: a `crazyflie` link in a
/// build without the feature was refused by name there).
pub fn open(config: &crate::config::RadioConfig) -> anyhow::Result<Box<dyn SetpointLink>> {
    use crate::config::LinkKind;
    match config.link {
        LinkKind::Sim => Ok(Box::new(SimLink)),
        #[cfg(feature = "crazyflie")]
        LinkKind::Crazyflie => Ok(Box::new(crate::crazyflie::CrazyflieLink::start(
            config.crazyflie(),
            config.control.rate_hz,
        )?)),
        #[cfg(not(feature = "crazyflie"))]
        LinkKind::Crazyflie => Err(crate::config::RadioConfigError::BuiltWithoutCrazyflie(
            config.crazyflie().uri.clone(),
        )
        .into()),
    }
}
