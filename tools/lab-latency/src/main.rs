//! `hint-lab-latency`: latency and CPU of the running simulated lab, as
//! Markdown tables (`tools/lab-latency/run.sh` starts the lab, runs this,
//! and the bus floor beside it). Not a test: figures go to BENCHMARKS.md.

mod cpu;
mod floor;
mod latency;
mod stats;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::time::Duration;

#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// iceoryx2 domain of the lab (else $HINT_DOMAIN, else "lab").
    #[arg(long, global = true)]
    domain: Option<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Time mocap → setpoint and hint → estimate for a while, then inject
    /// typed hints to time more hint → estimate steps.
    Measure {
        /// Watch the lab as it runs for this long (s).
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// Then publish this many typed hints of our own.
        #[arg(long, default_value_t = 100)]
        inject_hints: u32,
        /// One injected hint every this many ms.
        #[arg(long, default_value_t = 200)]
        hint_period_ms: u64,
    },
    /// The bus's ping-pong floor at the lab's pace (a ping every period).
    Floor {
        #[arg(long, default_value_t = 1000)]
        iterations: usize,
        #[arg(long, default_value_t = 8.3)]
        period_ms: f64,
    },
    /// Internal: the echoing side of `floor`.
    #[command(hide = true)]
    Pong,
    /// CPU use of the given processes over a while: NAME=PID ...
    Cpu {
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        #[arg(required = true)]
        procs: Vec<String>,
    },
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let cli = Cli::parse();
    match cli.command {
        Command::Measure {
            seconds,
            inject_hints,
            hint_period_ms,
        } => latency::measure(
            cli.domain.as_deref(),
            &latency::Plan {
                seconds,
                inject_hints,
                hint_period: Duration::from_millis(hint_period_ms),
            },
        ),
        Command::Floor {
            iterations,
            period_ms,
        } => floor::ping(iterations, Duration::from_secs_f64(period_ms / 1e3)),
        Command::Pong => floor::pong(cli.domain.as_deref()),
        Command::Cpu { seconds, procs } => {
            let procs = procs
                .iter()
                .map(|p| {
                    let (name, pid) = p.split_once('=').context("expected NAME=PID")?;
                    Ok((name.to_string(), pid.parse().context("a pid")?))
                })
                .collect::<Result<Vec<_>>>()?;
            cpu::measure(&procs, seconds)
        }
    }
}
