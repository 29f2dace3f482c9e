//! `hint-monitor`: the lab in a terminal (works over SSH), or a snapshot of
//! the scene as PNG/SVG, or the screen once as text.

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig, Domain};
use hint_monitor::estop::EStopButton;
use hint_monitor::keys::{action, Action};
use hint_monitor::state::{MonitorState, SceneInfo};
use hint_monitor::{snapshot, view};
use hint_msgs::monotonic_ns;
use hint_observe::Tap;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use std::cell::RefCell;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const NODE_NAME: &str = "hint-monitor";

#[derive(Parser)]
#[command(
    version,
    about,
    long_about = "\
The lab in a terminal: every service's liveness (iceoryx2's node list; dead
nodes shown as DEAD), each topic's rate, the goal posterior as bars, the
committed goal and LDS parameters, the last hints with their source and
decoder, the radio's mode (streaming, yielding, watchdog, e-stop).

Keys: e (or space) engages the e-stop for every radio, R releases it, q quits.

--snapshot FILE.png|svg watches for --watch seconds, then draws the scene
(goals, blimp, trail, committed LDS field, hints, posterior bars) and exits;
--print does the same with the screen, as text on stdout."
)]
struct Cli {
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The lab's scene, for the goals' names, the obstacles and the start
    /// (without it goals are numbered), e.g. deploy/scenes/sim_lab.toml.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Watch, then write the scene to this file (.png or .svg) and exit.
    #[arg(long, value_name = "FILE")]
    snapshot: Option<PathBuf>,
    /// Watch, then print the screen once as text and exit.
    #[arg(long, conflicts_with = "snapshot")]
    print: bool,
    /// Seconds to watch before --snapshot or --print.
    #[arg(long, default_value_t = 3.0)]
    watch: f64,
    /// Screen size for --print, columns x rows.
    #[arg(long, default_value = "120x40")]
    size: String,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let cli = Cli::parse();
    hint_runtime::check_ranges(&[("--watch", cli.watch, cli.watch >= 0.0, ">= 0 s")])?;
    let scene = match &cli.scene {
        Some(path) => {
            let file: hint_intent::SceneFile = hint_runtime::load_toml(path)?;
            let lab = hint_sim::LabScene::from_file(&file)
                .with_context(|| format!("scene {}", path.display()))?;
            SceneInfo::from_lab(&lab)
        }
        None => SceneInfo::default(),
    };
    let bus = match &cli.domain {
        Some(d) => Bus::open(&BusConfig::with_fixed_domain(NODE_NAME, &Domain::new(d)?)),
        None => Bus::open(&BusConfig::new(NODE_NAME, None)),
    }
    .context("joining the bus")?;
    let tap = Tap::open(&bus, |_| true).context("subscribing to every topic")?;
    let state = RefCell::new(MonitorState::new(
        bus.domain().name(),
        scene,
        tap.topics().iter().map(|t| t.name),
    ));
    if cli.snapshot.is_some() || cli.print {
        return once(&cli, &bus, &tap, state);
    }
    interactive(&bus, &tap, &state)
}

/// Watch for `--watch` s, then draw once.
fn once(cli: &Cli, bus: &Bus, tap: &Tap, state: RefCell<MonitorState>) -> Result<()> {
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

/// Puts the terminal back however the monitor ends (error, panic, q).
struct TerminalGuard;

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        ratatui::restore();
    }
}

fn interactive(bus: &Bus, tap: &Tap, state: &RefCell<MonitorState>) -> Result<()> {
    let mut button = EStopButton::open(bus).context("opening the e-stop topic")?;
    let mut terminal = ratatui::init();
    let _guard = TerminalGuard;
    let mut last_draw = Instant::now() - Duration::from_secs(1);
    let mut last_refresh = Instant::now();
    let mut failure = None;
    tap.run(
        bus,
        Duration::from_millis(50),
        |o| state.borrow_mut().observe((&o).into()),
        |_| {
            let mut s = state.borrow_mut();
            if last_refresh.elapsed() >= Duration::from_secs(1) {
                s.refresh_rates(last_refresh.elapsed().as_secs_f64());
                last_refresh = Instant::now();
                s.set_nodes(bus.list_nodes(), NODE_NAME);
            }
            if let Some(seen) = s.estop {
                if let Err(e) = button.follow(&seen) {
                    tracing::warn!(error = %e, "following an e-stop change");
                }
            }
            if let Err(e) = button.serve_late_joiners() {
                tracing::warn!(error = %e, "serving the e-stop's history");
            }
            while event::poll(Duration::ZERO).unwrap_or(false) {
                let Ok(Event::Key(key)) = event::read() else {
                    continue;
                };
                if key.kind != KeyEventKind::Press {
                    continue;
                }
                let ch = match key.code {
                    KeyCode::Char(c) => c,
                    KeyCode::Esc => '\x1b',
                    _ => continue,
                };
                match action(ch, key.modifiers.contains(KeyModifiers::CONTROL)) {
                    Some(Action::Quit) => return ControlFlow::Break(()),
                    Some(a @ (Action::EngageEStop | Action::ReleaseEStop)) => {
                        let engage = a == Action::EngageEStop;
                        s.status = match button.press(engage) {
                            Ok(()) if engage => {
                                "E-STOP ENGAGED for every radio (R releases it)".into()
                            }
                            Ok(()) => "e-stop released".into(),
                            Err(e) => format!("e-stop NOT sent: {e}"),
                        };
                        last_draw = Instant::now() - Duration::from_secs(1);
                    }
                    None => {}
                }
            }
            if last_draw.elapsed() >= Duration::from_millis(250) {
                last_draw = Instant::now();
                if let Err(e) = terminal.draw(|f| view::draw(f, &s, monotonic_ns())) {
                    failure = Some(e);
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        },
    )?;
    if let Some(e) = failure {
        return Err(e).context("drawing the terminal");
    }
    Ok(())
}
