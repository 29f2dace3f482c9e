//! `--snapshot` and `--print`: watch for a while, then draw once.

use crate::cli::Cli;
use crate::NODE_NAME;
use anyhow::{Context, Result};
use hint_bus::Bus;
use hint_monitor::state::MonitorState;
use hint_monitor::{snapshot, view};
use hint_msgs::monotonic_ns;
use hint_observe::Tap;
use std::cell::RefCell;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// Watch for `--watch` s, then draw once.
pub fn once(cli: &Cli, bus: &Bus, tap: &Tap, state: RefCell<MonitorState>) -> Result<()> {
    // What queued up while the tap was opening is no part of the rate window.
    tap.drain(|o| state.borrow_mut().observe((&o).into()))?;
    state.borrow_mut().refresh_rates(1.0);
    let start = Instant::now();
    let watch = Duration::from_secs_f64(cli.watch);
    tap.run(
        bus,
        Duration::from_millis(100),
        |o| state.borrow_mut().observe((&o).into()),
        |_| {
            if start.elapsed() >= watch {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        },
    )?;
    let mut s = state.into_inner();
    s.refresh_rates(start.elapsed().as_secs_f64());
    s.set_nodes(bus.list_nodes(), NODE_NAME);
    if let Some(path) = &cli.snapshot {
        snapshot::save(&s, path).with_context(|| format!("writing {}", path.display()))?;
        tracing::info!(path = %path.display(), trail = s.trail.len(), hints = s.hints.len(), "snapshot written");
    } else {
        let (w, h) = cli
            .size
            .split_once('x')
            .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
            .context("--size is COLUMNSxROWS, e.g. 120x40")?;
        print!("{}", view::render_text(&s, monotonic_ns(), w, h));
    }
    Ok(())
}
