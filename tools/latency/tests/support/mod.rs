//! Reading hint-latency's JSON summary in tests.

use serde_json::Value;

fn find<'a>(summary: &'a Value, list: &str, key: &str, name: &str) -> &'a Value {
    summary[list]
        .as_array()
        .unwrap_or_else(|| panic!("no {list} in {summary:#}"))
        .iter()
        .find(|row| row[key] == name)
        .unwrap_or_else(|| panic!("no {name} in {list}: {summary:#}"))
}

/// A hop's row by id (`mocap_to_setpoint`).
pub fn hop<'a>(summary: &'a Value, id: &str) -> &'a Value {
    find(summary, "hops", "hop", id)
}

/// A topic's row by name (`hint/mocap/pose`).
pub fn topic<'a>(summary: &'a Value, name: &str) -> &'a Value {
    find(summary, "topics", "topic", name)
}
