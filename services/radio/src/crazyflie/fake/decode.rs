//! What a packet means to the Crazyflie firmware: the exact layouts and
//! lengths its decoders accept (`crtp_commander_generic.c`,
//! `crtp_localization_service.c`, `supervisor.c`); anything else is
//! `Unknown` or `Malformed`, never a guess.

/// CRTP ports and channels the fake understands.
pub mod port {
    pub const CONSOLE: u8 = 0;
    pub const PARAM: u8 = 2;
    pub const MEMORY: u8 = 4;
    pub const LOG: u8 = 5;
    pub const LOCALIZATION: u8 = 6;
    pub const GENERIC_SETPOINT: u8 = 7;
    pub const SUPERVISOR: u8 = 9;
    pub const PLATFORM: u8 = 13;
    pub const LINK: u8 = 15;
}

/// Generic setpoint types (port 7, channel 0, first byte).
const TYPE_STOP: u8 = 0;
const TYPE_VELOCITY_WORLD: u8 = 8;
/// Meta commands (port 7, channel 1, first byte).
const META_NOTIFY_SETPOINT_STOP: u8 = 0;
/// Localization generic channel (port 6, channel 1) packet types.
const LOC_EMERGENCY_STOP: u8 = 3;
const LOC_EXT_POSE: u8 = 8;
/// Supervisor commands (port 9, channel 1).
const SUP_EMERGENCY_STOP: u8 = 0x03;

/// An uplink packet as the firmware reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Uplink {
    /// Type 8: `u8 type, f32 vx, vy, vz, yawrate` (m/s, deg/s), 17 bytes.
    VelocityWorld {
        vx: f32,
        vy: f32,
        vz: f32,
        yawrate_deg_s: f32,
    },
    /// Type 0: motors off.
    StopSetpoint,
    /// Another generic setpoint type (position, hover…), not one HINT sends.
    OtherSetpoint { kind: u8 },
    /// Meta command 0: `u8 type, u32 remain_valid_ms`, 5 bytes.
    NotifySetpointStop { remain_valid_ms: u32 },
    /// `u8 type, f32 x, y, z, qx, qy, qz, qw`, 29 bytes.
    ExternalPose { position: [f32; 3], quat: [f32; 4] },
    /// The supervisor's emergency stop (or the localization port's legacy one).
    EmergencyStop,
    /// A packet of a known kind with the wrong length.
    Malformed { port: u8, channel: u8, len: usize },
    /// Anything else (handshake traffic is answered before decoding).
    Unknown { port: u8, channel: u8 },
}

impl Uplink {
    /// What HINT sends to stop: a zero velocity setpoint…
    pub const ZERO_VELOCITY: Self = Self::VelocityWorld {
        vx: 0.0,
        vy: 0.0,
        vz: 0.0,
        yawrate_deg_s: 0.0,
    };
    /// …then notify-setpoint-stop with no grace time.
    pub const NOTIFY_STOP_NOW: Self = Self::NotifySetpointStop { remain_valid_ms: 0 };

    /// A motion command (what a locked Crazyflie ignores).
    pub fn is_setpoint(&self) -> bool {
        matches!(
            self,
            Self::VelocityWorld { .. } | Self::StopSetpoint | Self::OtherSetpoint { .. }
        )
    }
}

fn f32_at(d: &[u8], i: usize) -> f32 {
    f32::from_le_bytes([d[i], d[i + 1], d[i + 2], d[i + 3]])
}

/// Decodes one CRTP packet (port, channel, data without the header byte).
pub fn decode(port: u8, channel: u8, data: &[u8]) -> Uplink {
    let malformed = Uplink::Malformed {
        port,
        channel,
        len: data.len(),
    };
    match (port, channel, data.first().copied()) {
        (port::GENERIC_SETPOINT, 0, Some(TYPE_VELOCITY_WORLD)) => {
            if data.len() != 17 {
                return malformed;
            }
            Uplink::VelocityWorld {
                vx: f32_at(data, 1),
                vy: f32_at(data, 5),
                vz: f32_at(data, 9),
                yawrate_deg_s: f32_at(data, 13),
            }
        }
        (port::GENERIC_SETPOINT, 0, Some(TYPE_STOP)) if data.len() == 1 => Uplink::StopSetpoint,
        (port::GENERIC_SETPOINT, 0, Some(kind)) => Uplink::OtherSetpoint { kind },
        (port::GENERIC_SETPOINT, 1, Some(META_NOTIFY_SETPOINT_STOP)) => {
            if data.len() != 5 {
                return malformed;
            }
            Uplink::NotifySetpointStop {
                remain_valid_ms: u32::from_le_bytes([data[1], data[2], data[3], data[4]]),
            }
        }
        (port::LOCALIZATION, 1, Some(LOC_EXT_POSE)) => {
            if data.len() != 29 {
                return malformed;
            }
            Uplink::ExternalPose {
                position: [f32_at(data, 1), f32_at(data, 5), f32_at(data, 9)],
                quat: [
                    f32_at(data, 13),
                    f32_at(data, 17),
                    f32_at(data, 21),
                    f32_at(data, 25),
                ],
            }
        }
        (port::LOCALIZATION, 1, Some(LOC_EMERGENCY_STOP))
        | (port::SUPERVISOR, 1, Some(SUP_EMERGENCY_STOP)) => {
            if data.len() != 1 {
                return malformed;
            }
            Uplink::EmergencyStop
        }
        _ => Uplink::Unknown { port, channel },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_velocity_setpoint_must_have_its_exact_length() {
        let mut d = vec![8u8];
        for v in [0.5f32, -0.25, 0.0, 10.0] {
            d.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(
            decode(7, 0, &d),
            Uplink::VelocityWorld {
                vx: 0.5,
                vy: -0.25,
                vz: 0.0,
                yawrate_deg_s: 10.0
            }
        );
        assert!(matches!(
            decode(7, 0, &d[..16]),
            Uplink::Malformed { len: 16, .. }
        ));
        assert_eq!(decode(9, 1, &[3]), Uplink::EmergencyStop);
        assert!(matches!(decode(7, 1, &[0, 1]), Uplink::Malformed { .. }));
        assert_eq!(
            decode(3, 0, &[]),
            Uplink::Unknown {
                port: 3,
                channel: 0
            }
        );
    }
}
