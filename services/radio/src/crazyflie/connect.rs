//! Opening a Crazyflie: a [`Connector`] makes the link (radio, USB, UDP or
//! the fake), then crazyflie-lib's `connect_from_link` runs its handshake.
//! Both happen inside a task of their own, so a panic in the USB stack
//! (crazyradio and rusb panic on machines without USB) becomes "no radio".

use super::meter::{metered, Meter};
use super::udp::UdpConnection;
use async_trait::async_trait;
use crazyflie_lib::{Crazyflie, NoTocCache};
use crazyflie_link::{Connection, LinkContext};
use std::sync::Arc;
use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    #[error("no radio: {0}")]
    NoRadio(String),
    /// rusb's global context is poisoned for good: retrying in this process is futile.
    #[error("no radio: {0} (the USB stack panicked; it cannot be opened again in this process: restart hint-radio once USB works)")]
    UsbPanicked(String),
    #[error("could not open the link: {0}")]
    Open(String),
    #[error("the Crazyflie did not complete the connect handshake: {0}")]
    Handshake(String),
    #[error("no answer within {0:?} (is the Crazyflie on, in range, on this channel?)")]
    Timeout(Duration),
}

/// Makes a fresh link to one Crazyflie, each time it is asked.
#[async_trait]
pub trait Connector: Send + Sync {
    /// The URI, for logs.
    fn describe(&self) -> String;
    async fn open(&self) -> Result<Connection, ConnectError>;
}

/// A link by URI: `radio://…` and `usb://…` through crazyflie-link, `udp://host:port` our own.
pub struct UriConnector {
    uri: String,
    /// Keeps the Crazyradio open across reconnects (made on first use).
    context: tokio::sync::Mutex<Option<Arc<LinkContext>>>,
}

impl UriConnector {
    pub fn new(uri: &str) -> Self {
        super::usb_panics::install();
        Self {
            uri: uri.to_string(),
            context: tokio::sync::Mutex::new(None),
        }
    }
}

#[async_trait]
impl Connector for UriConnector {
    fn describe(&self) -> String {
        self.uri.clone()
    }

    async fn open(&self) -> Result<Connection, ConnectError> {
        if let Some(host_port) = self.uri.strip_prefix("udp://") {
            let link = UdpConnection::open(host_port)
                .await
                .map_err(|e| ConnectError::Open(format!("{}: {e}", self.uri)))?;
            return Ok(Connection::new(Box::new(link)));
        }
        let context = self
            .context
            .lock()
            .await
            .get_or_insert_with(|| Arc::new(LinkContext::new()))
            .clone();
        let uri = self.uri.clone();
        super::usb_panics::take_first_cause();
        let opened = tokio::spawn(async move { context.open_link(&uri).await }).await;
        let usb_panic = super::usb_panics::take_first_cause();
        match opened {
            Ok(Ok(link)) => Ok(link),
            Ok(Err(
                crazyflie_link::Error::InvalidUri | crazyflie_link::Error::InvalidUriScheme,
            )) => Err(ConnectError::Open(format!(
                "{}: not a valid link URI",
                self.uri
            ))),
            // A USB-stack thread panicked and the open saw only its channel close.
            Ok(Err(_)) if usb_panic.is_some() => Err(ConnectError::UsbPanicked(format!(
                "{}: {}",
                self.uri,
                usb_panic.unwrap_or_default()
            ))),
            // The dongle or USB itself failed: no radio to talk through.
            Ok(Err(
                e @ (crazyflie_link::Error::CrazyradioError(_)
                | crazyflie_link::Error::USBSubsystemError(_)),
            )) => Err(ConnectError::NoRadio(format!("{}: {e}", self.uri))),
            // A radio, but no Crazyflie answering on that channel and address.
            Ok(Err(e)) => Err(ConnectError::Open(format!("{}: {e}", self.uri))),
            Err(join) => {
                *self.context.lock().await = None;
                let cause = usb_panic.unwrap_or_else(|| panic_message(join));
                Err(ConnectError::UsbPanicked(format!("{}: {cause}", self.uri)))
            }
        }
    }
}

fn panic_message(join: tokio::task::JoinError) -> String {
    if !join.is_panic() {
        return "cancelled".into();
    }
    let payload = join.into_panic();
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

/// Opens the link and connects, in a task of its own, within `timeout`.
/// The meter counts what the connection sends from then on.
pub async fn connect(
    connector: Arc<dyn Connector>,
    timeout: Duration,
) -> Result<(Crazyflie, Meter), ConnectError> {
    let attempt = tokio::spawn(async move {
        let (link, meter) = metered(connector.open().await?);
        let cf = Crazyflie::connect_from_link(link, NoTocCache)
            .await
            .map_err(|e| ConnectError::Handshake(e.to_string()))?;
        Ok((cf, meter))
    });
    let abort = attempt.abort_handle();
    match tokio::time::timeout(timeout, attempt).await {
        Ok(Ok(result)) => result,
        // crazyflie-lib indexes the answers it gets: a malformed one panics.
        Ok(Err(join)) => Err(ConnectError::Handshake(format!(
            "crazyflie-lib panicked on the answer ({})",
            panic_message(join)
        ))),
        Err(_) => {
            abort.abort();
            Err(ConnectError::Timeout(timeout))
        }
    }
}
