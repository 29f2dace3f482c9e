//! Which topics a tool works on (`--topics a,b`; all when empty), checked
//! against the topic list so a typo is an error, not an empty recording.

use hint_msgs::topics::ALL_NAMES;

#[derive(Debug, thiserror::Error)]
#[error("--topics: unknown topic {name:?}; the topics are {}", ALL_NAMES.join(", "))]
pub struct UnknownTopic {
    pub name: String,
}

#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TopicSelection {
    /// Empty: every topic.
    names: Vec<String>,
}

impl TopicSelection {
    pub fn new(names: &[String]) -> Result<Self, UnknownTopic> {
        if let Some(bad) = names.iter().find(|n| !ALL_NAMES.contains(&n.as_str())) {
            return Err(UnknownTopic { name: bad.clone() });
        }
        Ok(Self {
            names: names.to_vec(),
        })
    }

    pub fn accepts(&self, topic: &str) -> bool {
        self.names.is_empty() || self.names.iter().any(|n| n == topic)
    }
}

/// The scene TOML, if one was given.
pub fn load_scene(
    path: Option<&std::path::Path>,
) -> Result<Option<hint_intent::SceneFile>, hint_runtime::ConfigError> {
    path.map(hint_runtime::load_toml).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_is_refused_naming_it_and_empty_means_all() {
        let err = TopicSelection::new(&["hint/mocap/poses".into()]).unwrap_err();
        assert!(err.to_string().contains("\"hint/mocap/poses\""), "{err}");
        assert!(TopicSelection::new(&[])
            .unwrap()
            .accepts("hint/radio/setpoint"));
        let one = TopicSelection::new(&["hint/radio/setpoint".into()]).unwrap();
        assert!(!one.accepts("hint/mocap/pose"));
    }
}
