//! The e-stop key: the same message `hint-radio estop` sends, from a
//! publisher the monitor keeps, so a radio that (re)starts while it is
//! engaged gets it from history (history lives in the publisher).

use hint_bus::{Bus, BusError, TopicPublisher};
use hint_msgs::{topics, CapacityError, EStop};

#[derive(Debug, thiserror::Error)]
pub enum EStopError {
    #[error("e-stop message: {0}")]
    Message(#[from] CapacityError),
    #[error(transparent)]
    Bus(#[from] BusError),
}

pub const REQUESTER: &str = "hint-monitor";

pub struct EStopButton {
    publisher: TopicPublisher<EStop>,
}

impl EStopButton {
    pub fn open(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            publisher: bus.publisher(&topics::ESTOP)?,
        })
    }

    /// Engages (or releases) the e-stop for every radio of the domain.
    pub fn press(&self, engage: bool) -> Result<(), EStopError> {
        let msg = if engage {
            EStop::engage(REQUESTER, "operator pressed e in hint-monitor")?
        } else {
            EStop::reset(REQUESTER, "operator pressed R in hint-monitor")?
        };
        self.publisher.publish(msg)?;
        tracing::warn!(engage, "e-stop message sent");
        Ok(())
    }

    /// Hands the last e-stop message to radios that joined since (call on every tick).
    pub fn serve_late_joiners(&self) -> Result<bool, BusError> {
        self.publisher.serve_late_joiners()
    }
}
