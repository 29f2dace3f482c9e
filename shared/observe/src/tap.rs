//! One subscriber on every topic, and one wait over all of them.

use crate::json::{self, JsonError};
use hint_bus::iceoryx2::prelude::{CallbackProgression, SynchronousMultiplexing};
use hint_bus::iceoryx2::waitset::WaitSetRunResult;
use hint_bus::{Bus, BusError, TopicSubscriber};
use hint_msgs::topics::{visit_all, TopicVisitor};
use hint_msgs::{monotonic_ns, Header, InvalidMessage, Message, Topic};
use serde_json::Value;
use std::any::Any;
use std::cell::Cell;
use std::fmt::Debug;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// A topic as a tool lists it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicInfo {
    /// `hint/<service>/<stream>`.
    pub name: &'static str,
    /// The message type's short name ("Pose").
    pub kind: &'static str,
}

impl TopicInfo {
    pub fn of<T: Message>(topic: &Topic<T>) -> Self {
        Self {
            name: topic.name,
            kind: T::KIND,
        }
    }
}

/// Any message, whatever its type: what a tool over all topics needs of it.
pub trait AnyMessage: Debug {
    fn header(&self) -> &Header;
    fn kind(&self) -> &'static str;
    fn to_json(&self) -> Result<Value, JsonError>;
    fn validate(&self) -> Result<(), InvalidMessage>;
    fn as_any(&self) -> &dyn Any;
}

impl<T: Message> AnyMessage for T {
    fn header(&self) -> &Header {
        Message::header(self)
    }
    fn kind(&self) -> &'static str {
        T::KIND
    }
    fn to_json(&self) -> Result<Value, JsonError> {
        json::to_json(self)
    }
    fn validate(&self) -> Result<(), InvalidMessage> {
        Message::validate(self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// One message as the tap received it.
#[derive(Debug)]
pub struct Observed {
    pub topic: &'static str,
    /// `monotonic_ns()` when it was taken from shared memory (the clock of the header stamps).
    pub received_ns: u64,
    /// Whether it passed its `validate()` (the tap hands out invalid ones too, flagged).
    pub valid: bool,
    pub message: Box<dyn AnyMessage>,
}

impl Observed {
    pub fn header(&self) -> &Header {
        self.message.header()
    }

    pub fn kind(&self) -> &'static str {
        self.message.kind()
    }

    /// The typed message, if it is a `T`.
    pub fn downcast<T: Message>(&self) -> Option<&T> {
        self.message.as_any().downcast_ref::<T>()
    }
}

/// What a tap has seen of one topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TapStats {
    pub topic: TopicInfo,
    pub received: u64,
    /// Sequence gaps per publisher: overwritten in a full buffer, or sent
    /// before this tap connected to that publisher.
    pub lost: u64,
    /// Received but failed `validate()`.
    pub invalid: u64,
}

trait Port: SynchronousMultiplexing + Debug {
    fn info(&self) -> TopicInfo;
    fn drain(&self, on_message: &mut dyn FnMut(Observed)) -> Result<(u64, u64), BusError>;
    fn lost(&self) -> u64;
    fn take_events(&self) -> Result<(), BusError>;
}

impl<T: Message> Port for TopicSubscriber<T> {
    fn info(&self) -> TopicInfo {
        TopicInfo {
            name: self.topic(),
            kind: T::KIND,
        }
    }

    fn drain(&self, on_message: &mut dyn FnMut(Observed)) -> Result<(u64, u64), BusError> {
        let (mut received, mut invalid) = (0, 0);
        while let Some(msg) = self.receive_unchecked()? {
            let received_ns = monotonic_ns();
            let valid = msg.header().stamp_ns != 0 && msg.validate().is_ok();
            received += 1;
            invalid += u64::from(!valid);
            on_message(Observed {
                topic: self.topic(),
                received_ns,
                valid,
                message: Box::new(msg),
            });
        }
        Ok((received, invalid))
    }

    fn lost(&self) -> u64 {
        TopicSubscriber::lost(self)
    }

    fn take_events(&self) -> Result<(), BusError> {
        TopicSubscriber::take_events(self).map(|_| ())
    }
}

/// A subscriber on every selected topic of a domain.
pub struct Tap {
    ports: Vec<Box<dyn Port>>,
    received: Vec<Cell<u64>>,
    invalid: Vec<Cell<u64>>,
}

impl Tap {
    /// Subscribes to every topic whose name `select` accepts.
    pub fn open(bus: &Bus, select: impl FnMut(&str) -> bool) -> Result<Self, BusError> {
        struct Open<'b, F> {
            bus: &'b Bus,
            select: F,
            ports: Vec<Box<dyn Port>>,
            error: Option<BusError>,
        }
        impl<F: FnMut(&str) -> bool> TopicVisitor for Open<'_, F> {
            fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
                if self.error.is_some() || !(self.select)(topic.name) {
                    return;
                }
                match self.bus.subscriber(topic) {
                    Ok(s) => self.ports.push(Box::new(s)),
                    Err(e) => self.error = Some(e),
                }
            }
        }
        let mut open = Open {
            bus,
            select,
            ports: Vec::new(),
            error: None,
        };
        visit_all(&mut open);
        if let Some(e) = open.error {
            return Err(e);
        }
        let n = open.ports.len();
        Ok(Self {
            ports: open.ports,
            received: (0..n).map(|_| Cell::new(0)).collect(),
            invalid: (0..n).map(|_| Cell::new(0)).collect(),
        })
    }

    pub fn topics(&self) -> Vec<TopicInfo> {
        self.ports.iter().map(|p| p.info()).collect()
    }

    /// Hands out every message waiting now, topic by topic; does not block.
    pub fn drain(&self, mut on_message: impl FnMut(Observed)) -> Result<u64, BusError> {
        let mut total = 0;
        for (i, port) in self.ports.iter().enumerate() {
            // Events first, then samples: a sample that lands in between still wakes the next wait.
            port.take_events()?;
            let (received, invalid) = port.drain(&mut on_message)?;
            self.received[i].set(self.received[i].get() + received);
            self.invalid[i].set(self.invalid[i].get() + invalid);
            total += received;
        }
        Ok(total)
    }

    /// Blocks until any topic has a message, then drains them all; calls
    /// `on_tick` at least every `tick` (and runs the bus's dead-node
    /// cleanup). Returns when `on_tick` breaks or on SIGINT/SIGTERM.
    pub fn run(
        &self,
        bus: &Bus,
        tick: Duration,
        mut on_message: impl FnMut(Observed),
        mut on_tick: impl FnMut(&Tap) -> ControlFlow<()>,
    ) -> Result<(), BusError> {
        let waitset = bus.waitset()?;
        let mut guards = Vec::with_capacity(self.ports.len());
        for port in &self.ports {
            let guard =
                waitset
                    .attach_notification(port.as_ref())
                    .map_err(|e| BusError::WaitSet {
                        cause: format!("attaching {}: {e:?}", port.info().name),
                    })?;
            guards.push(guard);
        }
        let mut last_tick = Instant::now();
        loop {
            let outcome =
                waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Stop, tick);
            match outcome {
                Ok(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => break,
                Ok(_) => {}
                Err(e) => {
                    return Err(BusError::WaitSet {
                        cause: format!("waiting: {e:?}"),
                    })
                }
            }
            self.drain(&mut on_message)?;
            if last_tick.elapsed() >= tick {
                last_tick = Instant::now();
                bus.maintain();
                if on_tick(self).is_break() {
                    break;
                }
            }
            if bus.stop_requested() {
                break;
            }
        }
        // The last messages that came with the stop.
        self.drain(&mut on_message)?;
        Ok(())
    }

    /// Per topic: received, lost (sequence gaps) and invalid so far.
    pub fn stats(&self) -> Vec<TapStats> {
        self.ports
            .iter()
            .enumerate()
            .map(|(i, p)| TapStats {
                topic: p.info(),
                received: self.received[i].get(),
                lost: p.lost(),
                invalid: self.invalid[i].get(),
            })
            .collect()
    }
}
