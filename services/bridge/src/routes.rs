//! From the `[[forward]]` list to streams: a lab-wide topic is one stream,
//! a per-blimp topic one stream per blimp it names, each with its own
//! iceoryx2 service and its own Zenoh key.
//!
//! Keys: `<key_prefix>/<service>/<stream>` for a lab-wide topic
//! (`hint/lab/cue/direction`), `<key_prefix>/<blimp>/<service>/<stream>`
//! for a blimp's (`hint/lab/two/mocap/pose`): the local service name with
//! `hint/` replaced by the prefix. A blimp id is never a service name
//! (`BlimpId` refuses them), so the two kinds of key cannot collide.

use crate::config::{BridgeConfigError, Direction, Forward};
use hint_msgs::topics::{self, TopicVisitor};
use hint_msgs::{BlimpId, Message, Scope, Topic};

/// What stands for the blimp id in a per-blimp route's own `key`.
pub const BLIMP_PLACEHOLDER: &str = "{blimp}";

/// One forwarded stream: a topic (of one blimp, if per blimp), checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Route {
    /// The topic's name in `hint_msgs::topics` (`hint/mocap/pose`).
    pub topic: &'static str,
    /// Whose stream this is; `None` for a lab-wide topic.
    pub blimp: Option<BlimpId>,
    /// The local iceoryx2 service: `hint/two/mocap/pose`, `hint/cue/direction`.
    pub stream: String,
    pub key: String,
    pub direction: Direction,
}

/// Every topic of `hint_msgs::topics` with its scope and its service name
/// for a blimp (`Topic::service_name`, without the message type).
struct KnownTopic {
    name: &'static str,
    scope: Scope,
    service_name: Box<dyn Fn(&BlimpId) -> String>,
}

fn known_topics() -> Vec<KnownTopic> {
    struct Collect(Vec<KnownTopic>);
    impl TopicVisitor for Collect {
        fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
            self.0.push(KnownTopic {
                name: topic.name,
                scope: topic.scope,
                service_name: Box::new(move |b| topic.service_name(b)),
            });
        }
    }
    let mut c = Collect(Vec::new());
    topics::visit_all(&mut c);
    c.0
}

/// Expands `forward` into streams. `default_blimps` serve a per-blimp route
/// that names none (the config's `blimps`, else the bridge's own blimp).
pub fn expand(
    forward: &[Forward],
    key_prefix: &str,
    default_blimps: &[BlimpId],
) -> Result<Vec<Route>, BridgeConfigError> {
    let known = known_topics();
    let mut routes: Vec<Route> = Vec::new();
    for f in forward {
        let Some(topic) = known.iter().find(|t| t.name == f.topic) else {
            return Err(BridgeConfigError::UnknownTopic {
                topic: f.topic.clone(),
                known: topics::ALL_NAMES.join(", "),
            });
        };
        let blimps: Vec<Option<BlimpId>> = match (topic.scope, &f.blimps) {
            (Scope::Lab, Some(_)) => {
                return Err(BridgeConfigError::LabWideWithBlimps { topic: topic.name })
            }
            (Scope::Lab, None) => vec![None],
            (Scope::Blimp, Some(ids)) => parse_blimps("forward.blimps", ids)?
                .into_iter()
                .map(Some)
                .collect(),
            (Scope::Blimp, None) => default_blimps.iter().cloned().map(Some).collect(),
        };
        if topic.scope == Scope::Lab
            && f.key
                .as_deref()
                .is_some_and(|k| k.contains(BLIMP_PLACEHOLDER))
        {
            return Err(BridgeConfigError::Invalid {
                field: "forward.key",
                value: f.key.clone().unwrap_or_default(),
                why: "{blimp} stands for the blimp of a per-blimp topic; this topic is lab-wide",
            });
        }
        for blimp in blimps {
            let stream = match &blimp {
                Some(b) => (topic.service_name)(b),
                None => topic.name.to_string(),
            };
            let key = match (&f.key, &blimp) {
                (Some(k), Some(b)) => k.replace(BLIMP_PLACEHOLDER, b.as_str()),
                (Some(k), None) => k.clone(),
                (None, _) => format!(
                    "{key_prefix}/{}",
                    stream.strip_prefix("hint/").unwrap_or(&stream)
                ),
            };
            crate::config::check_key("forward.key", &key)?;
            if let Some(twin) = routes.iter().find(|r| r.stream == stream) {
                return Err(BridgeConfigError::DuplicateStream {
                    stream,
                    topic: twin.topic,
                });
            }
            if let Some(twin) = routes.iter().find(|r| r.key == key) {
                return Err(BridgeConfigError::DuplicateKey {
                    key,
                    first: twin.stream.clone(),
                    second: stream,
                });
            }
            routes.push(Route {
                topic: topic.name,
                blimp,
                stream,
                key,
                direction: f.direction,
            });
        }
    }
    Ok(routes)
}

/// A list of blimp ids from the config, each checked; never empty.
pub fn parse_blimps(
    field: &'static str,
    ids: &[String],
) -> Result<Vec<BlimpId>, BridgeConfigError> {
    if ids.is_empty() {
        return Err(BridgeConfigError::Invalid {
            field,
            value: "[]".into(),
            why: "names no blimp (leave it out for the bridge's own blimp)",
        });
    }
    let mut out: Vec<BlimpId> = Vec::new();
    for id in ids {
        let blimp = BlimpId::new(id).map_err(|e| BridgeConfigError::BadBlimp {
            field,
            value: id.clone(),
            cause: e.to_string(),
        })?;
        if out.contains(&blimp) {
            return Err(BridgeConfigError::Invalid {
                field,
                value: id.clone(),
                why: "listed twice",
            });
        }
        out.push(blimp);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::config::{BridgeConfig, BridgeConfigError, Direction};
    use hint_msgs::BlimpId;

    fn routes(text: &str, own: &str) -> Result<Vec<super::Route>, BridgeConfigError> {
        let c: BridgeConfig = hint_runtime::parse_toml(text).unwrap();
        c.routes(&BlimpId::new(own).unwrap())
    }

    /// (stream, key) of every route.
    fn streams(routes: &[super::Route]) -> Vec<(&str, &str)> {
        routes
            .iter()
            .map(|r| (r.stream.as_str(), r.key.as_str()))
            .collect()
    }

    #[test]
    fn a_per_blimp_route_is_one_stream_per_blimp_with_the_blimp_in_its_key() {
        let r = routes(
            r#"
            key_prefix = "hint/lab"
            [[forward]]
            topic = "hint/mocap/pose"
            direction = "out"
            blimps = ["one", "two"]
            [[forward]]
            topic = "hint/cue/direction"
            direction = "in"
            [[forward]]
            topic = "hint/filter/estimate"
            direction = "both"
            "#,
            "three",
        )
        .unwrap();
        assert_eq!(
            streams(&r),
            [
                ("hint/one/mocap/pose", "hint/lab/one/mocap/pose"),
                ("hint/two/mocap/pose", "hint/lab/two/mocap/pose"),
                ("hint/cue/direction", "hint/lab/cue/direction"),
                // No `blimps`: the bridge's own.
                (
                    "hint/three/filter/estimate",
                    "hint/lab/three/filter/estimate"
                ),
            ]
        );
        assert_eq!(r[1].blimp, Some(BlimpId::new("two").unwrap()));
        assert_eq!(r[1].topic, "hint/mocap/pose");
        assert_eq!(r[1].direction, Direction::Out);
        assert_eq!(r[2].blimp, None);
    }

    #[test]
    fn the_configs_blimps_are_the_default_and_a_key_takes_each_blimp() {
        let r = routes(
            r#"
            blimps = ["one", "two", "three"]
            [[forward]]
            topic = "hint/radio/setpoint"
            direction = "out"
            key = "lab7/{blimp}/setpoint"
            [[forward]]
            topic = "hint/push/state"
            direction = "out"
            blimps = ["two"]
            "#,
            "one",
        )
        .unwrap();
        assert_eq!(
            streams(&r),
            [
                ("hint/one/radio/setpoint", "lab7/one/setpoint"),
                ("hint/two/radio/setpoint", "lab7/two/setpoint"),
                ("hint/three/radio/setpoint", "lab7/three/setpoint"),
                ("hint/two/push/state", "hint/lab/two/push/state"),
            ]
        );
    }

    #[test]
    fn one_topic_may_go_out_for_one_blimp_and_come_in_for_another() {
        let r = routes(
            "[[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"out\"\nblimps = [\"one\"]\n\
             [[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"in\"\nblimps = [\"two\"]",
            "one",
        )
        .unwrap();
        assert_eq!(r.len(), 2);
        assert!(r[0].direction.sends() && r[1].direction.receives());
    }

    #[test]
    fn a_lab_wide_topic_may_not_name_blimps() {
        let e = routes(
            "[[forward]]\ntopic = \"hint/cue/direction\"\ndirection = \"in\"\nblimps = [\"one\"]",
            "one",
        )
        .unwrap_err();
        assert!(matches!(e, BridgeConfigError::LabWideWithBlimps { .. }));
        let text = e.to_string();
        assert!(
            text.contains("forward.blimps") && text.contains("hint/cue/direction"),
            "{text}"
        );
        let e = routes(
            "[[forward]]\ntopic = \"hint/radio/estop\"\ndirection = \"both\"\nkey = \"x/{blimp}\"",
            "one",
        )
        .unwrap_err();
        assert!(e.to_string().contains("forward.key"), "{e}");
    }

    #[test]
    fn bad_blimp_lists_are_refused_naming_the_field() {
        let refused = |text: &str, field: &str| {
            let e = routes(text, "one").unwrap_err().to_string();
            assert!(e.contains(field), "{text}: {e}");
        };
        let pose = "[[forward]]\ntopic = \"hint/mocap/pose\"\ndirection = \"out\"\n";
        refused(&format!("{pose}blimps = [\"Two\"]"), "forward.blimps");
        refused(&format!("{pose}blimps = [\"mocap\"]"), "forward.blimps");
        refused(&format!("{pose}blimps = []"), "forward.blimps");
        refused(
            &format!("{pose}blimps = [\"two\", \"two\"]"),
            "forward.blimps",
        );
        refused(&format!("blimps = [\"a/b\"]\n{pose}"), "`blimps`");
        // Two blimps on one fixed key would be one stream on Zenoh.
        let e = routes(
            &format!("{pose}blimps = [\"one\", \"two\"]\nkey = \"hint/lab/pose\""),
            "one",
        )
        .unwrap_err();
        assert!(matches!(e, BridgeConfigError::DuplicateKey { .. }), "{e}");
        // The same blimp's stream twice, once by default and once by name.
        let e = routes(&format!("{pose}{pose}blimps = [\"one\"]"), "one").unwrap_err();
        assert!(
            matches!(e, BridgeConfigError::DuplicateStream { .. }),
            "{e}"
        );
    }
}
