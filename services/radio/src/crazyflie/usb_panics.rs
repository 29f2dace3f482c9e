//! crazyradio and rusb panic where there is no USB ("Can't init Global usb
//! context"), and rusb's global context stays poisoned for the rest of the
//! process. The link catches those panics in its task; this hook keeps them
//! out of stderr (the link logs one clear line instead) and remembers the
//! first message, the real cause, for that line. Other panics go to the
//! previous hook untouched.

use std::sync::{Mutex, Once};

/// Crates whose panics are the USB stack's.
const USB_STACK: [&str; 4] = [
    "/rusb-",
    "/crazyradio-",
    "/crazyflie-link-",
    "/libusb1-sys-",
];

static INSTALL: Once = Once::new();
static CAUSES: Mutex<Vec<String>> = Mutex::new(Vec::new());

pub fn install() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_usb_stack = info
                .location()
                .is_some_and(|l| USB_STACK.iter().any(|c| l.file().contains(c)));
            if !in_usb_stack {
                return previous(info);
            }
            let message = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into());
            tracing::debug!(%message, location = ?info.location(), "the USB stack panicked");
            let mut causes = CAUSES.lock().unwrap_or_else(|e| e.into_inner());
            if causes.len() < 8 {
                causes.push(message);
            }
        }));
    });
}

/// The first USB-stack panic message since the last call, if any.
pub fn take_first_cause() -> Option<String> {
    let mut causes = CAUSES.lock().unwrap_or_else(|e| e.into_inner());
    let first = causes.first().cloned();
    causes.clear();
    first
}
