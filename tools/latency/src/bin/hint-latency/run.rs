//! One watch of the lab: the tap, the live table, the injected hints, the
//! summary and the budgets' verdict.

use crate::cli::Cli;
use anyhow::{Context, Result};
use hint_bus::{Bus, BusConfig};
use hint_latency::budget::{Budget, LatencyConfig};
use hint_latency::overhead::OverheadMeter;
use hint_latency::report::{live_table, Summary};
use hint_latency::LabWatch;
use hint_observe::Tap;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The exit code when a budget broke (1 is any other failure, 2 a bad command line).
const EXIT_BUDGET_BROKEN: u8 = 3;

/// Watches until `--duration` or SIGINT/SIGTERM, prints the summary; the
/// exit code says whether every budget held.
pub fn run(cli: &Cli) -> Result<ExitCode> {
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
