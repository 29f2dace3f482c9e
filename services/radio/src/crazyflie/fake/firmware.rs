//! The Crazyflie firmware as HINT's radio sees it: it answers the connect
//! handshake crazyflie-lib does, decodes every uplink packet, and models the
//! commander watchdog (500 ms without a setpoint: level out; 2 s: motors cut
//! and locked until a reboot) and the emergency stop. Time is tokio's clock,
//! so tests on a paused clock are exact. The watchdog is evaluated lazily:
//! a transition is recorded at the moment it happened, whenever it is seen.

use super::decode::{decode, port, Uplink};
use crazyflie_link::Packet;
use std::time::Duration;
use tokio::time::Instant;

/// The firmware's commander watchdog (`COMMANDER_WDT_TIMEOUT_STABILIZE`).
pub const LEVEL_OUT_AFTER: Duration = Duration::from_millis(500);
/// `COMMANDER_WDT_TIMEOUT_SHUTDOWN`: motors cut, the supervisor locks.
pub const LOCK_AFTER: Duration = Duration::from_millis(2000);

/// The CRTP protocol version the fake reports (crazyflie-lib 0.8 accepts 12–13).
pub const PROTOCOL_VERSION: u8 = 12;

/// What the motors are doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlightState {
    /// Booted, no setpoint yet.
    Idle,
    /// Following a velocity setpoint (m/s, deg/s).
    Flying {
        velocity: [f32; 3],
        yawrate_deg_s: f32,
    },
    /// 500 ms without a setpoint: attitude levelled, thrust held.
    LevelOut,
    /// 2 s without a setpoint: motors cut and locked until a reboot.
    WatchdogLocked,
    /// Motors off on request: a stop setpoint, or the stream ended by
    /// notify-setpoint-stop once its grace time ran out. A new setpoint restarts.
    Stopped,
    /// The supervisor's emergency stop: locked until a reboot.
    EmergencyStopped,
}

impl FlightState {
    fn is_locked(self) -> bool {
        matches!(self, Self::WatchdogLocked | Self::EmergencyStopped)
    }
}

/// A packet exactly as it came over the link: CRTP header byte, then data.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct RawPacket {
    len: u8,
    bytes: [u8; 32],
}

impl RawPacket {
    fn of(packet: &Packet) -> Self {
        let mut bytes = [0u8; 32];
        let data = packet.get_data();
        let n = data.len().min(31);
        bytes[0] = packet.get_header();
        bytes[1..=n].copy_from_slice(&data[..n]);
        Self {
            len: n as u8 + 1,
            bytes,
        }
    }

    pub fn as_slice(&self) -> &[u8] {
        &self.bytes[..self.len as usize]
    }
}

impl std::fmt::Debug for RawPacket {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:02x?}", self.as_slice())
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// crazyflie-lib began its connect handshake (asked for the protocol version).
    Connected,
    /// A packet decoded; `accepted` is false for a setpoint a locked
    /// Crazyflie ignored.
    Received {
        uplink: Uplink,
        accepted: bool,
        raw: RawPacket,
    },
    /// The motors' state changed.
    State(FlightState),
}

/// One thing the fake saw, with its time since the fake booted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    pub at: Duration,
    pub event: Event,
}

impl Record {
    /// Whether this is the arrival of a packet of kind `uplink` (accepted or not).
    pub fn is_received(&self, uplink: Uplink) -> bool {
        matches!(self.event, Event::Received { uplink: u, .. } if u == uplink)
    }
}

/// The firmware's state and everything it recorded.
#[derive(Debug)]
pub struct Firmware {
    booted: Instant,
    state: FlightState,
    last_setpoint: Option<Instant>,
    /// notify-setpoint-stop: the stream ends (motors off) at this time.
    stream_ends: Option<Instant>,
    records: Vec<Record>,
}

/// The log and parameter TOCs: (group, name, type code) as the firmware
/// lists them. A few real names; HINT reads none of them.
const LOG_TOC: [(&str, &str, u8); 4] = [
    ("stateEstimate", "x", 7),
    ("stateEstimate", "y", 7),
    ("stateEstimate", "z", 7),
    ("pm", "vbat", 7),
];
const PARAM_TOC: [(&str, &str, u8); 3] = [
    ("stabilizer", "estimator", 0x08),
    ("commander", "enHighLevel", 0x08),
    ("locSrv", "extQuatStdDev", 0x06),
];
const TOC_ITEM: u8 = 2;
const TOC_INFO: u8 = 3;

impl Default for Firmware {
    fn default() -> Self {
        Self::boot()
    }
}

impl Firmware {
    pub fn boot() -> Self {
        Self {
            booted: Instant::now(),
            state: FlightState::Idle,
            last_setpoint: None,
            stream_ends: None,
            records: Vec::new(),
        }
    }

    pub fn state(&mut self) -> FlightState {
        self.advance(Instant::now());
        self.state
    }

    /// Everything recorded so far (watchdog transitions up to now included).
    pub fn records(&mut self) -> Vec<Record> {
        self.advance(Instant::now());
        self.records.clone()
    }

    fn record(&mut self, at: Instant, event: Event) {
        self.records.push(Record {
            at: at - self.booted,
            event,
        });
    }

    fn set_state(&mut self, at: Instant, state: FlightState) {
        if state != self.state {
            self.state = state;
            self.record(at, Event::State(state));
        }
    }

    /// Applies the watchdog and the notified stream end up to `now`.
    fn advance(&mut self, now: Instant) {
        if let Some(end) = self.stream_ends {
            if end <= now {
                self.stream_ends = None;
                if !self.state.is_locked() {
                    self.set_state(end, FlightState::Stopped);
                }
            }
        }
        let Some(last) = self.last_setpoint else {
            return;
        };
        if matches!(self.state, FlightState::Flying { .. }) && last + LEVEL_OUT_AFTER <= now {
            self.set_state(last + LEVEL_OUT_AFTER, FlightState::LevelOut);
        }
        if self.state == FlightState::LevelOut && last + LOCK_AFTER <= now {
            self.set_state(last + LOCK_AFTER, FlightState::WatchdogLocked);
        }
    }

    /// Handles one uplink packet; returns the firmware's answers.
    pub fn handle(&mut self, packet: &Packet) -> Vec<Packet> {
        let now = Instant::now();
        self.advance(now);
        let (p, ch, data) = (packet.get_port(), packet.get_channel(), packet.get_data());
        if let Some(answer) = handshake_answer(p, ch, data) {
            if (p, ch, data.as_slice()) == (port::PLATFORM, 1, &[0u8][..]) {
                self.record(now, Event::Connected);
            }
            return answer;
        }
        let uplink = decode(p, ch, data);
        // A locked Crazyflie ignores setpoints until it is rebooted.
        let accepted = !(self.state.is_locked() && uplink.is_setpoint());
        let raw = RawPacket::of(packet);
        self.record(
            now,
            Event::Received {
                uplink,
                accepted,
                raw,
            },
        );
        if accepted {
            self.apply(now, uplink);
        }
        Vec::new()
    }

    fn apply(&mut self, now: Instant, uplink: Uplink) {
        match uplink {
            Uplink::VelocityWorld {
                vx,
                vy,
                vz,
                yawrate_deg_s,
            } => {
                self.last_setpoint = Some(now);
                self.stream_ends = None;
                let velocity = [vx, vy, vz];
                self.set_state(
                    now,
                    FlightState::Flying {
                        velocity,
                        yawrate_deg_s,
                    },
                );
            }
            Uplink::StopSetpoint => {
                self.last_setpoint = None;
                self.set_state(now, FlightState::Stopped);
            }
            Uplink::NotifySetpointStop { remain_valid_ms } => {
                // The firmware backdates its last setpoint so the stream
                // times out after the grace time; no watchdog lock for it.
                self.last_setpoint = None;
                self.stream_ends = Some(now + Duration::from_millis(remain_valid_ms as u64));
                self.advance(now);
            }
            Uplink::EmergencyStop => {
                self.last_setpoint = None;
                self.stream_ends = None;
                self.set_state(now, FlightState::EmergencyStopped);
            }
            _ => {}
        }
    }

    /// A reboot: everything cleared but the records.
    pub fn reboot(&mut self) {
        let now = Instant::now();
        self.advance(now);
        self.last_setpoint = None;
        self.stream_ends = None;
        self.set_state(now, FlightState::Idle);
    }
}

/// What the firmware answers during crazyflie-lib's connect: the protocol
/// version, the log and param TOCs (info, then each item), the log reset,
/// the memory count; the link echo at any time. None: not handshake traffic.
fn handshake_answer(p: u8, ch: u8, data: &[u8]) -> Option<Vec<Packet>> {
    let one = |data: Vec<u8>| Some(vec![Packet::new(p, ch, data)]);
    match (p, ch, data) {
        (port::PLATFORM, 1, [0]) => one(vec![0, PROTOCOL_VERSION]),
        (port::PLATFORM, 1, [1]) => one([&[1u8][..], b"2025.02 (fake)"].concat()),
        (port::PLATFORM, 1, [2]) => one([&[2u8][..], b"Crazyflie 2.1 (fake)"].concat()),
        (port::LOG, 0, _) => toc_answer(p, data, &LOG_TOC),
        (port::PARAM, 0, _) => toc_answer(p, data, &PARAM_TOC),
        // Log reset: [command, block id, status 0].
        (port::LOG, 1, [5]) => one(vec![5, 0, 0]),
        // Parameter read: [id lo, id hi, status 0, value 0].
        (port::PARAM, 1, [lo, hi]) => one(vec![*lo, *hi, 0, 0, 0, 0, 0]),
        // Memory count: no memories.
        (port::MEMORY, 0, [1]) => one(vec![1, 0]),
        (port::LINK, 0, _) => one(data.to_vec()),
        // Null packets (port 15, channel 3) and the console need no answer.
        (port::LINK, 3, _) | (port::CONSOLE, _, _) => Some(Vec::new()),
        _ => None,
    }
}

fn toc_answer(p: u8, data: &[u8], toc: &[(&str, &str, u8)]) -> Option<Vec<Packet>> {
    let answer = match data {
        // TOC v2 info: [3, count u16, crc u32, max packets, max ops].
        [TOC_INFO] => {
            let crc = 0x4849_4e00u32 + p as u32 + toc.len() as u32;
            let mut d = vec![TOC_INFO];
            d.extend_from_slice(&(toc.len() as u16).to_le_bytes());
            d.extend_from_slice(&crc.to_le_bytes());
            d.extend_from_slice(&[16, 32]);
            d
        }
        // TOC v2 item: [2, id u16, type, group\0name\0].
        [TOC_ITEM, lo, hi] => {
            let id = u16::from_le_bytes([*lo, *hi]) as usize;
            let (group, name, kind) = toc.get(id)?;
            let mut d = vec![TOC_ITEM, *lo, *hi, *kind];
            for s in [group, name] {
                d.extend_from_slice(s.as_bytes());
                d.push(0);
            }
            d
        }
        _ => return Some(Vec::new()),
    };
    Some(vec![Packet::new(p, 0, answer)])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn velocity(vx: f32) -> Packet {
        let mut d = vec![8u8];
        for v in [vx, 0.0, 0.0, 0.0] {
            d.extend_from_slice(&v.to_le_bytes());
        }
        Packet::new(7, 0, d)
    }

    #[tokio::test(start_paused = true)]
    async fn the_watchdog_levels_out_at_500_ms_and_locks_at_2_s() {
        let mut fw = Firmware::boot();
        fw.handle(&velocity(0.3));
        tokio::time::sleep(Duration::from_millis(499)).await;
        assert!(matches!(fw.state(), FlightState::Flying { .. }));
        tokio::time::sleep(Duration::from_millis(1)).await;
        assert_eq!(fw.state(), FlightState::LevelOut);
        tokio::time::sleep(Duration::from_secs(5)).await;
        assert_eq!(fw.state(), FlightState::WatchdogLocked);
        let at: Vec<_> = fw
            .records()
            .iter()
            .filter(|r| matches!(r.event, Event::State(_)))
            .map(|r| r.at.as_millis())
            .collect();
        assert_eq!(at, [0, 500, 2000]);
        // Locked: a setpoint is recorded but ignored.
        fw.handle(&velocity(0.3));
        assert_eq!(fw.state(), FlightState::WatchdogLocked);
        assert!(matches!(
            fw.records().last().unwrap().event,
            Event::Received {
                accepted: false,
                ..
            }
        ));
    }

    #[tokio::test(start_paused = true)]
    async fn notify_stop_ends_the_stream_without_a_watchdog_lock() {
        let mut fw = Firmware::boot();
        fw.handle(&velocity(0.3));
        fw.handle(&Packet::new(7, 1, vec![0, 0, 0, 0, 0]));
        assert_eq!(fw.state(), FlightState::Stopped);
        tokio::time::sleep(Duration::from_secs(3)).await;
        assert_eq!(fw.state(), FlightState::Stopped);
    }
}
