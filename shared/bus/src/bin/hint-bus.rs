//! `hint-bus`: look after a domain from the shell.
//!
//!   hint-bus sweep [DOMAIN]   clean up dead nodes and the domain's counter;
//!                             print what is still left, exit 1 if anything is
//!   hint-bus stale [DOMAIN]   only print what is left (exit 1 if anything is)
//!   hint-bus nodes [DOMAIN]   list the domain's nodes: name, pid, alive
//!
//! DOMAIN defaults to $HINT_DOMAIN, else "lab". Run `sweep` only once every
//! process of the domain has stopped (see `Bus::sweep`).

use hint_bus::{stale_files, Bus, BusConfig, Domain};
use std::process::ExitCode;

const USAGE: &str = "usage: hint-bus sweep|stale|nodes [DOMAIN]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(cmd), rest) = (args.first(), args.get(1..).unwrap_or_default()) else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    if rest.len() > 1 {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    }
    let domain = match rest.first() {
        Some(name) => Domain::new(name),
        None => Domain::resolve(None),
    };
    let domain = match domain {
        Ok(d) => d,
        Err(e) => {
            eprintln!("hint-bus: {e}");
            return ExitCode::from(2);
        }
    };
    let left = match cmd.as_str() {
        "sweep" => match Bus::sweep(&domain) {
            Ok(left) => left,
            Err(e) => {
                eprintln!("hint-bus sweep {domain}: {e}");
                return ExitCode::from(2);
            }
        },
        "stale" => stale_files(&domain),
        "nodes" => {
            let bus = match Bus::open(&BusConfig::with_fixed_domain("hint-bus-cli", &domain)) {
                Ok(b) => b,
                Err(e) => {
                    eprintln!("hint-bus nodes {domain}: {e}");
                    return ExitCode::from(2);
                }
            };
            for n in bus.list_nodes() {
                let name = n.name.as_deref().unwrap_or("?");
                if name == "hint-bus-cli" {
                    continue;
                }
                let pid = n.pid.map_or("?".to_string(), |p| p.to_string());
                println!("{name}\t{pid}\t{}", if n.alive { "alive" } else { "dead" });
            }
            return ExitCode::SUCCESS;
        }
        other => {
            eprintln!("hint-bus: unknown command {other:?}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    for path in &left {
        println!("{}", path.display());
    }
    if left.is_empty() {
        eprintln!("hint-bus {cmd} {domain}: nothing left in shared memory");
        ExitCode::SUCCESS
    } else {
        eprintln!("hint-bus {cmd} {domain}: {} file(s) left", left.len());
        ExitCode::from(1)
    }
}
