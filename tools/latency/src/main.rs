//! `hint-latency`: subscribes to every topic of a domain and times each hop
//! from the message headers; a live table once a second, a summary on exit,
//! and a non-zero exit when a configured budget breaks.

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig};
use hint_latency::budget::{Budget, LatencyConfig};
use hint_latency::overhead::OverheadMeter;
use hint_latency::report::{live_table, Format, Summary};
use hint_latency::LabWatch;
use hint_observe::Tap;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The exit code when a budget broke (1 is any other failure, 2 a bad command line).
const EXIT_BUDGET_BROKEN: u8 = 3;

#[derive(Parser)]
#[command(
    version,
    about,
    long_about = "\
Watches every HINT topic of a domain and times each hop from the message
headers (CLOCK_MONOTONIC stamps): mocap frame → pose, pose → push increment,
push increment → estimate, estimate → setpoint, mocap sample → setpoint, the
push chain end to end, cue said → routed, hint → estimate and hint → setpoint;
each topic's rate, jitter and drops (sequence gaps) per publisher. A live
table goes to stderr once a second; on exit (--duration, Ctrl-C, SIGTERM)
the summary goes to stdout. A broken budget names its hop and exits with
code 3.

Hops: mocap_to_pose, pose_to_increment, increment_to_estimate,
estimate_to_setpoint, mocap_to_setpoint, push_to_setpoint, cue_to_routed,
hint_to_estimate, hint_to_setpoint. Quantiles: p50, p90, p99, p99.9, max.

--inject-hints N says N typed hints of its own (to --blimp, with its pose,
on hint/cue/direction like a person's), so cue_to_routed, hint_to_estimate
and hint_to_setpoint get samples where nobody speaks; they steer that blimp."
)]
struct Cli {
    /// iceoryx2 domain to watch (else $HINT_DOMAIN, else the config's, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// Stop after this many seconds (else run until Ctrl-C or SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// A TOML file with `domain` and `[[budget]]` tables (hop, quantile, max_ms);
    /// see deploy/lab/latency.toml.
    #[arg(long)]
    config: Option<PathBuf>,
    /// A budget, repeatable: HOP:QUANTILE=LIMIT, LIMIT in ms (default) or us,
    /// e.g. `mocap_to_setpoint:p99=2ms`.
    #[arg(long = "budget", value_name = "HOP:QUANTILE=LIMIT")]
    budgets: Vec<String>,
    /// Print the live table even when stderr is not a terminal.
    #[arg(long, conflicts_with = "quiet")]
    live: bool,
    /// No live table.
    #[arg(long)]
    quiet: bool,
    /// Also say this many typed hints (left, right, forward in turn) to
    /// --blimp, one per --hint-period-ms, so the hint hops get samples on a
    /// lab where nobody speaks. They steer that blimp: for a benchmark, not
    /// a lab in use.
    #[arg(long, default_value_t = 0)]
    inject_hints: u32,
    /// One injected hint every this many ms.
    #[arg(long, default_value_t = 200)]
    hint_period_ms: u64,
    /// The blimp injected hints are addressed to, with its pose (else
    /// $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
}

fn main() -> ExitCode {
    hint_runtime::init_logging();
    let cli = Cli::parse();
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hint-latency: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: &Cli) -> Result<ExitCode> {
    let config: LatencyConfig =
        hint_runtime::load_toml_or_default(cli.config.as_deref()).context("the config")?;
    let mut budgets = config.budgets().context("the config's budgets")?;
    for text in &cli.budgets {
        budgets.push(Budget::parse_flag(text)?);
    }
    if let Some(d) = cli.duration {
        hint_runtime::check_ranges(&[("--duration", d, d > 0.0, "> 0 s")])?;
    }
    let domain = cli.domain.as_deref().or(config.domain.as_deref());
    let bus = match cli.domain.as_deref() {
        // An explicit --domain wins over HINT_DOMAIN.
        Some(d) => Bus::open(&BusConfig::with_fixed_domain(
            "hint-latency",
            &hint_bus::Domain::new(d)?,
        )),
        None => Bus::open(&BusConfig::new("hint-latency", domain)),
    }
    .context("joining the bus")?;
    let tap = Tap::open(&bus, |_| true).context("subscribing to every topic")?;
    // Both callbacks of the tap update it, one at a time.
    let watch = std::cell::RefCell::new(LabWatch::with_topics(tap.topics().iter().map(|t| t.name)));
    tracing::info!(domain = %bus.domain(), topics = tap.topics().len(), budgets = budgets.len(),
        duration_s = ?cli.duration, "watching");

    let stop_injecting = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let injector = if cli.inject_hints > 0 {
        hint_runtime::check_ranges(&[(
            "--hint-period-ms",
            cli.hint_period_ms as f64,
            (10..=60_000).contains(&cli.hint_period_ms),
            "in [10, 60000] ms",
        )])?;
        let plan = hint_latency::inject::Plan {
            count: cli.inject_hints,
            period: Duration::from_millis(cli.hint_period_ms),
            blimp: BusConfig::new("hint-latency", None)
                .for_blimp(cli.blimp.as_deref())
                .resolve_blimp()?,
        };
        let (domain, stop) = (bus.domain().clone(), stop_injecting.clone());
        Some(std::thread::spawn(move || {
            let said = hint_latency::inject::inject(&domain, &plan, &stop);
            (plan, said)
        }))
    } else {
        None
    };
    let live = !cli.quiet && (cli.live || std::io::stderr().is_terminal());
    let clear = std::io::stderr().is_terminal();
    let mut meter = OverheadMeter::start();
    let mut last_live = Instant::now();
    let end = cli.duration.map(Duration::from_secs_f64);
    let mut messages = 0u64;
    let mut wakeups = 0u64;
    tap.run(
        &bus,
        Duration::from_millis(100),
        |o| {
            messages += 1;
            watch.borrow_mut().observe((&o).into());
        },
        |_| {
            wakeups += 1;
            if live && last_live.elapsed() >= Duration::from_secs(1) {
                let window = last_live.elapsed().as_secs_f64();
                last_live = Instant::now();
                let table = live_table(&mut watch.borrow_mut(), meter.elapsed_s(), window);
                eprint!("{}{table}", if clear { "\x1b[H\x1b[2J" } else { "\n" });
            }
            match end {
                Some(end) if meter.elapsed_s() >= end.as_secs_f64() => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        },
    )
    .context("watching")?;
    stop_injecting.store(true, std::sync::atomic::Ordering::Relaxed);
    if let Some(injector) = injector {
        let (plan, said) = injector
            .join()
            .map_err(|_| anyhow::anyhow!("the hint injector panicked"))?;
        let said = said.context("injecting hints")?;
        eprintln!(
            "hint-latency: said {said} of {} typed hints to {} (one per {} ms)",
            plan.count,
            plan.blimp,
            plan.period.as_millis()
        );
    }
    let watch = watch.into_inner();
    meter.messages = messages;
    meter.wakeups = wakeups;
    let overhead = meter.read();
    let verdicts: Vec<_> = budgets
        .iter()
        .map(|b| b.check(watch.hop(b.hop).as_ref()))
        .collect();
    let summary = Summary::new(bus.domain().name(), &watch, verdicts, overhead);
    print!("{}", summary.render(cli.format));
    let broken: Vec<_> = summary.budgets.iter().filter(|v| !v.held).collect();
    for v in &broken {
        eprintln!("hint-latency: budget broken: {}", v.describe());
    }
    Ok(if broken.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_BUDGET_BROKEN)
    })
}
