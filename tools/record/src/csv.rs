//! `hint-record export --csv`: one CSV file per HINT topic, a column per
//! field (nested fields as `header.seq`, arrays as `position[0]`), for
//! spreadsheets and pandas.

use crate::file::Recording;
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `<dir>/<topic with / as _>.csv` per HINT topic; returns the files and their row counts.
pub fn export(recording: &Recording, dir: &Path) -> std::io::Result<Vec<(PathBuf, usize)>> {
    std::fs::create_dir_all(dir)?;
    let mut tables: BTreeMap<&str, (Vec<String>, Vec<Vec<String>>)> = BTreeMap::new();
    for m in &recording.messages {
        if m.message_encoding != "json"
            || !m
                .schema_name
                .starts_with(crate::channels::HINT_SCHEMA_PREFIX)
        {
            continue;
        }
        let Ok(value) = serde_json::from_slice::<Value>(&m.data) else {
            continue;
        };
        let mut cells = vec![
            ("log_time_ns".to_string(), m.log_time.to_string()),
            ("publish_time_ns".to_string(), m.publish_time.to_string()),
        ];
        flatten("", &value, &mut cells);
        let table = tables.entry(m.topic.as_str()).or_default();
        if table.0.is_empty() {
            table.0 = cells.iter().map(|(k, _)| k.clone()).collect();
        }
        // Columns come from the first row; every row of a topic has the same fields.
        let row = table
            .0
            .iter()
            .map(|col| {
                cells
                    .iter()
                    .find(|(k, _)| k == col)
                    .map(|(_, v)| v.clone())
                    .unwrap_or_default()
            })
            .collect();
        table.1.push(row);
    }
    let mut written = Vec::new();
    for (topic, (columns, rows)) in tables {
        let path = dir.join(format!(
            "{}.csv",
            crate::channels::hint_topic(topic).replace('/', "_")
        ));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(
            f,
            "{}",
            columns
                .iter()
                .map(|c| quote(c))
                .collect::<Vec<_>>()
                .join(",")
        )?;
        for row in &rows {
            writeln!(
                f,
                "{}",
                row.iter().map(|c| quote(c)).collect::<Vec<_>>().join(",")
            )?;
        }
        f.flush()?;
        written.push((path, rows.len()));
    }
    Ok(written)
}

fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, String)>) {
    match value {
        Value::Object(fields) => {
            for (k, v) in fields {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), v, out);
            }
        }
        Value::String(s) => out.push((prefix.into(), s.clone())),
        Value::Null => out.push((prefix.into(), String::new())),
        other => out.push((prefix.into(), other.to_string())),
    }
}

/// RFC 4180: quote a cell with a comma, quote or line break; double the quotes.
fn quote(cell: &str) -> String {
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_fields_become_dotted_and_indexed_columns() {
        let mut out = Vec::new();
        flatten(
            "",
            &serde_json::json!({"header": {"seq": 3}, "position": [1.5, 2.0], "text": "go, left"}),
            &mut out,
        );
        let keys: Vec<&str> = out.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["header.seq", "position[0]", "position[1]", "text"]);
        assert_eq!(quote(&out[3].1), "\"go, left\"");
    }
}
