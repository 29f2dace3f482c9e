//! The lab's graph as data: every process that joins a lab's bus, the topics
//! it publishes and subscribes to, and what a deploy file must give it.
//!
//! Read off each service's `main` (its `publisher`, `subscriber`,
//! `publisher_for`, `subscriber_for` calls), not off a document: the process
//! table in `shared/msgs/README.md` is checked against this one by a test, and
//! `tests/deploy_configs.rs` checks every supervisord config and systemd unit
//! against it.
//!
//! Topics are named by [`Topic::name`](crate::Topic), the blimp-independent
//! form (`hint/mocap/pose`, never `hint/two/mocap/pose`): which blimp a
//! process serves is its `--blimp`, not part of its graph. [`allows`] also
//! takes a per-blimp service name and drops the blimp id before comparing.
//!
//! Not listed: processes that never join a lab's domain (`hint-bus-bench`
//! and `hint-bus-fixture` open domains of their own, `hint-bus` only sweeps,
//! `hint-experiment` and `hint-filter replay` have no bus at all).

use crate::topics::{self, ALL_NAMES};
use crate::Scope;

/// Which way a port carries messages, seen from the process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    Publishes,
    Subscribes,
}

/// How a process comes to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Launched by a deploy file (supervisord, systemd), restarted when it dies.
    Service,
    /// Run by hand at a workstation; no deploy file launches it.
    Tool,
}

/// A kind of lab a deploy config can bring up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabKind {
    /// Simulated world and person: `hint-sim` makes the poses,
    /// `hint-participant` gives the cues and the shoves.
    Sim,
    /// Motion capture and people: `hint-mocap` makes the poses, voice and
    /// gestures give the cues.
    Real,
}

/// In a port list: every topic of [`topics`], for tools that record, show
/// or forward them all.
pub const EVERY_TOPIC: &str = "*";

/// One process of the lab and its ports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Process {
    /// The binary, and its subcommand where the binary has several with
    /// different ports (`hint-radio run` vs `hint-radio estop`) or where
    /// only one touches the bus (`hint-filter run`).
    pub name: &'static str,
    pub role: Role,
    /// Topic names ([`Topic::name`](crate::Topic)), or [`EVERY_TOPIC`].
    pub publishes: &'static [&'static str],
    pub subscribes: &'static [&'static str],
    /// One process per blimp (its `--blimp`); else one serves the whole lab.
    pub per_blimp: bool,
    /// Flags a deploy file must pass: those the binary refuses to start
    /// without, and those without which a restarted service is unsafe.
    pub launch_flags: &'static [&'static str],
    /// The kinds of lab that cannot run without this process.
    pub needed_by: &'static [LabKind],
}

impl Process {
    /// The executable's name: `hint-radio` for `hint-radio estop`.
    pub fn binary(&self) -> &'static str {
        self.name.split(' ').next().unwrap_or(self.name)
    }

    /// The subcommand that selects this process, if the name has one.
    pub fn subcommand(&self) -> Option<&'static str> {
        self.name.split_once(' ').map(|(_, sub)| sub)
    }

    /// The ports of one direction.
    pub fn ports(&self, dir: Direction) -> &'static [&'static str] {
        match dir {
            Direction::Publishes => self.publishes,
            Direction::Subscribes => self.subscribes,
        }
    }
}

const BOTH: &[LabKind] = &[LabKind::Sim, LabKind::Real];

pub const PROCESSES: &[Process] = &[
    Process {
        name: "hint-sim",
        role: Role::Service,
        publishes: &[topics::POSE.name],
        subscribes: &[topics::SETPOINT.name, topics::SIM_IMPULSE.name],
        per_blimp: false,
        launch_flags: &["--scene"],
        needed_by: &[LabKind::Sim],
    },
    Process {
        name: "hint-mocap",
        role: Role::Service,
        publishes: &[topics::POSE.name],
        subscribes: &[],
        per_blimp: false,
        // It exits without one: Motive's address and the rigid bodies live there.
        launch_flags: &["--config"],
        needed_by: &[LabKind::Real],
    },
    Process {
        name: "hint-push",
        role: Role::Service,
        publishes: &[topics::PUSH_INCREMENT.name, topics::PUSH_STATE.name],
        subscribes: &[topics::POSE.name, topics::SETPOINT.name],
        per_blimp: true,
        launch_flags: &[],
        needed_by: BOTH,
    },
    Process {
        name: "hint-attention",
        role: Role::Service,
        publishes: &[topics::ROUTED_HINT.name, topics::ATTENTION.name],
        subscribes: &[
            topics::DIRECTIONAL_HINT.name,
            topics::PUSH_STATE.name,
            topics::POSE.name,
        ],
        per_blimp: false,
        launch_flags: &[],
        needed_by: BOTH,
    },
    Process {
        name: "hint-filter run",
        role: Role::Service,
        publishes: &[topics::ESTIMATE.name, topics::QUESTION.name],
        subscribes: &[
            topics::PUSH_INCREMENT.name,
            topics::ROUTED_HINT.name,
            topics::POSE.name,
            topics::NAMED_GOAL.name,
        ],
        per_blimp: true,
        launch_flags: &["--scene"],
        needed_by: BOTH,
    },
    Process {
        name: "hint-radio run",
        role: Role::Service,
        publishes: &[topics::SETPOINT.name],
        subscribes: &[
            topics::ESTIMATE.name,
            topics::POSE.name,
            topics::PUSH_STATE.name,
            topics::ESTOP.name,
        ],
        per_blimp: true,
        // Without the latch a radio restarted after a crash forgets an
        // engaged e-stop and flies again.
        launch_flags: &["--estop-latch"],
        needed_by: BOTH,
    },
    Process {
        name: "hint-radio estop",
        role: Role::Tool,
        publishes: &[topics::ESTOP.name],
        subscribes: &[],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-voice",
        role: Role::Service,
        publishes: &[
            topics::DIRECTIONAL_HINT.name,
            topics::TRANSCRIPT.name,
            topics::ESTOP.name,
        ],
        // Its own topic too: a standby decoder watches the active one's
        // transcripts to know when to take over.
        subscribes: &[topics::POSE.name, topics::TRANSCRIPT.name],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[LabKind::Real],
    },
    Process {
        name: "hint-gesture",
        role: Role::Service,
        publishes: &[topics::DIRECTIONAL_HINT.name],
        subscribes: &[topics::POSE.name],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[LabKind::Real],
    },
    Process {
        // A tool's code, but the simulated lab launches it: it is the person.
        name: "hint-participant",
        role: Role::Service,
        publishes: &[
            topics::DIRECTIONAL_HINT.name,
            topics::SIM_IMPULSE.name,
            topics::NAMED_GOAL.name,
        ],
        subscribes: &[
            topics::POSE.name,
            topics::ESTIMATE.name,
            topics::QUESTION.name,
        ],
        per_blimp: false,
        launch_flags: &["--scene", "--targets"],
        needed_by: &[LabKind::Sim],
    },
    Process {
        // One speaker for the room: every blimp's questions, aloud.
        name: "hint-speak",
        role: Role::Service,
        publishes: &[topics::SPOKEN.name],
        subscribes: &[topics::QUESTION.name],
        per_blimp: false,
        launch_flags: &[],
        // People must hear a question to answer it; the simulated person
        // reads it off the bus.
        needed_by: &[LabKind::Real],
    },
    Process {
        // A goal's name typed at a workstation: an answer to a question.
        name: "hint-answer",
        role: Role::Tool,
        publishes: &[topics::NAMED_GOAL.name],
        subscribes: &[],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-bridge",
        role: Role::Service,
        // Whatever its `[[forward]]` tables name, in either direction.
        publishes: &[EVERY_TOPIC],
        subscribes: &[EVERY_TOPIC],
        per_blimp: false,
        launch_flags: &["--config"],
        needed_by: &[],
    },
    Process {
        name: "hint-monitor",
        role: Role::Tool,
        publishes: &[topics::ESTOP.name],
        subscribes: &[EVERY_TOPIC],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-latency",
        role: Role::Tool,
        // Only with --inject-hints N.
        publishes: &[topics::DIRECTIONAL_HINT.name],
        subscribes: &[EVERY_TOPIC],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-record",
        role: Role::Tool,
        publishes: &[],
        subscribes: &[EVERY_TOPIC],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-foxglove",
        role: Role::Tool,
        publishes: &[],
        subscribes: &[EVERY_TOPIC],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
    Process {
        name: "hint-replay",
        role: Role::Tool,
        publishes: &[EVERY_TOPIC],
        // Only with --compare: the replayed filter's estimates.
        subscribes: &[topics::ESTIMATE.name],
        per_blimp: false,
        launch_flags: &[],
        needed_by: &[],
    },
];

/// The process of that name (binary and subcommand, as in [`Process::name`]).
pub fn process(name: &str) -> Option<&'static Process> {
    PROCESSES.iter().find(|p| p.name == name)
}

/// The processes a lab of this kind cannot run without.
pub fn needed_by(kind: LabKind) -> impl Iterator<Item = &'static Process> {
    PROCESSES
        .iter()
        .filter(move |p| p.needed_by.contains(&kind))
}

/// The topic name ([`Topic::name`](crate::Topic)) of `name`, which is a
/// topic name or a per-blimp service name (`hint/two/mocap/pose`); `None`
/// if it is neither.
pub fn topic_name(name: &str) -> Option<&'static str> {
    if let Some(known) = ALL_NAMES.iter().find(|t| **t == name) {
        return Some(known);
    }
    // hint/<blimp>/<service>/<stream> → hint/<service>/<stream>, for a
    // per-blimp topic only (a lab-wide one never carries a blimp id).
    let mut parts = name.splitn(3, '/');
    let (Some("hint"), Some(_blimp), Some(rest)) = (parts.next(), parts.next(), parts.next())
    else {
        return None;
    };
    let shared = format!("hint/{rest}");
    per_blimp_topics().find(|t| *t == shared)
}

/// True if the table lists that port: `topic` is a topic name or a
/// per-blimp service name, and [`EVERY_TOPIC`] covers every topic of
/// [`topics`] but nothing else.
pub fn allows(process: &str, topic: &str, dir: Direction) -> bool {
    let (Some(process), Some(topic)) = (self::process(process), topic_name(topic)) else {
        return false;
    };
    process
        .ports(dir)
        .iter()
        .any(|port| *port == EVERY_TOPIC || *port == topic)
}

fn per_blimp_topics() -> impl Iterator<Item = &'static str> {
    struct Names(Vec<&'static str>);
    impl topics::TopicVisitor for Names {
        fn visit<T: crate::Message>(&mut self, topic: &'static crate::Topic<T>) {
            if topic.scope == Scope::Blimp {
                self.0.push(topic.name);
            }
        }
    }
    let mut names = Names(Vec::new());
    topics::visit_all(&mut names);
    names.0.into_iter()
}

/// The README's "who publishes and who subscribes" table as graph.rs has it,
/// without the README's links and notes: what to paste when they disagree.
pub fn markdown_table() -> String {
    let mut out = String::from("| process | subscribes | publishes |\n|---|---|---|\n");
    for p in PROCESSES {
        out.push_str(&format!(
            "| `{}` | {} | {} |\n",
            p.name,
            markdown_ports(p.subscribes),
            markdown_ports(p.publishes)
        ));
    }
    out
}

/// `hint/mocap/pose` is written `mocap/pose` in the README's tables.
fn markdown_ports(ports: &[&str]) -> String {
    if ports.is_empty() {
        return "—".to_string();
    }
    ports
        .iter()
        .map(|p| match *p {
            EVERY_TOPIC => "every topic".to_string(),
            t => format!("`{}`", t.strip_prefix("hint/").unwrap_or(t)),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// Topics no service reads, only people through tools: the cue router's
    /// attention is for the monitor's display.
    /// What was said is for the monitor and the recorder too.
    const TOOLS_ONLY: &[&str] = &[topics::ATTENTION.name, topics::SPOKEN.name];

    fn explicit(dir: Direction, role: Option<Role>) -> BTreeSet<&'static str> {
        PROCESSES
            .iter()
            .filter(|p| role.is_none_or(|r| p.role == r))
            .flat_map(|p| p.ports(dir).iter().copied())
            .filter(|t| *t != EVERY_TOPIC)
            .collect()
    }

    #[test]
    fn every_port_names_a_topic_of_topics_rs() {
        for p in PROCESSES {
            for port in p.publishes.iter().chain(p.subscribes) {
                assert!(
                    *port == EVERY_TOPIC || ALL_NAMES.contains(port),
                    "{}: {port} is not in topics.rs",
                    p.name
                );
            }
        }
    }

    #[test]
    fn every_topic_has_a_publisher_and_a_service_that_reads_it() {
        // Wildcards do not count: a replay or a bridge publishing "every
        // topic" makes none of them.
        let published = explicit(Direction::Publishes, None);
        let read_by_services = explicit(Direction::Subscribes, Some(Role::Service));
        for topic in ALL_NAMES {
            assert!(published.contains(topic), "nobody publishes {topic}");
            assert!(
                read_by_services.contains(topic) || TOOLS_ONLY.contains(&topic),
                "no service subscribes to {topic}"
            );
        }
        for topic in TOOLS_ONLY {
            assert!(
                !read_by_services.contains(topic),
                "{topic} is read by a service now: take it off TOOLS_ONLY"
            );
        }
    }

    #[test]
    fn in_each_lab_what_a_needed_service_reads_is_written_in_that_lab() {
        for kind in [LabKind::Sim, LabKind::Real] {
            let lab: Vec<&Process> = needed_by(kind).collect();
            assert!(lab.iter().all(|p| p.role == Role::Service), "{kind:?}");
            let written: BTreeSet<&str> = lab
                .iter()
                .flat_map(|p| p.publishes.iter().copied())
                .collect();
            for p in &lab {
                for topic in p.subscribes {
                    // The e-stop is pressed by a person (hint-radio estop,
                    // the monitor) or said to hint-voice; a sim lab runs without one.
                    if *topic == topics::ESTOP.name {
                        continue;
                    }
                    // A goal's name is optional evidence, typed by a person
                    // (hint-answer, a tool) where the voice decoders hear
                    // no goal names.
                    if kind == LabKind::Real && *topic == topics::NAMED_GOAL.name {
                        continue;
                    }
                    assert!(
                        written.contains(topic),
                        "{kind:?} lab: {} reads {topic}, which nothing in that lab writes",
                        p.name
                    );
                }
            }
        }
        assert!(needed_by(LabKind::Sim).any(|p| p.name == "hint-sim"));
        assert!(!needed_by(LabKind::Sim).any(|p| p.name == "hint-mocap"));
        assert!(needed_by(LabKind::Real).any(|p| p.name == "hint-mocap"));
        assert!(!needed_by(LabKind::Real).any(|p| p.name == "hint-sim"));
    }

    #[test]
    fn process_names_are_unique_and_tools_are_launched_by_no_lab() {
        let names: BTreeSet<&str> = PROCESSES.iter().map(|p| p.name).collect();
        assert_eq!(names.len(), PROCESSES.len(), "two processes share a name");
        for p in PROCESSES {
            assert!(p.name.starts_with("hint-"), "{}", p.name);
            if p.role == Role::Tool {
                assert!(p.needed_by.is_empty(), "{}: a tool no lab needs", p.name);
                assert!(
                    p.launch_flags.is_empty(),
                    "{}: no deploy launches it",
                    p.name
                );
            }
            for flag in p.launch_flags {
                assert!(flag.starts_with("--"), "{}: {flag}", p.name);
            }
        }
        assert_eq!(process("hint-radio estop").unwrap().binary(), "hint-radio");
        assert_eq!(
            process("hint-radio estop").unwrap().subcommand(),
            Some("estop")
        );
        assert_eq!(process("hint-push").unwrap().subcommand(), None);
        assert!(
            process("hint-radio").is_none(),
            "the radio's two processes are named apart"
        );
    }

    #[test]
    fn allows_answers_for_listed_unlisted_and_wildcard_ports() {
        use Direction::*;
        assert!(allows(
            "hint-filter run",
            topics::ROUTED_HINT.name,
            Subscribes
        ));
        assert!(allows("hint-filter run", topics::ESTIMATE.name, Publishes));
        // Unlisted: the filter reads routed cues, never the raw ones.
        assert!(!allows(
            "hint-filter run",
            topics::DIRECTIONAL_HINT.name,
            Subscribes
        ));
        assert!(!allows(
            "hint-filter run",
            topics::ESTIMATE.name,
            Subscribes
        ));
        assert!(!allows("hint-filter run", topics::POSE.name, Publishes));
        // Per-blimp service names compare on their blimp-independent part.
        assert!(allows("hint-push", "hint/two/mocap/pose", Subscribes));
        assert!(!allows("hint-push", "hint/two/mocap/pose", Publishes));
        // A lab-wide topic never carries a blimp id.
        assert!(!allows("hint-gesture", "hint/two/cue/direction", Publishes));
        assert!(allows(
            "hint-gesture",
            topics::DIRECTIONAL_HINT.name,
            Publishes
        ));
        // Wildcards cover every topic, in their direction only.
        assert!(allows("hint-monitor", topics::SETPOINT.name, Subscribes));
        assert!(allows(
            "hint-monitor",
            "hint/three/radio/setpoint",
            Subscribes
        ));
        assert!(allows("hint-monitor", topics::ESTOP.name, Publishes));
        assert!(!allows("hint-monitor", topics::POSE.name, Publishes));
        assert!(!allows("hint-record", topics::POSE.name, Publishes));
        // Neither an unknown topic nor an unknown process.
        assert!(!allows("hint-monitor", "hint/foo/bar", Subscribes));
        assert!(!allows("hint-foo", topics::POSE.name, Subscribes));
        assert!(!allows("hint-radio", topics::SETPOINT.name, Publishes));
    }

    #[test]
    fn topic_name_drops_a_blimp_id_only_from_per_blimp_topics() {
        assert_eq!(topic_name("hint/mocap/pose"), Some(topics::POSE.name));
        assert_eq!(topic_name("hint/two/mocap/pose"), Some(topics::POSE.name));
        assert_eq!(topic_name("hint/radio/estop"), Some(topics::ESTOP.name));
        assert_eq!(topic_name("hint/two/radio/estop"), None);
        assert_eq!(topic_name("hint/two/nothing/here"), None);
        assert_eq!(topic_name("mocap/pose"), None);
    }

    /// One row of the README's process table: the processes it names and
    /// the topics of each column.
    #[derive(Debug, PartialEq, Eq)]
    struct ReadmeRow {
        processes: Vec<String>,
        subscribes: BTreeSet<String>,
        publishes: BTreeSet<String>,
    }

    /// Backticked words: `hint-*` in the process cell; `service/stream` in a
    /// port cell (a topic, `hint/` left off), "every topic" for the wildcard.
    /// Other words and notes in the cells are ignored.
    fn readme_rows(readme: &str) -> Result<Vec<ReadmeRow>, String> {
        let section = readme
            .split("## Who publishes and who subscribes")
            .nth(1)
            .ok_or("no section \"Who publishes and who subscribes\"")?;
        let section = section.split("\n## ").next().unwrap_or(section);
        let backticked = |cell: &str| -> Vec<String> {
            cell.split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect()
        };
        let ports = |cell: &str| -> BTreeSet<String> {
            let mut out: BTreeSet<String> = backticked(cell)
                .into_iter()
                .filter(|w| w.matches('/').count() == 1 && !w.contains(' '))
                .map(|w| format!("hint/{w}"))
                .collect();
            if cell.contains("every topic") {
                out.insert(EVERY_TOPIC.to_string());
            }
            out
        };
        let mut rows = Vec::new();
        for line in section.lines().filter(|l| l.starts_with('|')) {
            let cells: Vec<&str> = line.trim().trim_matches('|').split('|').collect();
            if cells.len() != 3 || cells[0].trim() == "process" || cells[0].contains("---") {
                continue;
            }
            let processes: Vec<String> = backticked(cells[0])
                .into_iter()
                .filter(|w| w.starts_with("hint-"))
                .collect();
            if processes.is_empty() {
                return Err(format!("a row names no process: {line}"));
            }
            rows.push(ReadmeRow {
                processes,
                subscribes: ports(cells[1]),
                publishes: ports(cells[2]),
            });
        }
        Ok(rows)
    }

    /// What the README's table disagrees with graph.rs on, one line each.
    fn readme_disagreements(readme: &str) -> Vec<String> {
        let rows = match readme_rows(readme) {
            Ok(rows) => rows,
            Err(why) => return vec![why],
        };
        let set = |ports: &[&str]| ports.iter().map(|t| t.to_string()).collect::<BTreeSet<_>>();
        let mut problems = Vec::new();
        let mut seen = BTreeSet::new();
        for row in &rows {
            for name in &row.processes {
                if !seen.insert(name.clone()) {
                    problems.push(format!("{name} has two rows"));
                }
                let Some(p) = process(name) else {
                    problems.push(format!("{name} is not in graph.rs"));
                    continue;
                };
                if row.subscribes != set(p.subscribes) {
                    problems.push(format!(
                        "{name} subscribes: README {:?}, graph.rs {:?}",
                        row.subscribes, p.subscribes
                    ));
                }
                if row.publishes != set(p.publishes) {
                    problems.push(format!(
                        "{name} publishes: README {:?}, graph.rs {:?}",
                        row.publishes, p.publishes
                    ));
                }
            }
        }
        for p in PROCESSES {
            if !seen.contains(p.name) {
                problems.push(format!("{} is missing from the README", p.name));
            }
        }
        problems
    }

    #[test]
    fn the_readme_process_table_lists_exactly_the_graph() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
        let readme = std::fs::read_to_string(path).unwrap();
        let problems = readme_disagreements(&readme);
        assert!(
            problems.is_empty(),
            "{path}'s process table disagrees with src/graph.rs:\n  {}\n\n\
             graph.rs's table (add the links and notes back):\n\n{}",
            problems.join("\n  "),
            markdown_table()
        );
    }

    #[test]
    fn the_readme_check_catches_a_wrong_missing_or_unknown_row() {
        // The generated table, with no notes, agrees with itself.
        let header = "## Who publishes and who subscribes\n\n";
        let table = format!("{header}{}", markdown_table());
        assert_eq!(readme_disagreements(&table), Vec::<String>::new());

        let push_row = "| `hint-push` | `mocap/pose`, `radio/setpoint` |";
        assert!(table.contains(push_row));
        let wrong = table.replace(push_row, "| `hint-push` | `mocap/pose` |");
        let problems = readme_disagreements(&wrong);
        assert!(
            problems.len() == 1 && problems[0].starts_with("hint-push subscribes"),
            "{problems:?}"
        );

        let without_gesture: String = table
            .lines()
            .filter(|l| !l.contains("`hint-gesture`"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(
            readme_disagreements(&without_gesture),
            ["hint-gesture is missing from the README"]
        );

        let with_foo = format!("{table}| `hint-foo` | — | `mocap/pose` |\n");
        assert_eq!(
            readme_disagreements(&with_foo),
            ["hint-foo is not in graph.rs"]
        );
    }
}
