//! `hint-mocap`'s TOML: the knobs a lab turns.

use crate::axes::UpAxis;
use hint_msgs::BlimpId;
use serde::Deserialize;
use std::net::Ipv4Addr;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StreamMode {
    /// Motive sends every frame once to a group (Motive's default).
    #[default]
    Multicast,
    /// Motive sends frames to each client; the client must keep it alive.
    Unicast,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MocapConfig {
    /// Motive's address; absent: find it by a discovery broadcast.
    pub server_address: Option<Ipv4Addr>,
    /// The interface to use (and to join the multicast group on).
    pub local_address: Ipv4Addr,
    pub command_port: u16,
    /// Where multicast frames arrive; 0 picks a free port (unicast only).
    pub data_port: u16,
    pub multicast_group: Ipv4Addr,
    pub mode: StreamMode,
    /// One tracked body, for the bus's blimp (`--blimp`): by its Motive name
    /// (resolved from the model definitions)...
    pub rigid_body: Option<String>,
    /// ...or by its streaming id. Leave both out when `[[body]]` lists the bodies.
    pub rigid_body_id: Option<i32>,
    /// Several bodies of one NatNet stream, each for its own blimp
    /// (`[[body]]` tables; TOML's plural is the repeated table).
    pub body: Vec<BodyConfig>,
    pub up_axis: UpAxis,
    /// Warn while the measured frame rate is outside [min, max] Hz.
    pub rate_band_hz: [f64; 2],
    /// Frames in the velocity line fit (delay (N−1)/2 frames; see `velocity`).
    pub velocity_window: usize,
    /// No frame for this long: publish the pose as lost (ms).
    pub stale_after_ms: f64,
    /// More missing frame numbers than this restart the velocity fit.
    pub max_gap_frames: u32,
    /// Unicast keep-alive period (ms).
    pub keepalive_ms: u64,
    /// Resend the connect (or discovery) when unanswered this long (ms).
    pub connect_retry_ms: u64,
}

impl Default for MocapConfig {
    fn default() -> Self {
        Self {
            server_address: None,
            local_address: Ipv4Addr::UNSPECIFIED,
            command_port: 1510,
            data_port: 1511,
            multicast_group: Ipv4Addr::new(239, 255, 42, 99),
            mode: StreamMode::Multicast,
            rigid_body: None,
            rigid_body_id: None,
            body: Vec::new(),
            up_axis: UpAxis::Y,
            rate_band_hz: [100.0, 140.0],
            velocity_window: 7,
            stale_after_ms: 50.0,
            max_gap_frames: 5,
            keepalive_ms: 1000,
            connect_retry_ms: 1000,
        }
    }
}

/// One `[[body]]`: a rigid body of the stream and the blimp it is.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyConfig {
    /// The blimp id whose `hint/<blimp>/mocap/pose` gets this body's poses.
    pub blimp: String,
    /// Its Motive name...
    pub rigid_body: Option<String>,
    /// ...or its streaming id.
    pub rigid_body_id: Option<i32>,
}

/// How a body is picked out of the frames.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BodySelector {
    /// By Motive name, resolved to an id from the model definitions.
    Name(String),
    /// By streaming id.
    Id(i32),
}

impl std::fmt::Display for BodySelector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Name(n) => write!(f, "rigid body {n:?}"),
            Self::Id(id) => write!(f, "rigid body id {id}"),
        }
    }
}

/// A validated body: which blimp, which rigid body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Body {
    pub blimp: BlimpId,
    pub selector: BodySelector,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("set exactly one of `rigid_body` (a Motive name) or `rigid_body_id`, or list the bodies as `[[body]]` tables")]
    NoBody,
    #[error("set either the top-level `rigid_body`/`rigid_body_id` (one body, for --blimp) or `[[body]]` tables, not both")]
    BothForms,
    #[error("`{field}`: {why}")]
    BadBody { field: String, why: String },
    #[error("`{field}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
}

/// The selector of a body given by `rigid_body` or `rigid_body_id`; `at`
/// prefixes the field names in errors (`body[2].`).
fn selector(
    at: &str,
    name: &Option<String>,
    id: &Option<i32>,
) -> Result<BodySelector, ConfigError> {
    let bad = |why: &str| ConfigError::BadBody {
        field: format!("{at}rigid_body"),
        why: why.into(),
    };
    match (name, id) {
        (Some(_), Some(_)) => Err(bad("set `rigid_body` or `rigid_body_id`, not both")),
        (None, None) => Err(bad("set `rigid_body` (a Motive name) or `rigid_body_id`")),
        (Some(n), None) if n.trim().is_empty() => Err(bad("an empty Motive name")),
        (Some(n), None) => Ok(BodySelector::Name(n.clone())),
        (None, Some(id)) => Ok(BodySelector::Id(*id)),
    }
}

impl MocapConfig {
    /// The tracked bodies: the `[[body]]` tables, or the top-level
    /// `rigid_body`/`rigid_body_id` as one body for `default_blimp` (the
    /// bus's blimp). A blimp or a rigid body listed twice is an error naming
    /// the later entry's field.
    pub fn bodies(&self, default_blimp: &BlimpId) -> Result<Vec<Body>, ConfigError> {
        let top = self.rigid_body.is_some() || self.rigid_body_id.is_some();
        if self.body.is_empty() {
            if !top {
                return Err(ConfigError::NoBody);
            }
            return match selector("", &self.rigid_body, &self.rigid_body_id) {
                Ok(selector) => Ok(vec![Body {
                    blimp: default_blimp.clone(),
                    selector,
                }]),
                Err(_) => Err(ConfigError::NoBody),
            };
        }
        if top {
            return Err(ConfigError::BothForms);
        }
        let mut out: Vec<Body> = Vec::with_capacity(self.body.len());
        for (i, b) in self.body.iter().enumerate() {
            // 1-based, as people count the tables in the file.
            let at = format!("body[{}].", i + 1);
            let blimp = BlimpId::new(&b.blimp).map_err(|e| ConfigError::BadBody {
                field: format!("{at}blimp"),
                why: format!("{:?}: {e}", b.blimp),
            })?;
            let selector = selector(&at, &b.rigid_body, &b.rigid_body_id)?;
            if out.iter().any(|o| o.blimp == blimp) {
                return Err(ConfigError::BadBody {
                    field: format!("{at}blimp"),
                    why: format!("blimp {blimp} is listed twice"),
                });
            }
            if out.iter().any(|o| o.selector == selector) {
                let field = match selector {
                    BodySelector::Name(_) => "rigid_body",
                    BodySelector::Id(_) => "rigid_body_id",
                };
                return Err(ConfigError::BadBody {
                    field: format!("{at}{field}"),
                    why: format!("{selector} is listed twice"),
                });
            }
            out.push(Body { blimp, selector });
        }
        Ok(out)
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.bodies(&BlimpId::default_blimp())?;
        let bad = |field, value: String, expected| {
            Err(ConfigError::OutOfRange {
                field,
                value,
                expected,
            })
        };
        let [lo, hi] = self.rate_band_hz;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo < hi) {
            return bad(
                "rate_band_hz",
                format!("{:?}", self.rate_band_hz),
                "0 < min < max",
            );
        }
        if !(2..=61).contains(&self.velocity_window) {
            return bad(
                "velocity_window",
                self.velocity_window.to_string(),
                "2..=61 frames",
            );
        }
        if !(self.stale_after_ms.is_finite() && self.stale_after_ms >= 5.0) {
            return bad("stale_after_ms", self.stale_after_ms.to_string(), ">= 5 ms");
        }
        if self.keepalive_ms == 0 || self.connect_retry_ms == 0 {
            return bad("keepalive_ms/connect_retry_ms", "0".into(), "> 0 ms");
        }
        if !self.multicast_group.is_multicast() && self.mode == StreamMode::Multicast {
            return bad(
                "multicast_group",
                self.multicast_group.to_string(),
                "a 224.0.0.0/4 address",
            );
        }
        if self.mode == StreamMode::Multicast && self.data_port == 0 {
            return bad(
                "data_port",
                "0".into(),
                "Motive's data port (1511) in multicast mode",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lab_config_parses_and_a_typo_is_named() {
        let text = r#"
            server_address = "192.168.0.106"
            mode = "unicast"
            rigid_body = "SBlimp"
            up_axis = "y"
            rate_band_hz = [110.0, 130.0]
        "#;
        let c: MocapConfig = hint_runtime::parse_toml(text).unwrap();
        c.validate().unwrap();
        assert_eq!(c.mode, StreamMode::Unicast);
        let e = hint_runtime::parse_toml::<MocapConfig>("rigid_bdy = \"x\"").unwrap_err();
        assert!(e.contains("rigid_bdy"), "{e}");
    }

    #[test]
    fn a_body_must_be_named_once() {
        assert_eq!(MocapConfig::default().validate(), Err(ConfigError::NoBody));
        let both = MocapConfig {
            rigid_body: Some("a".into()),
            rigid_body_id: Some(1),
            ..MocapConfig::default()
        };
        assert_eq!(both.validate(), Err(ConfigError::NoBody));
    }

    fn error_of(text: &str) -> String {
        let c: MocapConfig = hint_runtime::parse_toml(text).unwrap();
        c.validate().unwrap_err().to_string()
    }

    #[test]
    fn body_tables_give_each_blimp_its_rigid_body() {
        let text = r#"
            [[body]]
            blimp = "one"
            rigid_body = "Blimp1"
            [[body]]
            blimp = "two"
            rigid_body_id = 2
        "#;
        let c: MocapConfig = hint_runtime::parse_toml(text).unwrap();
        let bodies = c.bodies(&BlimpId::new("seven").unwrap()).unwrap();
        let got: Vec<(&str, &BodySelector)> = bodies
            .iter()
            .map(|b| (b.blimp.as_str(), &b.selector))
            .collect();
        assert_eq!(
            got,
            [
                ("one", &BodySelector::Name("Blimp1".into())),
                ("two", &BodySelector::Id(2))
            ]
        );
        // The top-level form is one body for the bus's blimp.
        let one = MocapConfig {
            rigid_body_id: Some(4),
            ..MocapConfig::default()
        };
        let b = one.bodies(&BlimpId::new("seven").unwrap()).unwrap();
        assert_eq!((b.len(), b[0].blimp.as_str()), (1, "seven"));
        assert_eq!(b[0].selector, BodySelector::Id(4));
    }

    #[test]
    fn a_bad_body_table_names_its_field() {
        let both_forms = "rigid_body = \"A\"\n[[body]]\nblimp = \"two\"\nrigid_body = \"B\"";
        assert!(
            error_of(both_forms).contains("not both"),
            "{}",
            error_of(both_forms)
        );
        for (text, field, why) in [
            (
                "[[body]]\nblimp = \"one\"\nrigid_body = \"A\"\n[[body]]\nblimp = \"one\"\nrigid_body = \"B\"",
                "`body[2].blimp`",
                "listed twice",
            ),
            (
                "[[body]]\nblimp = \"one\"\nrigid_body = \"A\"\n[[body]]\nblimp = \"two\"\nrigid_body = \"A\"",
                "`body[2].rigid_body`",
                "listed twice",
            ),
            (
                "[[body]]\nblimp = \"one\"\nrigid_body_id = 3\n[[body]]\nblimp = \"two\"\nrigid_body_id = 3",
                "`body[2].rigid_body_id`",
                "listed twice",
            ),
            (
                "[[body]]\nblimp = \"Two\"\nrigid_body_id = 3",
                "`body[1].blimp`",
                "lowercase",
            ),
            (
                "[[body]]\nblimp = \"two\"",
                "`body[1].rigid_body`",
                "set `rigid_body`",
            ),
            (
                "[[body]]\nblimp = \"two\"\nrigid_body = \"A\"\nrigid_body_id = 1",
                "`body[1].rigid_body`",
                "not both",
            ),
        ] {
            let e = error_of(text);
            assert!(e.contains(field) && e.contains(why), "{text}: {e}");
        }
        // Unknown keys in a table are refused by name too.
        let e =
            hint_runtime::parse_toml::<MocapConfig>("[[body]]\nblimp = \"two\"\nrigidbody = \"A\"")
                .unwrap_err();
        assert!(e.contains("rigidbody"), "{e}");
    }

    #[test]
    fn the_deploy_files_parse_with_their_bodies() {
        let deploy = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/lab");
        let load =
            |name: &str| -> MocapConfig { hint_runtime::load_toml(&deploy.join(name)).unwrap() };
        let one = BlimpId::default_blimp();
        let real = load("real/mocap.toml").bodies(&one).unwrap();
        assert_eq!(real.len(), 1);
        assert_eq!(real[0].blimp, one);
        let multi = load("multi/mocap.toml");
        multi.validate().unwrap();
        let blimps: Vec<String> = multi
            .bodies(&one)
            .unwrap()
            .iter()
            .map(|b| b.blimp.to_string())
            .collect();
        assert_eq!(blimps, ["one", "two", "three"]);
    }
}
