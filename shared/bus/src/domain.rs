//! Which HINT deployment a process belongs to, and where its shared memory lives.

use crate::BusError;
use std::path::{Path, PathBuf};

/// Environment variable that picks the domain; it wins over the config file
/// so a test or a second deployment can move a whole process tree aside.
pub const DOMAIN_ENV: &str = "HINT_DOMAIN";
/// Environment variable naming an iceoryx2 TOML (the lab's `deploy/iceoryx2.toml`)
/// for every process the supervisor starts; iceoryx2's defaults without it.
pub const ICEORYX2_CONFIG_ENV: &str = "HINT_ICEORYX2_CONFIG";
/// The domain when neither the environment nor the config names one.
pub const DEFAULT_DOMAIN: &str = "lab";
/// Keeps the iceoryx2 prefix (and so every file name) short and portable.
const MAX_DOMAIN_LEN: usize = 48;

/// A validated domain name. Its iceoryx2 prefix is `hint_<domain>_`: every
/// shared-memory segment and node file of the domain starts with it, and
/// iceoryx2 never lists or opens anything of another prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Domain(String);

impl Domain {
    pub fn new(name: &str) -> Result<Self, BusError> {
        let invalid = |why| BusError::InvalidDomain {
            domain: name.to_string(),
            why,
        };
        if name.is_empty() {
            return Err(invalid("it is empty"));
        }
        if name.len() > MAX_DOMAIN_LEN {
            return Err(invalid("it is longer than 48 characters"));
        }
        if !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(invalid(
                "only ASCII letters, digits, '_' and '-' are allowed",
            ));
        }
        Ok(Self(name.to_string()))
    }

    /// `HINT_DOMAIN` if set, else `configured`, else [`DEFAULT_DOMAIN`].
    pub fn resolve(configured: Option<&str>) -> Result<Self, BusError> {
        match std::env::var(DOMAIN_ENV) {
            Ok(from_env) if !from_env.is_empty() => Self::new(&from_env),
            _ => Self::new(configured.unwrap_or(DEFAULT_DOMAIN)),
        }
    }

    pub fn name(&self) -> &str {
        &self.0
    }

    /// The iceoryx2 file prefix of this domain.
    pub fn prefix(&self) -> String {
        format!("hint_{}_", self.0)
    }
}

impl std::fmt::Display for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// What a service tells the bus about itself.
#[derive(Debug, Clone)]
pub struct BusConfig {
    /// The iceoryx2 node name, shown by `iox2 node list` and `hint-monitor`: the binary's name.
    pub node_name: String,
    /// The domain from the service's config file.
    pub domain: Option<String>,
    /// Whether `HINT_DOMAIN` overrides `domain` (true except in tests that
    /// open two domains in one process).
    pub env_overrides_domain: bool,
    /// An iceoryx2 TOML (e.g. `deploy/iceoryx2.toml`); iceoryx2's defaults when `None`.
    /// [`BusConfig::new`] takes it from `HINT_ICEORYX2_CONFIG`.
    /// Its `prefix` is replaced by the domain's.
    pub iceoryx2_config: Option<PathBuf>,
    /// The blimp this process serves (`--blimp`); `None`: `$HINT_BLIMP`,
    /// else [`hint_msgs::DEFAULT_BLIMP`].
    pub blimp: Option<String>,
}

impl BusConfig {
    pub fn new(node_name: &str, domain: Option<&str>) -> Self {
        Self {
            node_name: node_name.to_string(),
            domain: domain.map(str::to_string),
            env_overrides_domain: true,
            iceoryx2_config: std::env::var_os(ICEORYX2_CONFIG_ENV)
                .filter(|p| !p.is_empty())
                .map(PathBuf::from),
            blimp: None,
        }
    }

    /// Serve `blimp` (a `--blimp` argument); `None` keeps the default.
    pub fn for_blimp(mut self, blimp: Option<&str>) -> Self {
        self.blimp = blimp.map(str::to_string);
        self
    }

    pub fn resolve_blimp(&self) -> Result<hint_msgs::BlimpId, BusError> {
        hint_msgs::BlimpId::resolve(self.blimp.as_deref()).map_err(|e| BusError::InvalidBlimp {
            blimp: self
                .blimp
                .clone()
                .or_else(|| std::env::var(hint_msgs::BLIMP_ENV).ok())
                .unwrap_or_default(),
            cause: e.to_string(),
        })
    }

    /// Exactly `domain`, whatever `HINT_DOMAIN` says.
    pub fn with_fixed_domain(node_name: &str, domain: &Domain) -> Self {
        Self {
            env_overrides_domain: false,
            ..Self::new(node_name, Some(domain.name()))
        }
    }

    pub fn resolve_domain(&self) -> Result<Domain, BusError> {
        if self.env_overrides_domain {
            Domain::resolve(self.domain.as_deref())
        } else {
            Domain::new(self.domain.as_deref().unwrap_or(DEFAULT_DOMAIN))
        }
    }
}

/// Files of `domain` left in shared memory (`/dev/shm`) or under iceoryx2's
/// root (`/tmp/iceoryx2`). After every process of a domain has exited and
/// [`crate::Bus::sweep`] ran, this is empty; tests assert it.
pub fn stale_files(domain: &Domain) -> Vec<PathBuf> {
    let prefix = domain.prefix();
    let mut found = Vec::new();
    for root in [Path::new("/dev/shm"), Path::new("/tmp/iceoryx2")] {
        collect_with_prefix(root, &prefix, &mut found);
    }
    found
}

fn collect_with_prefix(dir: &Path, prefix: &str, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if entry.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            collect_with_prefix(&path, prefix, found);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_domain_with_a_slash_is_refused() {
        assert!(matches!(
            Domain::new("lab/2"),
            Err(BusError::InvalidDomain { .. })
        ));
        assert!(Domain::new("").is_err());
        assert_eq!(Domain::new("lab-2").unwrap().prefix(), "hint_lab-2_");
    }

    #[test]
    fn a_fixed_domain_ignores_the_environment() {
        let d = Domain::new("fixed_one").unwrap();
        let c = BusConfig::with_fixed_domain("x", &d);
        assert_eq!(c.resolve_domain().unwrap(), d);
    }
}
