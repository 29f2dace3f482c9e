//! What every message type shares, so `hint-bus` can publish and check any of them.

use crate::{Header, InvalidMessage};
use core::fmt::Debug;
use iceoryx2::prelude::ZeroCopySend;

/// A hot-path message: fixed-size, shareable, with a header and a validity check.
pub trait Message: ZeroCopySend + Copy + Debug + 'static {
    /// Short name for logs ("Pose").
    const KIND: &'static str;

    /// This message starts a latency chain (a mocap sample): when the
    /// service leaves `source_stamp_ns` at 0, `hint-bus` sets it to the
    /// publish stamp, so every downstream message can carry it on.
    const IS_SOURCE: bool = false;

    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;

    /// Whether a receiver may act on this message: every float finite, every
    /// code known, every count within capacity, every value in its range.
    fn validate(&self) -> Result<(), InvalidMessage>;

    fn is_valid(&self) -> bool {
        self.validate().is_ok()
    }
}

macro_rules! impl_header_access {
    ($kind:literal) => {
        const KIND: &'static str = $kind;
        fn header(&self) -> &$crate::Header {
            &self.header
        }
        fn header_mut(&mut self) -> &mut $crate::Header {
            &mut self.header
        }
    };
}
pub(crate) use impl_header_access;

/// An enum a message carries as a `u8` code: its variants and codes are
/// written once, and `from_code` (which refuses an unknown code, naming
/// `$field`) follows from them.
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident as $field:literal {
            $($(#[$vmeta:meta])* $variant:ident = $code:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $code,)+
        }

        impl $name {
            pub fn from_code(code: u8) -> Result<Self, $crate::InvalidMessage> {
                match code {
                    $($code => Ok(Self::$variant),)+
                    code => Err($crate::InvalidMessage::UnknownCode { field: $field, code }),
                }
            }
        }
    };
}
pub(crate) use wire_enum;
