//! The channels HINT shows in MCAP files and in Foxglove, and how each
//! message becomes frames on them. The recorder and the live server both
//! use this, so a file and the live view have the same channels.
//!
//! Channel names start with `/` as Foxglove's message paths expect
//! (`/hint/filter/estimate.posterior[0]`); [`hint_topic`] takes it off.
//!
//! - One JSON channel per HINT topic, named as the topic, with a JSON Schema
//!   of its type (`hint.Pose`, ...): every field plots in Foxglove.
//! - `/foxglove/scene` (`foxglove.SceneUpdate`): goals, obstacles, blimp,
//!   trail, the committed LDS field as arrows.
//! - `/foxglove/blimp_pose` (`foxglove.PoseInFrame`): every tracked pose.
//! - `/foxglove/log` (`foxglove.Log`): hints, transcripts, e-stops as log lines.
//! - `/foxglove/drops` (JSON): what the observer received, lost and found
//!   invalid per topic, once a second.

use crate::clock::WallClock;
use crate::scene::{SceneView, FRAME};
use foxglove::messages::{Log, PoseInFrame, Quaternion, SceneUpdate, Timestamp, Vector3};
use foxglove::Encode;
use hint_intent::SceneFile;
use hint_msgs::topics::{visit_all, TopicVisitor};
use hint_msgs::{DirectionalHint, EStop, Estimate, Message, Pose, Topic, Transcript};
use hint_observe::{json, Observed, TapStats};
use serde_json::json;
use std::collections::HashMap;

pub const SCENE: &str = "/foxglove/scene";
pub const BLIMP_POSE: &str = "/foxglove/blimp_pose";
pub const LOG: &str = "/foxglove/log";
pub const DROPS: &str = "/foxglove/drops";
/// Schema name prefix of the HINT topics' JSON channels ("hint.Pose").
pub const HINT_SCHEMA_PREFIX: &str = "hint.";
/// Redraw goals, obstacles and the field at least this often, so a viewer
/// that joins late gets them.
const LAYOUT_PERIOD_NS: u64 = 1_000_000_000;

/// One channel: topic, encodings and schema.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub topic: String,
    pub message_encoding: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema_data: Vec<u8>,
}

impl ChannelSpec {
    fn foxglove<T: Encode>(topic: &str) -> Self {
        let schema = T::get_schema().expect("well-known types have schemas");
        Self {
            topic: topic.into(),
            message_encoding: T::get_message_encoding(),
            schema_name: schema.name,
            schema_encoding: schema.encoding,
            schema_data: schema.data.into_owned(),
        }
    }

    fn json(topic: &str, schema_name: String, schema: &serde_json::Value) -> Self {
        Self {
            topic: topic.into(),
            message_encoding: "json".into(),
            schema_name,
            schema_encoding: "jsonschema".into(),
            schema_data: serde_json::to_vec(schema).unwrap_or_default(),
        }
    }

    /// Whether this channel carries a HINT topic as JSON (what replay republishes).
    pub fn is_hint_topic(&self) -> bool {
        self.message_encoding == "json" && self.schema_name.starts_with(HINT_SCHEMA_PREFIX)
    }
}

/// The HINT topic a channel carries ("/hint/mocap/pose" → "hint/mocap/pose").
pub fn hint_topic(channel_topic: &str) -> &str {
    channel_topic.strip_prefix('/').unwrap_or(channel_topic)
}

/// One message for one channel. Times are wall-clock ns.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub channel: usize,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// Turns observed messages into frames on the [`ChannelSpec`]s.
pub struct Translator {
    channels: Vec<ChannelSpec>,
    by_topic: HashMap<String, usize>,
    scene: SceneView,
    clock: WallClock,
    last_layout_ns: u64,
    /// The filter's task counter last seen: a change is a task boundary.
    last_task: Option<u64>,
}

fn encode<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::new();
    // Encoding into a Vec cannot run out of room.
    let _ = msg.encode(&mut buf);
    buf
}

fn timestamp(wall_ns: u64) -> Timestamp {
    Timestamp::new(
        (wall_ns / 1_000_000_000) as u32,
        (wall_ns % 1_000_000_000) as u32,
    )
}

impl Translator {
    /// Channels for every HINT topic that `select` accepts, plus the derived ones.
    pub fn new(scene: Option<&SceneFile>, clock: WallClock, select: impl Fn(&str) -> bool) -> Self {
        struct Specs<F>(Vec<ChannelSpec>, F);
        impl<F: Fn(&str) -> bool> TopicVisitor for Specs<F> {
            fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
                if !(self.1)(topic.name) {
                    return;
                }
                match json::schema::<T>() {
                    Ok(schema) => self.0.push(ChannelSpec::json(
                        &format!("/{}", topic.name),
                        format!("{HINT_SCHEMA_PREFIX}{}", T::KIND),
                        &schema,
                    )),
                    Err(e) => {
                        tracing::warn!(topic = topic.name, %e, "topic not shown: no JSON encoding")
                    }
                }
            }
        }
        let mut specs = Specs(Vec::new(), select);
        visit_all(&mut specs);
        let mut channels = specs.0;
        channels.push(ChannelSpec::foxglove::<SceneUpdate>(SCENE));
        channels.push(ChannelSpec::foxglove::<PoseInFrame>(BLIMP_POSE));
        channels.push(ChannelSpec::foxglove::<Log>(LOG));
        let drops_schema = json!({
            "type": "object", "title": "observer.Drops",
            "properties": {"topics": {"type": "object"}, "lost": {"type": "integer"}, "invalid": {"type": "integer"}}
        });
        channels.push(ChannelSpec::json(
            DROPS,
            "observer.Drops".into(),
            &drops_schema,
        ));
        let by_topic = channels
            .iter()
            .enumerate()
            .map(|(i, c)| (c.topic.clone(), i))
            .collect();
        Self {
            channels,
            by_topic,
            scene: SceneView::new(scene),
            clock,
            last_layout_ns: 0,
            last_task: None,
        }
    }

    pub fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    pub fn clock(&self) -> WallClock {
        self.clock
    }

    fn frame(&self, topic: &str, log_time: u64, publish_time: u64, data: Vec<u8>) -> Option<Frame> {
        Some(Frame {
            channel: *self.by_topic.get(topic)?,
            log_time,
            publish_time,
            data,
        })
    }

    /// The scene as it stands (goals and obstacles before any message).
    pub fn layout(&mut self, now_wall: u64) -> Vec<Frame> {
        self.last_layout_ns = now_wall;
        let update = self.scene.layout_update(timestamp(now_wall));
        self.frame(SCENE, now_wall, now_wall, encode(&update))
            .into_iter()
            .collect()
    }

    /// The frames one observed message makes: its JSON on its topic's
    /// channel, and whatever it changes in the derived channels. An invalid
    /// message gives none (the caller counts it).
    pub fn translate(&mut self, obs: &Observed) -> Vec<Frame> {
        let mut out = Vec::new();
        if !obs.valid {
            return out;
        }
        let log_time = self.clock.wall(obs.received_ns);
        let publish_time = self.clock.wall(obs.header().stamp_ns);
        if let Ok(value) = obs.message.to_json() {
            if let Some(f) = self.frame(
                &format!("/{}", obs.topic),
                log_time,
                publish_time,
                value.to_string().into_bytes(),
            ) {
                out.push(f);
            }
        }
        let stamp = timestamp(publish_time);
        if let Some(pose) = obs.downcast::<Pose>() {
            if self.scene.observe_pose(pose) {
                let update = self.scene.blimp_update(stamp);
                out.extend(self.frame(SCENE, log_time, publish_time, encode(&update)));
            }
            if pose.is_tracked() {
                out.extend(self.frame(
                    BLIMP_POSE,
                    log_time,
                    publish_time,
                    encode(&pose_in_frame(pose, stamp)),
                ));
            }
        } else if let Some(estimate) = obs.downcast::<Estimate>() {
            self.scene.observe_estimate(estimate);
            // Heartbeats repeat the estimate at 10 Hz; redraw only on evidence or once a second.
            if estimate.evidence_kind != 0
                || log_time.saturating_sub(self.last_layout_ns) >= LAYOUT_PERIOD_NS
            {
                self.last_layout_ns = log_time;
                let update = self.scene.layout_update(stamp);
                out.extend(self.frame(SCENE, log_time, publish_time, encode(&update)));
            }
        }
        let task_began = obs.downcast::<Estimate>().and_then(|e| {
            let began = self.last_task.is_some_and(|t| t != e.task);
            self.last_task = Some(e.task);
            began.then(|| {
                format!(
                    "task {} began: the goals are back to the scene prior",
                    e.task
                )
            })
        });
        if let Some(line) = task_began.or_else(|| log_line(obs)) {
            let log = Log {
                timestamp: Some(stamp),
                level: foxglove::messages::log::Level::Info as i32,
                message: line,
                name: obs.topic.into(),
                file: String::new(),
                line: 0,
            };
            out.extend(self.frame(LOG, log_time, publish_time, encode(&log)));
        }
        out
    }

    /// The observer's drop counts as a frame on `foxglove/drops`.
    pub fn drops(&self, stats: &[TapStats], now_wall: u64) -> Vec<Frame> {
        let topics: serde_json::Map<String, serde_json::Value> = stats
            .iter()
            .map(|s| {
                (
                    s.topic.name.to_string(),
                    json!({"received": s.received, "lost": s.lost, "invalid": s.invalid}),
                )
            })
            .collect();
        let value = json!({
            "topics": topics,
            "lost": stats.iter().map(|s| s.lost).sum::<u64>(),
            "invalid": stats.iter().map(|s| s.invalid).sum::<u64>(),
        });
        self.frame(DROPS, now_wall, now_wall, value.to_string().into_bytes())
            .into_iter()
            .collect()
    }
}

fn pose_in_frame(pose: &Pose, stamp: Timestamp) -> PoseInFrame {
    let h = pose.heading;
    PoseInFrame {
        timestamp: Some(stamp),
        frame_id: FRAME.into(),
        pose: Some(foxglove::messages::Pose {
            position: Some(Vector3 {
                x: pose.position[0],
                y: pose.position[1],
                z: pose.position[2],
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: (h / 2.0).sin(),
                w: (h / 2.0).cos(),
            }),
        }),
    }
}

/// A line for the hint log, for the messages a person wants to read.
fn log_line(obs: &Observed) -> Option<String> {
    if let Some(h) = obs.downcast::<DirectionalHint>() {
        let source = h
            .source()
            .map(|s| format!("{s:?}"))
            .unwrap_or_else(|_| "?".into());
        let decoder = h.decoder.as_str().unwrap_or("?");
        return Some(format!(
            "hint {} from {source} ({decoder}): direction ({:.2}, {:.2}) at ({:.2}, {:.2}), heading {:.0}°, confidence {:.2}",
            h.hint_id, h.direction[0], h.direction[1], h.position[0], h.position[1],
            h.heading.to_degrees(), h.confidence
        ));
    }
    if let Some(t) = obs.downcast::<Transcript>() {
        return Some(format!(
            "heard {:?} ({}, confidence {:.2}{})",
            t.text.as_str().unwrap_or("?"),
            t.decoder.as_str().unwrap_or("?"),
            t.confidence,
            if t.produced_hint == 1 {
                ", hint sent"
            } else {
                ""
            }
        ));
    }
    if let Some(e) = obs.downcast::<EStop>() {
        return Some(format!(
            "e-stop {} by {}: {}",
            if e.is_engaged() { "ENGAGED" } else { "reset" },
            e.requester.as_str().unwrap_or("?"),
            e.reason.as_str().unwrap_or("?")
        ));
    }
    None
}
