//! The bridge's TOML: which topics go which way under which key, where the
//! peers are, and the host's certificate. Zenoh's own settings (TLS
//! options, access control, lease) stay in a Zenoh JSON5 file beside it.

pub use crate::routes::Route;
use crate::routes::{expand, parse_blimps};
use hint_msgs::BlimpId;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum BridgeConfigError {
    #[error("forward: unknown topic {topic:?}; known: {known}")]
    UnknownTopic { topic: String, known: String },
    #[error(
        "`forward.blimps` on {topic:?}: a lab-wide topic is one stream for the whole lab \
         and names no blimps (only per-blimp topics do)"
    )]
    LabWideWithBlimps { topic: &'static str },
    #[error("`{field}` = {value:?} is not a blimp id: {cause}")]
    BadBlimp {
        field: &'static str,
        value: String,
        cause: String,
    },
    #[error("forward: stream {stream:?} (topic {topic:?}) is listed twice")]
    DuplicateStream { stream: String, topic: &'static str },
    #[error(
        "forward: streams {first:?} and {second:?} share the Zenoh key {key:?} \
         (a per-blimp `key` needs {{blimp}} when it names several blimps)"
    )]
    DuplicateKey {
        key: String,
        first: String,
        second: String,
    },
    #[error("`{field}` = {value:?} is not a valid Zenoh key expression: {cause}")]
    BadKey {
        field: &'static str,
        value: String,
        cause: String,
    },
    #[error("`{field}` = {value:?}: {why}")]
    Invalid {
        field: &'static str,
        value: String,
        why: &'static str,
    },
}

/// Which way a topic crosses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Local iceoryx2 → Zenoh.
    Out,
    /// Zenoh → local iceoryx2.
    In,
    Both,
}

impl Direction {
    pub fn sends(self) -> bool {
        matches!(self, Self::Out | Self::Both)
    }
    pub fn receives(self) -> bool {
        matches!(self, Self::In | Self::Both)
    }
}

/// One forwarded topic: one stream if lab-wide, one per blimp if per blimp
/// (see `routes`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Forward {
    /// A HINT topic name (`hint/cue/direction`, `hint/mocap/pose`), from
    /// `hint_msgs::topics`; a per-blimp topic without its blimp id.
    pub topic: String,
    pub direction: Direction,
    /// Per-blimp topics only: whose streams cross. Default: the config's
    /// `blimps`, else the bridge's own blimp (`--blimp`, `HINT_BLIMP`, "one").
    pub blimps: Option<Vec<String>>,
    /// The Zenoh key; default `<key_prefix>/<blimp>/<service>/<stream>`
    /// (per blimp) or `<key_prefix>/<service>/<stream>` (lab-wide). In a
    /// per-blimp route `{blimp}` stands for each blimp's id.
    pub key: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Peers find each other on the LAN (and through `connect`): no router needed.
    #[default]
    Peer,
    /// Through a Zenoh router named in `connect`.
    Client,
}

impl ZenohMode {
    fn as_str(self) -> &'static str {
        match self {
            Self::Peer => "peer",
            Self::Client => "client",
        }
    }
}

/// This host's identity for mutual TLS: `<dir>/ca.pem`, `<dir>/<host>.pem`,
/// `<dir>/<host>.key` (what `pki/make-lab-pki.sh` writes). No `[tls]`: plain
/// TCP, for a trusted bench only.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsConfig {
    /// The folder of the lab's certificates; relative to the config file.
    /// `HINT_PKI_DIR` overrides it (certificates live in a run folder, never in git).
    pub dir: PathBuf,
    /// This host's name: its certificate's common name, which the access
    /// control lists. `None`: connect without a client certificate (always
    /// refused by a lab peer; for tests of exactly that).
    pub host: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeConfig {
    /// iceoryx2 domain; `HINT_DOMAIN` wins.
    pub domain: Option<String>,
    /// Every key starts with this (`hint/<lab>`); a blimp's keys go on
    /// with its id (`hint/lab/two/mocap/pose`).
    #[serde(default = "default_key_prefix")]
    pub key_prefix: String,
    /// The blimps of every per-blimp `[[forward]]` that names none; default:
    /// the bridge's own blimp only.
    pub blimps: Option<Vec<String>>,
    #[serde(default)]
    pub mode: ZenohMode,
    /// Zenoh endpoints to listen on (`tls/0.0.0.0:7447`).
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints to connect to; retried forever, so a peer may start later.
    #[serde(default)]
    pub connect: Vec<String>,
    /// Find peers by UDP multicast on the LAN.
    #[serde(default = "yes")]
    pub scouting_multicast: bool,
    /// Zenoh's own settings (JSON5); relative to this file.
    pub zenoh_config: Option<PathBuf>,
    pub tls: Option<TlsConfig>,
    /// Messages from Zenoh waiting to be published locally; beyond, dropped and counted.
    #[serde(default = "default_queue")]
    pub inbound_queue: usize,
    /// Seconds between summary log lines.
    #[serde(default = "default_summary_s")]
    pub summary_s: f64,
    #[serde(default)]
    pub forward: Vec<Forward>,
}

fn default_key_prefix() -> String {
    "hint/lab".to_string()
}
fn yes() -> bool {
    true
}
fn default_queue() -> usize {
    1024
}
fn default_summary_s() -> f64 {
    30.0
}

/// What a file that sets nothing would give (the serde defaults).
impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            domain: None,
            key_prefix: default_key_prefix(),
            blimps: None,
            mode: ZenohMode::default(),
            listen: Vec::new(),
            connect: Vec::new(),
            scouting_multicast: yes(),
            zenoh_config: None,
            tls: None,
            inbound_queue: default_queue(),
            summary_s: default_summary_s(),
            forward: Vec::new(),
        }
    }
}

/// The file's values and its forwarding list, checked before anything
/// opens (the streams are expanded again for the bridge's own blimp).
impl hint_service::ServiceConfig for BridgeConfig {
    fn validate(&self) -> anyhow::Result<()> {
        self.routes(&BlimpId::default_blimp())?;
        Ok(())
    }
}

impl BridgeConfig {
    /// Checks the forwarding list against `hint_msgs::topics` and expands it
    /// into streams, each with its key; `own_blimp` is the bridge's blimp
    /// (the default of a per-blimp route when `blimps` is not set).
    pub fn routes(&self, own_blimp: &BlimpId) -> Result<Vec<Route>, BridgeConfigError> {
        check_key("key_prefix", &self.key_prefix)?;
        if self.key_prefix.contains('*') {
            return Err(BridgeConfigError::Invalid {
                field: "key_prefix",
                value: self.key_prefix.clone(),
                why: "no wildcards: a prefix names one lab",
            });
        }
        if self.inbound_queue == 0 {
            return Err(BridgeConfigError::Invalid {
                field: "inbound_queue",
                value: "0".into(),
                why: "must be at least 1",
            });
        }
        if !(self.summary_s.is_finite() && self.summary_s > 0.0) {
            return Err(BridgeConfigError::Invalid {
                field: "summary_s",
                value: self.summary_s.to_string(),
                why: "must be a positive number of seconds",
            });
        }
        let defaults = match &self.blimps {
            Some(ids) => parse_blimps("blimps", ids)?,
            None => vec![own_blimp.clone()],
        };
        expand(&self.forward, &self.key_prefix, &defaults)
    }

    /// The Zenoh configuration: the JSON5 file (if any), then this file's
    /// mode, endpoints, scouting and certificate paths over it.
    pub fn zenoh_config(&self, base_dir: &Path) -> anyhow::Result<zenoh::Config> {
        use anyhow::Context;
        let mut config = match &self.zenoh_config {
            Some(p) => {
                let path = base_dir.join(p);
                zenoh::Config::from_file(&path)
                    .map_err(|e| anyhow::anyhow!("{e}"))
                    .with_context(|| format!("reading the Zenoh config {}", path.display()))?
            }
            None => zenoh::Config::default(),
        };
        let mut set = |key: &str, value: String| {
            config
                .insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("setting Zenoh's {key} = {value}: {e}"))
        };
        set("mode", json(self.mode.as_str()))?;
        set("listen/endpoints", json(&self.listen))?;
        set("connect/endpoints", json(&self.connect))?;
        set("scouting/multicast/enabled", json(&self.scouting_multicast))?;
        if let Some(tls) = &self.tls {
            let dir = std::env::var_os("HINT_PKI_DIR")
                .filter(|d| !d.is_empty())
                .map(PathBuf::from)
                .unwrap_or_else(|| base_dir.join(&tls.dir));
            let file = |name: &str| json(dir.join(name).display().to_string());
            set("transport/link/tls/root_ca_certificate", file("ca.pem"))?;
            if let Some(host) = &tls.host {
                let (cert, key) = (format!("{host}.pem"), format!("{host}.key"));
                set("transport/link/tls/listen_certificate", file(&cert))?;
                set("transport/link/tls/listen_private_key", file(&key))?;
                set("transport/link/tls/connect_certificate", file(&cert))?;
                set("transport/link/tls/connect_private_key", file(&key))?;
            }
        }
        Ok(config)
    }
}

/// JSON text of a value for `insert_json5`.
fn json(value: impl serde::Serialize) -> String {
    serde_json::to_string(&value).expect("strings, bools and lists serialise")
}

pub(crate) fn check_key(field: &'static str, key: &str) -> Result<(), BridgeConfigError> {
    zenoh::key_expr::KeyExpr::try_from(key.to_string())
        .map(|_| ())
        .map_err(|e| BridgeConfigError::BadKey {
            field,
            value: key.to_string(),
            cause: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> BridgeConfig {
        hint_runtime::parse_toml(text).unwrap()
    }

    fn one() -> BlimpId {
        BlimpId::default_blimp()
    }

    #[test]
    fn keys_default_to_the_prefix_and_the_topic() {
        let c = parse(
            r#"
            key_prefix = "hint/lab2"
            [[forward]]
            topic = "hint/cue/direction"
            direction = "out"
            [[forward]]
            topic = "hint/filter/estimate"
            direction = "in"
            [[forward]]
            topic = "hint/radio/setpoint"
            direction = "in"
            key = "hint/lab2/custom/{blimp}/setpoint"
            "#,
        );
        let r = c.routes(&one()).unwrap();
        assert_eq!(r[0].key, "hint/lab2/cue/direction");
        assert!(r[0].direction.sends() && !r[0].direction.receives());
        assert_eq!(r[1].key, "hint/lab2/one/filter/estimate");
        assert_eq!(r[1].stream, "hint/one/filter/estimate");
        assert_eq!(r[2].key, "hint/lab2/custom/one/setpoint");
    }

    #[test]
    fn an_unknown_topic_is_refused_with_the_known_ones() {
        let c = parse("[[forward]]\ntopic = \"hint/cue/nope\"\ndirection = \"both\"");
        let e = c.routes(&one()).unwrap_err().to_string();
        assert!(
            e.contains("hint/cue/nope") && e.contains("hint/mocap/pose"),
            "{e}"
        );
    }

    #[test]
    fn a_topic_listed_twice_is_refused() {
        let c = parse(
            "[[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"in\"\n\
             [[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"out\"",
        );
        assert!(matches!(
            c.routes(&one()),
            Err(BridgeConfigError::DuplicateStream { .. })
        ));
    }

    #[test]
    fn unknown_fields_and_bad_values_are_named() {
        let e = hint_runtime::parse_toml::<BridgeConfig>("listn = []").unwrap_err();
        assert!(e.contains("listn"), "{e}");
        let e = hint_runtime::parse_toml::<BridgeConfig>(
            "[[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"sideways\"",
        )
        .unwrap_err();
        assert!(e.contains("sideways"), "{e}");
        let c = parse("key_prefix = \"hint//lab\"");
        assert!(c
            .routes(&one())
            .unwrap_err()
            .to_string()
            .contains("key_prefix"));
        let c = parse("key_prefix = \"hint/*\"");
        assert!(c.routes(&one()).is_err());
    }

    #[test]
    fn the_zenoh_config_gets_the_endpoints_and_the_certificates() {
        let c = parse(
            r#"
            listen = ["tls/127.0.0.1:7447"]
            connect = ["tls/127.0.0.1:7448"]
            scouting_multicast = false
            [tls]
            dir = "pki"
            host = "lab-a"
            "#,
        );
        let z = c.zenoh_config(Path::new("/etc/hint")).unwrap();
        let text = z.to_string();
        assert!(text.contains("7448"), "{text}");
        assert!(text.contains("/etc/hint/pki/lab-a.pem"), "{text}");
    }
}

#[cfg(test)]
mod deploy_tests {
    use super::*;

    #[test]
    fn every_bridge_config_in_deploy_is_valid_and_names_the_zenoh_file() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/bridge");
        let mut seen = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let c: BridgeConfig = hint_runtime::load_toml(&path).unwrap();
            let routes = c
                .routes(&BlimpId::default_blimp())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!routes.is_empty(), "{} forwards nothing", path.display());
            c.zenoh_config(&dir)
                .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            seen += 1;
        }
        assert_eq!(
            seen, 6,
            "lab-host-{{a,b}}, lab-multi-host-{{a,b}}, sim-host-{{a,b}}"
        );
    }
}
