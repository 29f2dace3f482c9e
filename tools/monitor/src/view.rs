//! The terminal screen: one function from [`MonitorState`] to a frame, so a
//! test renders it into ratatui's `TestBackend` and reads the text.

use crate::state::{MonitorState, RadioMode};
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Bar, BarChart, BarGroup, Block, Borders, Cell, Paragraph, Row, Table};
use ratatui::Frame;

pub fn draw(frame: &mut Frame, s: &MonitorState, now_ns: u64) {
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([
            Constraint::Length(1),
            Constraint::Min(8),
            Constraint::Length(12),
            Constraint::Length(11),
            Constraint::Length(1),
        ])
        .split(frame.area());
    title(frame, rows[0], s, now_ns);
    let top = halves(rows[1], 45);
    services(frame, top[0], s);
    topics(frame, top[1], s);
    let middle = halves(rows[2], 45);
    posterior(frame, middle[0], s);
    committed(frame, middle[1], s, now_ns);
    let bottom = halves(rows[3], 55);
    hints(frame, bottom[0], s, now_ns);
    radio(frame, bottom[1], s, now_ns);
    frame.render_widget(
        Paragraph::new(s.status.as_str()).style(Style::default().add_modifier(Modifier::DIM)),
        rows[4],
    );
}

fn halves(area: Rect, left_percent: u16) -> std::rc::Rc<[Rect]> {
    Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(left_percent), Constraint::Min(10)])
        .split(area)
}

fn boxed(title: &str) -> Block<'_> {
    Block::default().borders(Borders::ALL).title(title)
}

/// The tables' columns: heading and width.
const NODE_COLUMNS: [(&str, Constraint); 3] = [
    ("node", Constraint::Min(18)),
    ("pid", Constraint::Length(8)),
    ("state", Constraint::Length(6)),
];
const TOPIC_COLUMNS: [(&str, Constraint); 4] = [
    ("topic", Constraint::Min(22)),
    ("Hz", Constraint::Length(8)),
    ("n", Constraint::Length(8)),
    ("lost", Constraint::Length(6)),
];
const HINT_COLUMNS: [(&str, Constraint); 5] = [
    ("ago", Constraint::Length(8)),
    ("source", Constraint::Length(8)),
    ("decoder", Constraint::Min(12)),
    // "three, forward"
    ("word", Constraint::Length(14)),
    ("conf", Constraint::Length(5)),
];

/// A boxed table under `title`, each column its bold heading and its width.
fn boxed_table<'a, const N: usize>(
    title: &'a str,
    columns: [(&'a str, Constraint); N],
    rows: impl IntoIterator<Item = Row<'a>>,
) -> Table<'a> {
    let (headings, widths): (Vec<_>, Vec<_>) = columns.into_iter().unzip();
    Table::new(rows, widths)
        .header(Row::new(headings).style(Style::default().add_modifier(Modifier::BOLD)))
        .block(boxed(title))
}

fn mode_style(mode: RadioMode) -> Style {
    let c = match mode {
        RadioMode::Streaming => Color::Green,
        RadioMode::Yielding => Color::Cyan,
        RadioMode::Watchdog => Color::Yellow,
        RadioMode::EStop => Color::Red,
        RadioMode::Silent => Color::DarkGray,
    };
    Style::default().fg(c).add_modifier(Modifier::BOLD)
}

fn title(frame: &mut Frame, area: Rect, s: &MonitorState, now_ns: u64) {
    let mode = s.radio_mode(now_ns);
    let estop = match &s.estop {
        Some(e) if e.is_engaged() => Span::styled(
            " e-stop ENGAGED ",
            Style::default().fg(Color::White).bg(Color::Red),
        ),
        _ => Span::raw(" e-stop released "),
    };
    let line = Line::from(vec![
        Span::styled(
            "hint-monitor",
            Style::default().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!(" · domain {} · radio ", s.domain)),
        Span::styled(mode.label(), mode_style(mode)),
        Span::raw(" ·"),
        estop,
    ]);
    frame.render_widget(Paragraph::new(line), area);
}

fn services(frame: &mut Frame, area: Rect, s: &MonitorState) {
    let rows = s.nodes.iter().map(|n| {
        let (state, style) = if n.alive {
            ("alive", Style::default().fg(Color::Green))
        } else {
            (
                "DEAD",
                Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
            )
        };
        Row::new(vec![
            Cell::from(n.name.clone().unwrap_or_else(|| "?".into())),
            Cell::from(n.pid.map_or("?".into(), |p| p.to_string())),
            Cell::from(state).style(style),
        ])
    });
    let table = boxed_table("services (iceoryx2 nodes)", NODE_COLUMNS, rows);
    frame.render_widget(table, area);
}

fn topics(frame: &mut Frame, area: Rect, s: &MonitorState) {
    let rows = s.rates.iter().map(|(name, hz)| {
        let t = s.watch.traffic(name);
        Row::new(vec![
            Cell::from(*name),
            Cell::from(format!("{hz:7.1}")),
            Cell::from(t.map_or(0, |t| t.received).to_string()),
            Cell::from(t.map_or(0, |t| t.lost()).to_string()),
        ])
    });
    let table = boxed_table("topics", TOPIC_COLUMNS, rows);
    frame.render_widget(table, area);
}

fn posterior(frame: &mut Frame, area: Rect, s: &MonitorState) {
    let committed = s.estimate.map(|e| e.committed.goal as usize);
    let bars: Vec<Bar> = s
        .posterior()
        .into_iter()
        .enumerate()
        .map(|(i, (name, p))| {
            let style = if Some(i) == committed {
                Style::default().fg(Color::Green)
            } else {
                Style::default().fg(Color::Blue)
            };
            Bar::default()
                .label(Line::from(name))
                .value((p * 100.0).round() as u64)
                .text_value(format!("{:.0}%", p * 100.0))
                .style(style)
        })
        .collect();
    let n = bars.len().max(1) as u16;
    let width = ((area.width.saturating_sub(2)) / n)
        .saturating_sub(1)
        .clamp(3, 12);
    let chart = BarChart::default()
        .block(boxed("goal posterior"))
        .data(BarGroup::default().bars(&bars))
        .bar_width(width)
        .bar_gap(1)
        .max(100);
    frame.render_widget(chart, area);
}

fn committed(frame: &mut Frame, area: Rect, s: &MonitorState, now_ns: u64) {
    let lines = match &s.estimate {
        None => vec![Line::from("no estimate yet")],
        Some(e) => {
            let c = &e.committed;
            let a = c.a;
            let mut lines = vec![
                Line::from(vec![
                    Span::raw("committed goal "),
                    Span::styled(
                        s.scene.goal_name(c.goal as usize),
                        Style::default().add_modifier(Modifier::BOLD),
                    ),
                    Span::raw(format!(
                        " at ({:.2}, {:.2}) m",
                        c.goal_position[0], c.goal_position[1]
                    )),
                ]),
                Line::from(format!(
                    "θ₁ {:.1}°  θ₂ {:.1}°  r {:.3}  ς {:.2}",
                    c.theta1.to_degrees(),
                    c.theta2.to_degrees(),
                    c.r,
                    e.varsigma
                )),
                Line::from(format!(
                    "A = [{:+.3} {:+.3}; {:+.3} {:+.3}]",
                    a[0], a[1], a[2], a[3]
                )),
                Line::from(format!(
                    "step {} · {} commitments · provisional {}",
                    e.step,
                    e.commitments,
                    s.scene.goal_name(e.provisional.goal as usize)
                )),
                Line::from(match s.task_began_ns {
                    Some(at) => format!(
                        "task {} · began {:.1} s ago",
                        e.task,
                        now_ns.saturating_sub(at) as f64 * 1e-9
                    ),
                    None => format!("task {}", e.task),
                }),
            ];
            if let Some(ev) = &s.last_evidence {
                let kind = match ev.evidence_kind() {
                    Ok(hint_msgs::EvidenceKind::Push) => "a push",
                    _ => "a hint",
                };
                let age = now_ns.saturating_sub(ev.header.stamp_ns) as f64 * 1e-9;
                lines.push(Line::from(format!("last evidence: {kind}, {age:.1} s ago")));
            }
            lines
        }
    };
    frame.render_widget(
        Paragraph::new(lines).block(boxed("committed LDS  ẋ = A(x − x*)")),
        area,
    );
}

/// Where an unaddressed cue goes now, and why (hint-attention's policy).
pub fn attention_line(a: &hint_msgs::Attention) -> String {
    use hint_msgs::AttentionReason as R;
    let why = match a.reason() {
        Ok(R::Only) => "the only blimp",
        Ok(R::Named) => "named last",
        Ok(R::Pushed) => "pushed last",
        Ok(R::Nobody) | Err(_) => "",
    };
    match a.blimp() {
        Some(b) => format!("cues go to {b} ({why}) · {} dropped", a.dropped),
        None => format!(
            "cues go nowhere until a blimp is named or pushed · {} dropped",
            a.dropped
        ),
    }
}

fn hints(frame: &mut Frame, area: Rect, s: &MonitorState, now_ns: u64) {
    let rows = s.hints.iter().map(|h| {
        let age = now_ns.saturating_sub(h.received_ns) as f64 * 1e-9;
        Row::new(vec![
            Cell::from(format!("{age:5.1} s")),
            Cell::from(h.source),
            Cell::from(h.decoder.clone()),
            Cell::from(match &h.named {
                Some(b) => format!("{b}, {}", h.word()),
                None => h.word().to_string(),
            }),
            Cell::from(format!("{:.2}", h.confidence)),
        ])
    });
    let mut title = "last hints".to_string();
    if let Some(a) = &s.attention {
        title = format!("{title} · {}", attention_line(a));
    }
    if let Some(t) = &s.transcript {
        title = format!("{title} · heard \"{}\"", t.text.as_str().unwrap_or("?"));
    }
    let table = boxed_table(&title, HINT_COLUMNS, rows);
    frame.render_widget(table, area);
}

fn radio(frame: &mut Frame, area: Rect, s: &MonitorState, now_ns: u64) {
    let mode = s.radio_mode(now_ns);
    let mut lines = vec![Line::from(vec![
        Span::raw("mode "),
        Span::styled(mode.label(), mode_style(mode)),
    ])];
    if let Some((sp, _)) = &s.setpoint {
        let v = sp.velocity;
        lines.push(Line::from(format!(
            "command ({:+.2}, {:+.2}) m/s, yaw {:+.2} rad/s",
            v[0], v[1], sp.yaw_rate
        )));
    }
    if let Some(e) = &s.estop {
        lines.push(Line::from(format!(
            "e-stop {} by {}: {}",
            if e.is_engaged() {
                "engaged"
            } else {
                "released"
            },
            e.requester.as_str().unwrap_or("?"),
            e.reason.as_str().unwrap_or("")
        )));
    }
    if let Some(p) = &s.pose {
        lines.push(if p.is_tracked() {
            Line::from(format!(
                "blimp ({:+.2}, {:+.2}, {:.2}) m, heading {:.0}°",
                p.position[0],
                p.position[1],
                p.position[2],
                p.heading.to_degrees()
            ))
        } else {
            Line::from("blimp: tracking lost")
        });
    }
    if let Some(phase) = s.push_phase() {
        lines.push(Line::from(format!(
            "push: {phase:?} · {} shoves under the threshold",
            s.pushes.weak_shoves()
        )));
    }
    for e in &s.pushes.events {
        let age = now_ns.saturating_sub(e.received_ns) as f64 * 1e-9;
        lines.push(Line::from(format!("{age:5.1} s  {}", e.text)));
    }
    frame.render_widget(Paragraph::new(lines).block(boxed("radio")), area);
}

/// The screen as plain text (for `--print` and tests).
pub fn render_text(s: &MonitorState, now_ns: u64, width: u16, height: u16) -> String {
    let backend = ratatui::backend::TestBackend::new(width, height);
    let mut terminal = ratatui::Terminal::new(backend).expect("a test backend never fails");
    terminal
        .draw(|f| draw(f, s, now_ns))
        .expect("a test backend never fails");
    let buffer = terminal.backend().buffer();
    let mut out = String::new();
    for y in 0..buffer.area.height {
        let line: String = (0..buffer.area.width)
            .map(|x| buffer[(x, y)].symbol())
            .collect();
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::tests::state_with_traffic;
    use hint_msgs::topics;

    #[test]
    fn the_hint_list_says_who_cues_go_to_and_whom_a_hint_named() {
        use crate::state::tests::arrive;
        use hint_msgs::{Attention, AttentionReason, BlimpId, DirectionalHint, HintSource, Label};
        let mut s = state_with_traffic();
        let two = BlimpId::new("two").unwrap();
        let a = Attention::new(Some(&two), AttentionReason::Named, 5);
        arrive(&mut s, topics::ATTENTION.name, 40, a, 0, 35);
        let named = DirectionalHint::new(
            HintSource::Voice,
            Label::new("d", "pocketsphinx-en").unwrap(),
            9,
            [0.0, 1.0],
            [0.0; 2],
            0.0,
            0.8,
        )
        .addressed_to(&two);
        arrive(&mut s, topics::DIRECTIONAL_HINT.name, 50, named, 1, 45);
        // The routed copy of the same cue is not listed a second time.
        arrive(&mut s, topics::ROUTED_HINT.name, 60, named, 0, 55);
        let text = render_text(&s, 1_100, 120, 40);
        assert!(text.contains("cues go to two (named last)"), "{text}");
        assert!(text.contains("two, right"), "{text}");
        assert_eq!(s.hints.iter().filter(|h| h.hint_id == 9).count(), 1);
        let nobody = Attention::new(None, AttentionReason::Nobody, 0);
        assert!(attention_line(&nobody).contains("nowhere"));
    }

    #[test]
    fn the_screen_shows_liveness_posterior_commitment_hints_and_mode() {
        let s = state_with_traffic();
        let text = render_text(&s, 1_100, 120, 40);
        for want in [
            "hint-filter",
            "DEAD",
            "hint-radio",
            "alive", // liveness, the dead node as dead
            "hint/mocap/pose",
            "hint/radio/setpoint", // every topic
            "70%",
            "window", // the posterior bars
            "committed goal window",
            "A = [-1.000 +0.000; +0.000 -0.500]",
            "pocketsphinx-en",
            "voice",
            "left",     // the last hint
            "yielding", // the radio's mode
        ] {
            assert!(text.contains(want), "{want:?} not on screen:\n{text}");
        }
        assert!(
            !text.contains("hint-monitor  "),
            "the monitor's own node is not listed:\n{text}"
        );
    }

    #[test]
    fn the_screen_shows_a_task_boundary_and_what_happened_to_each_push() {
        use crate::state::tests::{arrive, committed_to_window, state_with_traffic};
        use hint_msgs::{PushPhase, PushState};
        let mut s = state_with_traffic();
        let push = |phase, id, seen, weak| {
            PushState::new(phase, id, 600, seen).with_weak_shoves(weak, 0.07, 0.12)
        };
        for (i, p) in [
            push(PushPhase::Idle, 0, 0, 0),
            push(PushPhase::Idle, 0, 0, 1),
            push(PushPhase::InPush, 1, 12, 1),
            push(PushPhase::Cooldown, 1, 600, 1),
        ]
        .iter()
        .enumerate()
        {
            let at = 2_000_000_000 + i as u64 * 1_000_000_000;
            arrive(&mut s, topics::PUSH_STATE.name, at, *p, i as u64, at);
        }
        let mut next = committed_to_window();
        next.task = 1;
        arrive(
            &mut s,
            topics::ESTIMATE.name,
            4_000_000_000,
            next,
            2,
            4_000_000_000,
        );
        let text = render_text(&s, 6_500_000_000, 120, 40);
        for want in [
            "task 1 · began 2.5 s ago",
            "shove of 0.07 m/s, under 0.12: no push",
            "push 1 started",
            "push 1 ended (600 samples)",
            "1 shoves under the threshold",
        ] {
            assert!(text.contains(want), "{want:?} not on screen:\n{text}");
        }
    }

    #[test]
    fn a_lab_with_nothing_yet_says_so() {
        let s = MonitorState::new("empty", Default::default(), topics::ALL_NAMES);
        let text = render_text(&s, 0, 100, 36);
        assert!(text.contains("no estimate yet"), "{text}");
        assert!(text.contains("no setpoints"), "{text}");
    }
}
