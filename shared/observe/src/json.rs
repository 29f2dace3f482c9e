//! Every HINT message as JSON and back, and a JSON Schema per type.
//!
//! The functions are generic over [`Message`] so a [`TopicVisitor`](hint_msgs::topics::TopicVisitor)
//! can call them for whatever type it is handed; they dispatch to the
//! message types that have serde (hint-msgs' `serde` feature). A type
//! missing from [`for_each_known_type`] gives [`JsonError::Unsupported`]
//! (and a test fails, see below), never a wrong encoding.

use hint_msgs::{
    Attention, DirectionalHint, EStop, Estimate, Impulse, Message, NamedGoal, Pose, PushIncrement,
    PushState, Question, Setpoint, Spoken, Transcript,
};
use serde_json::Value;
use std::any::{Any, TypeId};

#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    #[error("no JSON encoding for message type {kind}")]
    Unsupported { kind: &'static str },
    #[error("not a valid {kind}: {source}")]
    Decode {
        kind: &'static str,
        #[source]
        source: serde_json::Error,
    },
}

/// Calls `$action!(Type)` for every message type with a JSON encoding.
macro_rules! for_each_known_type {
    ($action:ident) => {
        $action!(Pose);
        $action!(PushIncrement);
        $action!(PushState);
        $action!(DirectionalHint);
        $action!(Transcript);
        $action!(Estimate);
        $action!(Setpoint);
        $action!(EStop);
        $action!(Impulse);
        $action!(Attention);
        $action!(Question);
        $action!(NamedGoal);
        $action!(Spoken);
    };
}

/// `msg` as a JSON object (field names as in hint-msgs; text as strings,
/// codes as numbers; a NaN, which JSON cannot hold, as null).
pub fn to_json<T: Message>(msg: &T) -> Result<Value, JsonError> {
    let any = msg as &dyn Any;
    macro_rules! encode {
        ($t:ty) => {
            if let Some(m) = any.downcast_ref::<$t>() {
                return Ok(serde_json::to_value(m).unwrap_or(Value::Null));
            }
        };
    }
    for_each_known_type!(encode);
    Err(JsonError::Unsupported { kind: T::KIND })
}

/// The message `value` encodes (as [`to_json`] wrote it). Not validated:
/// the caller decides whether an invalid message is dropped or published.
pub fn from_json<T: Message>(value: &Value) -> Result<T, JsonError> {
    macro_rules! decode {
        ($t:ty) => {
            if TypeId::of::<T>() == TypeId::of::<$t>() {
                let m: $t =
                    serde_json::from_value(value.clone()).map_err(|source| JsonError::Decode {
                        kind: T::KIND,
                        source,
                    })?;
                let boxed: Box<dyn Any> = Box::new(m);
                return Ok(*boxed.downcast::<T>().expect("TypeId matched"));
            }
        };
    }
    for_each_known_type!(decode);
    Err(JsonError::Unsupported { kind: T::KIND })
}

/// A JSON Schema (draft 2020-12) of `T`'s encoding, titled with its kind.
pub fn schema<T: Message>() -> Result<Value, JsonError> {
    macro_rules! example {
        ($t:ty) => {
            if TypeId::of::<T>() == TypeId::of::<$t>() {
                // SAFETY: every message type is plain numbers and byte arrays
                // (codes are u8, not enums: see hint-msgs' crate doc), so all
                // zero bytes is a value of it.
                let zero: $t = unsafe { core::mem::zeroed() };
                let value = serde_json::to_value(zero).unwrap_or(Value::Null);
                return Ok(crate::schema_from_example(T::KIND, &value));
            }
        };
    }
    for_each_known_type!(example);
    Err(JsonError::Unsupported { kind: T::KIND })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_msgs::topics::{visit_all, TopicVisitor};
    use hint_msgs::{HintSource, Label, Topic};

    #[test]
    fn every_topic_has_a_json_encoding_and_a_schema() {
        struct Check;
        impl TopicVisitor for Check {
            fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
                let s = schema::<T>().unwrap_or_else(|e| panic!("{}: {e}", topic.name));
                assert_eq!(s["type"], "object", "{}", topic.name);
                assert!(s["properties"]["header"]["properties"]["stamp_ns"].is_object());
            }
        }
        visit_all(&mut Check);
    }

    #[test]
    fn a_hint_round_trips_through_json() {
        let decoder = Label::new("decoder", "vosk-ko").unwrap();
        let mut h = DirectionalHint::new(
            HintSource::Voice,
            decoder,
            4,
            [0.0, 1.0],
            [1.0, 2.0],
            0.5,
            0.9,
        );
        h.header.seq = 7;
        let v = to_json(&h).unwrap();
        assert_eq!(v["decoder"], "vosk-ko");
        assert_eq!(v["header"]["seq"], 7);
        assert_eq!(from_json::<DirectionalHint>(&v).unwrap(), h);
    }

    #[test]
    fn a_push_increment_round_trips_with_all_its_samples() {
        let samples: Vec<_> = (0..12)
            .map(|i| hint_msgs::PushSample {
                stamp_ns: 100 + i,
                position: [i as f64 * 0.01, 0.0],
                velocity: [0.3, 0.0],
            })
            .collect();
        let inc = PushIncrement::new(3, 600, 12, &samples, false).unwrap();
        let back: PushIncrement = from_json(&to_json(&inc).unwrap()).unwrap();
        assert_eq!(back, inc);
    }

    #[test]
    fn a_mistyped_field_is_a_decode_error_naming_the_kind() {
        let mut v = to_json(&Pose::tracked([1.0, 2.0, 0.5], [0.0; 3], 0.0)).unwrap();
        v["heading"] = Value::String("north".into());
        let err = from_json::<Pose>(&v).unwrap_err();
        assert!(err.to_string().starts_with("not a valid Pose"), "{err}");
    }
}
