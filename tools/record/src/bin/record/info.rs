//! `hint-record info`: what a recording holds.

use anyhow::Result;
use hint_record::file;
use std::collections::BTreeMap;

/// `hint-record info`: channels, counts, metadata and drops, as text or JSON.
pub fn info_command(path: &std::path::Path, as_json: bool) -> Result<()> {
    let recording = file::read(path)?;
    let mut counts: BTreeMap<&str, (u64, &str)> = BTreeMap::new();
    for m in &recording.messages {
        let e = counts
            .entry(m.topic.as_str())
            .or_insert((0, m.schema_name.as_str()));
        e.0 += 1;
    }
    let log_times = || recording.messages.iter().map(|m| m.log_time);
    let first = log_times().min().unwrap_or(0);
    let last = log_times().max().unwrap_or(0);
    if as_json {
        let value = serde_json::json!({
            "messages": recording.messages.len(),
            "duration_s": (last - first) as f64 / 1e9,
            "topics": counts.iter().map(|(t, (n, s))| (t.to_string(), serde_json::json!({"messages": n, "schema": s}))).collect::<serde_json::Map<_, _>>(),
            "metadata": recording.metadata,
            "truncated": recording.truncated,
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    println!(
        "{}: {} messages over {:.1} s",
        path.display(),
        recording.messages.len(),
        (last - first) as f64 / 1e9
    );
    for (topic, (n, schema)) in &counts {
        println!("  {topic:<28} {n:>8}  {schema}");
    }
    for (name, entries) in &recording.metadata {
        let keys: Vec<&str> = entries.keys().map(|k| k.as_str()).collect();
        println!("  metadata {name}: {}", keys.join(", "));
    }
    if let Some(d) = recording.metadata.get("hint.drops") {
        for (topic, counts) in d {
            println!("  drops {topic}: {counts}");
        }
    }
    if let Some(why) = &recording.truncated {
        println!(
            "  the file ends early (recorder killed?): read up to the last complete chunk ({why})"
        );
    }
    Ok(())
}
