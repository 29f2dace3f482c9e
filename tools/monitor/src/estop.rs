//! The e-stop key: the same message `hint-radio estop` sends, from a
//! publisher the monitor keeps, so a radio that (re)starts while it is
//! engaged gets it from history (history lives in the publisher).
//!
//! Because that history outlives the press, a monitor that has pressed
//! follows every later change made by anyone else (republishing it), so
//! what a restarting radio finds in this publisher's history is never an
//! engage that someone has released since, nor a release overruled since.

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
    /// What this publisher's history holds: engaged or not; None before the first press.
    holds: Option<bool>,
}

impl EStopButton {
    pub fn open(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            publisher: bus.publisher(&topics::ESTOP)?,
            holds: None,
        })
    }

    /// Engages (or releases) the e-stop for every radio of the domain.
    pub fn press(&mut self, engage: bool) -> Result<(), EStopError> {
        let msg = if engage {
            EStop::engage(REQUESTER, "operator pressed e in hint-monitor")?
        } else {
            EStop::reset(REQUESTER, "operator pressed R in hint-monitor")?
        };
        self.publisher.publish(msg)?;
        self.holds = Some(engage);
        tracing::warn!(engage, "e-stop message sent");
        Ok(())
    }

    /// Keeps this publisher's history in step with the last e-stop message
    /// seen from anyone else (call with it on every tick). Returns whether it
    /// republished.
    pub fn follow(&mut self, seen: &EStop) -> Result<bool, EStopError> {
        let engaged = seen.is_engaged();
        let ours = seen.header.publisher_id == self.publisher.publisher_id();
        if ours || self.holds.is_none_or(|h| h == engaged) {
            return Ok(false);
        }
        let by = seen.requester.as_str().unwrap_or("another process");
        let why = format!("hint-monitor follows {by}");
        let msg = if engaged {
            EStop::engage(REQUESTER, &why)?
        } else {
            EStop::reset(REQUESTER, &why)?
        };
        self.publisher.publish(msg)?;
        self.holds = Some(engaged);
        tracing::info!(
            engaged,
            by,
            "e-stop changed elsewhere; the monitor's history follows"
        );
        Ok(true)
    }

    /// Hands the last e-stop message to radios that joined since (call on every tick).
    pub fn serve_late_joiners(&self) -> Result<bool, BusError> {
        self.publisher.serve_late_joiners()
    }
}
