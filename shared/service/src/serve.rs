//! The service loop, and the harness that runs one turn of it in a test.

use crate::clock::{Clock, MockClock};
use hint_bus::iceoryx2::prelude::{WaitSet, WaitSetGuard};
use hint_bus::{Bus, BusError, Ipc, Wakes};
use std::time::Duration;
use tracing::info;

/// A service's ports: opened once on the bus; the loop waits on the
/// subscribers they attach. Kept apart from the service's state so the
/// WaitSet can hold them while the handlers change the state.
pub trait Ports {
    /// The inputs whose messages wake the loop; the others are read on each
    /// wake-up. None: the deadline alone paces it.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        Vec::new()
    }

    /// Make `waitset` wake on every one of [`Ports::wakers`] (keep the
    /// guards while waiting).
    fn attach<'w, 'a>(
        &'a self,
        waitset: &'w WaitSet<Ipc>,
    ) -> Result<Vec<WaitSetGuard<'w, 'a, Ipc>>, BusError> {
        let wakers = self.wakers().into_iter();
        wakers.map(|input| input.attach_to(waitset)).collect()
    }
}

/// A service: its handlers, each given the time, so a test can drive it
/// with a [`MockClock`].
pub trait Service {
    type Ports: Ports;

    /// When the loop must wake without input, ns on the service's clock
    /// (the heartbeat: a state republished, a watchdog decision).
    fn deadline_ns(&self) -> u64;

    /// Drain the wake-up notifications of `ports` before their samples are
    /// read: by default every waker's (a WaitSet keeps waking on unread
    /// ones). A service that acts on a publisher's death, which is reported
    /// here, overrides it (the radio's watchdog).
    fn take_events(&mut self, ports: &Self::Ports) -> Result<(), BusError> {
        for input in ports.wakers() {
            input.take_events()?;
        }
        Ok(())
    }

    /// Handle every waiting message at `now_ns`, one handler per input.
    /// Called on every wake-up, also when the deadline woke the loop.
    fn on_wake(&mut self, ports: &Self::Ports, now_ns: u64) -> anyhow::Result<()>;

    /// When the next input is expected (ns on the service's clock, from and
    /// until): inside it the loop polls its inputs instead of sleeping, so
    /// that input is handled without a wake-up's latency (tens to hundreds of
    /// µs on an idle core). None (the default): the loop only sleeps.
    fn poll_window_ns(&self) -> Option<(u64, u64)> {
        None
    }

    /// Called after `on_wake` once `deadline_ns` has passed.
    fn on_tick(&mut self, _ports: &Self::Ports, _now_ns: u64) -> anyhow::Result<()> {
        Ok(())
    }

    /// SIGTERM or SIGINT: the last words before the ports close.
    fn on_stop(&mut self, _ports: &Self::Ports) -> anyhow::Result<()> {
        Ok(())
    }
}

/// One turn after a wake-up: the inputs, then the tick if it is due.
pub fn turn<S: Service>(service: &mut S, ports: &S::Ports, now_ns: u64) -> anyhow::Result<()> {
    service.on_wake(ports, now_ns)?;
    if now_ns >= service.deadline_ns() {
        service.on_tick(ports, now_ns)?;
    }
    Ok(())
}

/// Run `service` until SIGTERM or SIGINT: wait on its inputs until one
/// arrives or its deadline passes, take a [`turn`], clean up after dead
/// nodes (`Bus::maintain`); then `on_stop`. A handler's error ends it (the
/// supervisor restarts the process).
pub fn serve<S: Service>(
    bus: &Bus,
    ports: &S::Ports,
    service: &mut S,
    clock: &dyn Clock,
) -> anyhow::Result<()> {
    let waitset = bus.waitset()?;
    let guards = ports.attach(&waitset)?;
    loop {
        let wait = Duration::from_nanos(wait_ns(service, clock.now_ns()));
        let go_on = if guards.is_empty() {
            // Nothing to wake on (a bridge whose every stream comes in): a
            // WaitSet without attachments refuses to wait, so sleep to the
            // deadline; the node's wait still ends on SIGTERM.
            let slept = bus.node().wait(wait).is_ok();
            slept && service.take_events(ports).map(|()| true)?
        } else {
            hint_bus::serve_once(&waitset, wait, || service.take_events(ports))?
        };
        if !go_on || bus.stop_requested() {
            break;
        }
        turn(service, ports, clock.now_ns())?;
        bus.maintain();
    }
    info!(node = bus.node().name().as_str(), "stopping");
    service.on_stop(ports)
}

/// How long the loop may sleep at `now_ns`: to the deadline, or to the poll
/// window's start, or not at all inside the window (each turn then looks at
/// the inputs and goes round again).
pub fn wait_ns<S: Service>(service: &S, now_ns: u64) -> u64 {
    let to_deadline = service.deadline_ns().saturating_sub(now_ns);
    match service.poll_window_ns() {
        Some((from, until)) if now_ns < until => to_deadline.min(from.saturating_sub(now_ns)),
        _ => to_deadline,
    }
}

/// A service run in-process by a test: a [`turn`] whenever the test says,
/// on a clock the test moves. The bus is the test's (a private domain), so
/// the test publishes the inputs and reads the outputs on it.
pub struct Harness<S: Service> {
    pub service: S,
    pub ports: S::Ports,
    pub clock: MockClock,
}

impl<S: Service> Harness<S> {
    pub fn new(service: S, ports: S::Ports, clock: MockClock) -> Self {
        Self {
            service,
            ports,
            clock,
        }
    }

    /// Move the clock by `by`, then take a turn as the loop would on
    /// waking: the notifications, the messages waiting, the tick if due.
    pub fn step(&mut self, by: Duration) -> anyhow::Result<()> {
        self.clock.advance(by);
        self.service.take_events(&self.ports)?;
        turn(&mut self.service, &self.ports, self.clock.now_ns())
    }
}
