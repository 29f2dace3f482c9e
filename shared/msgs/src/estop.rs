//! The emergency stop that any process or a person can trigger.

use crate::message::impl_header_access;
use crate::{CapacityError, FixedText, Header, InvalidMessage, Label, Message};
use iceoryx2::prelude::ZeroCopySend;

/// Bytes of an e-stop's reason.
pub const REASON_CAPACITY: usize = 96;

/// Engage (or reset) the emergency stop.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.EStop.v1")]
pub struct EStop {
    pub header: Header,
    /// Who asked: "hint-monitor", "operator", "hint-radio estop".
    pub requester: Label,
    /// Why, for the log.
    pub reason: FixedText<REASON_CAPACITY>,
    /// 1: stop and refuse setpoints; 0: reset.
    pub engaged: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 7],
}

impl EStop {
    pub fn engage(requester: &str, reason: &str) -> Result<Self, CapacityError> {
        Self::make(true, requester, reason)
    }

    pub fn reset(requester: &str, reason: &str) -> Result<Self, CapacityError> {
        Self::make(false, requester, reason)
    }

    fn make(engaged: bool, requester: &str, reason: &str) -> Result<Self, CapacityError> {
        Ok(Self {
            header: Header::default(),
            requester: Label::new("e-stop requester", requester)?,
            reason: FixedText::new("e-stop reason", reason)?,
            engaged: engaged as u8,
            _reserved: [0; 7],
        })
    }

    pub fn is_engaged(&self) -> bool {
        self.engaged == 1
    }
}

impl Message for EStop {
    impl_header_access!("EStop");

    fn validate(&self) -> Result<(), InvalidMessage> {
        crate::error::flag("e-stop engaged flag", self.engaged)?;
        self.requester.validate()?;
        self.reason.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_overlong_reason_is_refused() {
        let long = "x".repeat(REASON_CAPACITY + 1);
        assert!(matches!(
            EStop::engage("operator", &long),
            Err(CapacityError::TextTooLong { .. })
        ));
        let e = EStop::engage("operator", "blimp near the wall").unwrap();
        assert!(e.is_engaged() && e.is_valid());
    }

    #[test]
    fn an_engaged_code_other_than_zero_or_one_is_invalid() {
        let mut e = EStop::reset("operator", "").unwrap();
        e.engaged = 2;
        assert!(!e.is_valid());
    }
}
