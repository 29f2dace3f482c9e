//! The run's summary as a table, JSON or CSV, and the live table.

use crate::budget::Verdict;
use crate::histogram::Quantiles;
use crate::hops::Hop;
use crate::overhead::Overhead;
use crate::traffic::{PublisherCount, TopicSummary};
use crate::watch::LabWatch;
use serde::Serialize;
use std::fmt::Write;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Table,
    Json,
    Csv,
}

#[derive(Debug, Clone, Serialize)]
pub struct HopRow {
    pub hop: Hop,
    pub label: &'static str,
    #[serde(flatten)]
    pub quantiles: Quantiles,
}

#[derive(Debug, Clone, Serialize)]
pub struct PublisherRow {
    /// Hex, as the logs print it.
    pub publisher_id: String,
    #[serde(flatten)]
    pub count: PublisherCount,
}

#[derive(Debug, Clone, Serialize)]
pub struct TopicRow {
    pub topic: &'static str,
    #[serde(flatten)]
    pub summary: TopicSummary,
    pub per_publisher: Vec<PublisherRow>,
}

/// Everything a run measured.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub domain: String,
    pub duration_s: f64,
    pub hops: Vec<HopRow>,
    pub topics: Vec<TopicRow>,
    /// Messages that failed validation (counted, never timed).
    pub invalid: u64,
    pub budgets: Vec<Verdict>,
    pub overhead: Overhead,
}

impl Summary {
    pub fn new(domain: &str, watch: &LabWatch, budgets: Vec<Verdict>, overhead: Overhead) -> Self {
        Self {
            domain: domain.into(),
            duration_s: overhead.wall_s,
            hops: hop_rows(watch),
            topics: watch
                .topics()
                .map(|(topic, t)| TopicRow {
                    topic,
                    summary: t.summary(),
                    per_publisher: t
                        .publishers()
                        .map(|(id, count)| PublisherRow {
                            publisher_id: format!("{id:016x}"),
                            count: *count,
                        })
                        .collect(),
                })
                .collect(),
            invalid: watch.invalid,
            budgets,
            overhead,
        }
    }

    pub fn render(&self, format: Format) -> String {
        match format {
            Format::Table => self.table(),
            Format::Json => {
                serde_json::to_string_pretty(self).expect("a summary is plain data") + "\n"
            }
            Format::Csv => self.csv(),
        }
    }

    /// Markdown tables: hops, topics, budgets, overhead.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "hint-latency on domain {} for {:.1} s\n",
            self.domain, self.duration_s
        );
        out.push_str(&hop_table(&self.hops));
        out.push('\n');
        out.push_str("| topic | n | rate Hz | interval ms | jitter ms | max gap ms | delivery p50 µs | delivery p99 µs | lost | publishers |\n");
        out.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for t in &self.topics {
            let s = &t.summary;
            let _ = writeln!(
                out,
                "| {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} |",
                t.topic,
                s.received,
                s.rate_hz,
                opt(s.interval_mean_ms, 2),
                opt(s.jitter_ms, 2),
                opt(s.interval_max_ms, 1),
                opt(s.delivery.map(|d| d.p50_us), 1),
                opt(s.delivery.map(|d| d.p99_us), 1),
                s.lost,
                s.publishers
            );
        }
        if self.invalid > 0 {
            let _ = writeln!(
                out,
                "\n{} invalid message(s) dropped (counted, not timed)",
                self.invalid
            );
        }
        if !self.budgets.is_empty() {
            out.push('\n');
            for v in &self.budgets {
                let _ = writeln!(
                    out,
                    "budget {}: {}",
                    if v.held { "held" } else { "BROKEN" },
                    v.describe()
                );
            }
        }
        let o = &self.overhead;
        let _ = writeln!(
            out,
            "\nown overhead: {:.1} ms CPU in {:.1} s ({:.2} % of one core), {} wake-ups, {} messages",
            o.cpu_ms, o.wall_s, o.cpu_percent, o.wakeups, o.messages
        );
        out
    }

    /// One CSV with a `kind` column (hop, topic, budget) and the union of the columns.
    pub fn csv(&self) -> String {
        let mut out = String::from(
            "kind,name,n,p50_us,p90_us,p99_us,p999_us,max_us,rate_hz,jitter_ms,lost,limit_us,held\n",
        );
        let f = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_default();
        for h in &self.hops {
            let q = &h.quantiles;
            let _ = writeln!(out, "hop,{},{},{},,,,,", h.hop.id(), q.n, cells(q, ",", 3));
        }
        for t in &self.topics {
            let s = &t.summary;
            let d = s.delivery;
            let _ = writeln!(
                out,
                "topic,{},{},{},{},{},{},{},{:.3},{},{},,",
                t.topic,
                s.received,
                f(d.map(|d| d.p50_us)),
                f(d.map(|d| d.p90_us)),
                f(d.map(|d| d.p99_us)),
                f(d.map(|d| d.p999_us)),
                f(d.map(|d| d.max_us)),
                s.rate_hz,
                f(s.jitter_ms),
                s.lost
            );
        }
        for v in &self.budgets {
            let _ = writeln!(
                out,
                "budget,{}:{},,,,,,,,,,{:.3},{}",
                v.hop.id(),
                v.quantile.name(),
                v.limit_us,
                v.held
            );
        }
        out
    }
}

/// Every hop seen so far, in [`Hop::ALL`] order.
fn hop_rows(watch: &LabWatch) -> Vec<HopRow> {
    watch
        .hops
        .measured()
        .into_iter()
        .map(|(hop, quantiles)| HopRow {
            hop,
            label: hop.label(),
            quantiles,
        })
        .collect()
}

/// The hop table in µs, as both the live view and the summary print it.
pub fn hop_table(hops: &[HopRow]) -> String {
    let mut out = String::from("| hop | id | n | p50 µs | p90 µs | p99 µs | p99.9 µs | max µs |\n|---|---|---|---|---|---|---|---|\n");
    if hops.is_empty() {
        out.push_str("| (no hop seen yet) | | 0 | | | | | |\n");
    }
    for h in hops {
        let q = &h.quantiles;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            h.label,
            h.hop.id(),
            q.n,
            cells(q, " | ", 1)
        );
    }
    out
}

/// The live view, once a second: every hop so far, and each topic's rate over the last second.
pub fn live_table(watch: &mut LabWatch, elapsed_s: f64, window_s: f64) -> String {
    let mut out = format!("hint-latency: {elapsed_s:.0} s\n\n");
    out.push_str(&hop_table(&hop_rows(watch)));
    out.push_str("\n| topic | Hz (last s) | n | lost |\n|---|---|---|---|\n");
    for (name, t) in watch.topics_mut() {
        let n = t.take_window();
        let _ = writeln!(
            out,
            "| {name} | {:.1} | {} | {} |",
            n as f64 / window_s.max(1e-3),
            t.received,
            t.lost()
        );
    }
    out
}

/// p50, p90, p99, p99.9 and max in µs, joined by `sep`.
fn cells(q: &Quantiles, sep: &str, decimals: usize) -> String {
    [q.p50_us, q.p90_us, q.p99_us, q.p999_us, q.max_us]
        .map(|v| format!("{v:.decimals$}"))
        .join(sep)
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map(|v| format!("{v:.decimals$}"))
        .unwrap_or_else(|| "–".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::budget::Budget;
    use crate::watch::Seen;
    use hint_msgs::{Header, Pose};

    fn summary() -> Summary {
        let mut w = LabWatch::with_topics(["hint/mocap/pose", "hint/cue/direction"]);
        for seq in [0u64, 1, 3] {
            let mut p = Pose::tracked([0.0; 3], [0.0; 3], 0.0);
            p.header = Header {
                seq,
                stamp_ns: 2_000_000 + seq * 8_000_000,
                source_stamp_ns: 1_000_000 + seq * 8_000_000,
                publisher_id: 5,
            };
            w.observe(Seen::message(
                "hint/mocap/pose",
                p.header.stamp_ns + 40_000,
                &p,
            ));
        }
        let budgets = vec![Budget::parse_flag("mocap_to_pose:p99=0.5ms")
            .unwrap()
            .check(w.hop(Hop::MocapToPose).as_ref())];
        Summary::new("demo", &w, budgets, Overhead::default())
    }

    #[test]
    fn json_csv_and_table_carry_the_same_figures() {
        let s = summary();
        let json: serde_json::Value = serde_json::from_str(&s.render(Format::Json)).unwrap();
        assert_eq!(json["hops"][0]["hop"], "mocap_to_pose");
        assert_eq!(json["hops"][0]["n"], 3);
        assert_eq!(json["topics"][0]["lost"], 1);
        assert_eq!(
            json["topics"][0]["per_publisher"][0]["publisher_id"],
            "0000000000000005"
        );
        assert_eq!(json["topics"][1]["received"], 0, "a silent topic is listed");
        assert_eq!(json["budgets"][0]["held"], false);
        assert_eq!(json["budgets"][0]["quantile"], "p99");

        let csv = s.render(Format::Csv);
        let widths: Vec<usize> = csv.lines().map(|l| l.split(',').count()).collect();
        assert!(widths.iter().all(|w| *w == widths[0]), "ragged CSV:\n{csv}");
        assert!(csv.contains("\nhop,mocap_to_pose,3,1000."), "{csv}");
        assert!(csv.contains("\nbudget,mocap_to_pose:p99,"), "{csv}");

        let table = s.render(Format::Table);
        assert!(
            table.contains("| mocap frame → pose | mocap_to_pose | 3 | 1000."),
            "{table}"
        );
        assert!(table.contains("budget BROKEN"), "{table}");
    }
}
