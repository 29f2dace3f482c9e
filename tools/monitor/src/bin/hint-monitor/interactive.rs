//! The lab in the terminal, with the e-stop keys.

use crate::NODE_NAME;
use anyhow::{Context, Result};
use hint_bus::Bus;
use hint_monitor::estop::EStopButton;
use hint_monitor::keys::{action, Action};
use hint_monitor::state::MonitorState;
use hint_monitor::view;
use hint_msgs::monotonic_ns;
use hint_observe::Tap;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use std::cell::RefCell;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

/// Puts the terminal back however the monitor ends (error, panic, q).
struct TerminalGuard;

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        ratatui::restore();
    }
}

/// The screen, redrawn four times a second, and the keys, until q.
pub fn interactive(bus: &Bus, tap: &Tap, state: &RefCell<MonitorState>) -> Result<()> {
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
