//! A JSON Schema read off an example value: the field names and types are
//! exactly what the serializer writes, so schema and messages cannot drift.

use serde_json::{json, Map, Value};

/// The schema of `example`: objects with their properties (all required),
/// arrays with the item schema of their first element and their length,
/// integers apart from numbers (Foxglove plots both).
pub fn schema_from_example(title: &str, example: &Value) -> Value {
    let mut schema = infer(example);
    if let Value::Object(m) = &mut schema {
        m.insert(
            "$schema".into(),
            json!("https://json-schema.org/draft/2020-12/schema"),
        );
        m.insert("title".into(), json!(title));
    }
    schema
}

fn infer(value: &Value) -> Value {
    match value {
        Value::Null => json!({}),
        Value::Bool(_) => json!({"type": "boolean"}),
        Value::Number(n) if n.is_f64() => json!({"type": "number"}),
        Value::Number(_) => json!({"type": "integer"}),
        Value::String(_) => json!({"type": "string"}),
        Value::Array(items) => {
            let item = items.first().map(infer).unwrap_or_else(|| json!({}));
            json!({"type": "array", "items": item, "maxItems": items.len()})
        }
        Value::Object(fields) => {
            let properties: Map<String, Value> =
                fields.iter().map(|(k, v)| (k.clone(), infer(v))).collect();
            let required: Vec<&String> = fields.keys().collect();
            json!({"type": "object", "properties": properties, "required": required})
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_integers_strings_and_lists_get_their_own_types() {
        let s = schema_from_example("T", &json!({"a": 1.0, "n": 3, "s": "x", "l": [0.5, 1.5]}));
        assert_eq!(s["title"], "T");
        assert_eq!(s["properties"]["a"]["type"], "number");
        assert_eq!(s["properties"]["n"]["type"], "integer");
        assert_eq!(s["properties"]["s"]["type"], "string");
        assert_eq!(s["properties"]["l"]["items"]["type"], "number");
        assert_eq!(s["properties"]["l"]["maxItems"], 2);
    }
}
