//! Measures the bus on this machine: the ping-pong round trip between two
//! processes (the floor for the live lab's latency, BENCHMARKS.md) and the CPU use of
//! an idle, waiting service. Figures go to `shared/bus/NOTES.md`.

mod idle;
mod pingpong;
mod raw;
mod stats;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::time::Duration;

#[derive(Parser)]
#[command(about = "Measure hint-bus: ping-pong latency and idle CPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Round trip Pose → Setpoint between this process and a child, blocking
    /// waits on both sides; with --period-ms, at the lab's pace.
    PingPong {
        #[arg(long, default_value_t = 20_000)]
        iterations: usize,
        #[arg(long, default_value_t = 1_000)]
        warmup: usize,
        /// Busy-poll `receive` on both sides instead of blocking: the raw
        /// shared-memory transfer without the wake-up (burns two cores).
        #[arg(long, conflicts_with = "period_ms")]
        spin: bool,
        /// Sleep this long before each ping (8.3: the pose period), so each
        /// wake-up starts from an idle core, as a hop of the lab does; 0:
        /// the next ping at once (both processes stay hot).
        #[arg(long, default_value_t = 0.0)]
        period_ms: f64,
    },
    /// CPU use of a child that subscribes to every topic and waits, idle.
    Idle {
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// The child's periodic tick (as a service's maintenance tick), ms; 0 for none.
        #[arg(long, default_value_t = 100)]
        tick_ms: u64,
    },
    /// iceoryx2's own ping-pong (two threads, busy-poll, no hint-bus): the floor.
    Raw {
        #[arg(long, default_value_t = 1_000_000)]
        iterations: u64,
    },
    /// Internal: the echoing side of ping-pong.
    #[command(hide = true)]
    Pong {
        #[arg(long)]
        spin: bool,
    },
    /// Internal: the idle side.
    #[command(hide = true)]
    IdleChild {
        #[arg(long)]
        tick_ms: u64,
    },
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    match Cli::parse().command {
        Command::PingPong {
            iterations,
            warmup,
            spin,
            period_ms,
        } => {
            hint_runtime::check_ranges(&[(
                "--period-ms",
                period_ms,
                (0.0..=1000.0).contains(&period_ms),
                "in [0, 1000] ms",
            )])?;
            let period = Duration::from_secs_f64(period_ms / 1e3);
            pingpong::ping(iterations, warmup, spin, period)
        }
        Command::Pong { spin } => pingpong::pong(spin),
        Command::Raw { iterations } => raw::run(iterations),
        Command::Idle { seconds, tick_ms } => idle::measure(seconds, tick_ms),
        Command::IdleChild { tick_ms } => idle::child(tick_ms),
    }
}

/// A domain of its own, so the bench never disturbs (or is disturbed by) a running lab.
fn bench_domain() -> Result<hint_bus::Domain> {
    Ok(hint_bus::Domain::new(&format!(
        "bench_{}",
        std::process::id()
    ))?)
}

/// Starts this binary again as `role`, in `domain`.
fn spawn_self(domain: &hint_bus::Domain, args: &[&str]) -> Result<std::process::Child> {
    use anyhow::Context;
    std::process::Command::new(std::env::current_exe()?)
        .args(args)
        .env(hint_bus::DOMAIN_ENV, domain.name())
        .spawn()
        .context("starting the bench's child process")
}
