//! What the monitor knows of the lab, updated message by message; drawn by
//! `view` (the terminal) and `snapshot` (a PNG or SVG), tested without either.

use hint_bus::NodeSummary;
use hint_latency::{LabWatch, Seen};
use hint_msgs::{
    Attention, DirectionalHint, EStop, Estimate, EvidenceKind, HintSource, Pose, PushPhase,
    PushState, Setpoint, SetpointMode, Transcript,
};
use std::collections::VecDeque;

/// Hints kept for the list.
const HINTS_SHOWN: usize = 6;
/// Trail points kept: at one per 2 cm of flight, 200 m of it.
const TRAIL_POINTS: usize = 10_000;
/// A new trail point once the blimp moved this far (m).
const TRAIL_STEP_M: f64 = 0.02;
/// A setpoint older than this means the radio is not streaming.
const SETPOINT_STALE_NS: u64 = 500_000_000;

/// The goals the posterior is over: names and positions from the scene.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneInfo {
    pub goals: Vec<(String, [f64; 2])>,
    pub obstacles: Vec<([f64; 2], f64)>,
    pub start: [f64; 2],
}

impl SceneInfo {
    pub fn from_lab(lab: &hint_sim::LabScene) -> Self {
        Self {
            goals: lab.named_goal_points(),
            obstacles: lab.obstacle_discs(),
            start: [lab.start_position.x, lab.start_position.y],
        }
    }

    /// Goal `i`'s name; `goal i` without a scene (or past its end).
    pub fn goal_name(&self, i: usize) -> String {
        self.goals
            .get(i)
            .map(|(n, _)| n.clone())
            .unwrap_or_else(|| format!("goal {i}"))
    }
}

/// One hint as the list shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct HintRow {
    pub received_ns: u64,
    pub hint_id: u64,
    pub source: &'static str,
    pub decoder: String,
    /// Command frame: (1, 0) forward, (0, 1) right.
    pub direction: [f64; 2],
    pub position: [f64; 2],
    pub confidence: f32,
    /// The blimp the person named, if any.
    pub named: Option<String>,
}

impl HintRow {
    /// The word a person would have said for this direction.
    pub fn word(&self) -> &'static str {
        let [f, r] = self.direction;
        if f.abs() >= r.abs() {
            if f >= 0.0 {
                "forward"
            } else {
                "back"
            }
        } else if r > 0.0 {
            "right"
        } else {
            "left"
        }
    }
}

/// What the radio is doing, from the setpoint topic (and its age).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RadioMode {
    /// No setpoint seen yet, or none for a while.
    Silent,
    Streaming,
    Yielding,
    Watchdog,
    EStop,
}

impl RadioMode {
    pub fn label(self) -> &'static str {
        match self {
            RadioMode::Silent => "no setpoints",
            RadioMode::Streaming => "streaming",
            RadioMode::Yielding => "yielding",
            RadioMode::Watchdog => "watchdog",
            RadioMode::EStop => "E-STOP",
        }
    }
}

#[derive(Debug, Default)]
pub struct MonitorState {
    pub domain: String,
    pub scene: SceneInfo,
    pub nodes: Vec<NodeSummary>,
    /// Rates per topic, from `hint-latency`'s traffic counters.
    pub watch: LabWatch,
    /// Each topic's rate over the last refresh, Hz, in the watch's topic order.
    pub rates: Vec<(&'static str, f64)>,
    pub estimate: Option<Estimate>,
    /// The newest estimate that came from evidence (not a heartbeat).
    pub last_evidence: Option<Estimate>,
    pub hints: VecDeque<HintRow>,
    pub transcript: Option<Transcript>,
    /// Where hint-attention sends an unaddressed cue now, and why.
    pub attention: Option<Attention>,
    pub setpoint: Option<(Setpoint, u64)>,
    pub estop: Option<EStop>,
    pub push: Option<PushState>,
    /// Pushes started and ended, shoves below the threshold.
    pub pushes: crate::pushes::PushLog,
    /// When the filter's current task began (its counter changed), if seen.
    pub task_began_ns: Option<u64>,
    pub pose: Option<Pose>,
    pub trail: Vec<[f64; 2]>,
    /// The last thing the operator did (a key), for the footer.
    pub status: String,
}

impl MonitorState {
    pub fn new(
        domain: &str,
        scene: SceneInfo,
        topics: impl IntoIterator<Item = &'static str>,
    ) -> Self {
        let watch = LabWatch::with_topics(topics);
        let rates = watch.topics().map(|(n, _)| (n, 0.0)).collect();
        Self {
            domain: domain.into(),
            scene,
            watch,
            rates,
            status: "e: engage the e-stop · R: release it · q: quit".into(),
            ..Self::default()
        }
    }

    pub fn observe(&mut self, seen: Seen<'_>) {
        self.watch.observe(seen);
        let Seen {
            topic,
            received_ns,
            valid,
            message,
            ..
        } = seen;
        if !valid {
            // Counted in the topic's traffic; never shown as the lab's state.
            return;
        }
        if let Some(e) = message.downcast_ref::<Estimate>() {
            if matches!(
                e.evidence_kind(),
                Ok(EvidenceKind::Push | EvidenceKind::Hint)
            ) {
                self.last_evidence = Some(*e);
            }
            if self.estimate.is_some_and(|old| old.task != e.task) {
                self.task_began_ns = Some(received_ns);
            }
            self.estimate = Some(*e);
        } else if let Some(h) = message.downcast_ref::<DirectionalHint>() {
            // What people said or pointed; the routed copies would list each twice.
            if topic == hint_msgs::topics::DIRECTIONAL_HINT.name {
                self.hint(h, received_ns);
            }
        } else if let Some(a) = message.downcast_ref::<Attention>() {
            self.attention = Some(*a);
        } else if let Some(p) = message.downcast_ref::<Pose>() {
            self.pose(p);
        } else if let Some(s) = message.downcast_ref::<Setpoint>() {
            self.setpoint = Some((*s, received_ns));
        } else if let Some(s) = message.downcast_ref::<EStop>() {
            self.estop = Some(*s);
        } else if let Some(s) = message.downcast_ref::<PushState>() {
            self.pushes.observe(s, received_ns);
            self.push = Some(*s);
        } else if let Some(t) = message.downcast_ref::<Transcript>() {
            self.transcript = Some(*t);
        }
    }

    fn hint(&mut self, h: &DirectionalHint, received_ns: u64) {
        let source = match h.source() {
            Ok(HintSource::Voice) => "voice",
            Ok(HintSource::Gesture) => "gesture",
            Ok(HintSource::Typed) => "typed",
            Err(_) => "?",
        };
        if self.hints.len() >= HINTS_SHOWN {
            self.hints.pop_back();
        }
        self.hints.push_front(HintRow {
            received_ns,
            hint_id: h.hint_id,
            source,
            decoder: h.decoder.as_str().unwrap_or("?").to_string(),
            direction: h.direction,
            position: h.position,
            confidence: h.confidence,
            named: h.addressee().map(|b| b.to_string()),
        });
    }

    fn pose(&mut self, p: &Pose) {
        if !p.is_tracked() {
            self.pose = Some(*p);
            return;
        }
        let xy = [p.position[0], p.position[1]];
        let moved = self
            .trail
            .last()
            .is_none_or(|l| (l[0] - xy[0]).hypot(l[1] - xy[1]) >= TRAIL_STEP_M);
        if moved {
            if self.trail.len() >= TRAIL_POINTS {
                // Thin the old half rather than forget where the flight began.
                let keep: Vec<[f64; 2]> = self.trail.iter().step_by(2).copied().collect();
                self.trail = keep;
            }
            self.trail.push(xy);
        }
        self.pose = Some(*p);
    }

    /// Called once per refresh: each topic's rate over the `window_s` just past.
    pub fn refresh_rates(&mut self, window_s: f64) {
        self.rates = self
            .watch
            .topics_mut()
            .map(|(n, t)| (n, t.take_window() as f64 / window_s.max(1e-3)))
            .collect();
    }

    pub fn radio_mode(&self, now_ns: u64) -> RadioMode {
        let Some((s, at)) = &self.setpoint else {
            return RadioMode::Silent;
        };
        if now_ns.saturating_sub(*at) > SETPOINT_STALE_NS {
            return RadioMode::Silent;
        }
        match s.mode() {
            Ok(SetpointMode::Streaming) => RadioMode::Streaming,
            Ok(SetpointMode::Yielding) => RadioMode::Yielding,
            Ok(SetpointMode::Watchdog) => RadioMode::Watchdog,
            Ok(SetpointMode::EStop) => RadioMode::EStop,
            Err(_) => RadioMode::Silent,
        }
    }

    pub fn push_phase(&self) -> Option<PushPhase> {
        self.push.and_then(|p| p.phase().ok())
    }

    /// Posterior over the scene's goals, by name (empty before any estimate).
    pub fn posterior(&self) -> Vec<(String, f64)> {
        self.estimate
            .map(|e| {
                e.posterior()
                    .iter()
                    .enumerate()
                    .map(|(i, p)| (self.scene.goal_name(i), *p))
                    .collect()
            })
            .unwrap_or_default()
    }

    /// The lab's services and tools, this monitor left out.
    pub fn set_nodes(&mut self, mut nodes: Vec<NodeSummary>, own_name: &str) {
        nodes.retain(|n| n.name.as_deref() != Some(own_name));
        nodes.sort_by(|a, b| (a.name.as_deref(), a.pid).cmp(&(b.name.as_deref(), b.pid)));
        self.nodes = nodes;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use hint_msgs::{topics, Intent, Label, Message};

    pub fn scene() -> SceneInfo {
        SceneInfo {
            goals: vec![
                ("door".into(), [2.5, 0.0]),
                ("window".into(), [0.0, 2.5]),
                ("desk".into(), [-2.5, 0.0]),
                ("shelf".into(), [0.0, -2.5]),
            ],
            obstacles: vec![],
            start: [0.0, 0.0],
        }
    }

    pub fn stamped<T: Message>(mut m: T, seq: u64, stamp_ns: u64) -> T {
        let h = m.header_mut();
        h.seq = seq;
        h.stamp_ns = stamp_ns;
        h.publisher_id = 3;
        m
    }

    /// Hands `msg` to the state as the tap would.
    pub fn feed<T: Message>(
        s: &mut MonitorState,
        topic: &'static str,
        received_ns: u64,
        valid: bool,
        msg: &T,
    ) {
        s.observe(Seen {
            valid,
            ..Seen::message(topic, received_ns, msg)
        });
    }

    /// A valid `msg` stamped `stamp_ns` with sequence number `seq`,
    /// received at `received_ns`: [`feed`] of [`stamped`].
    pub fn arrive<T: Message>(
        s: &mut MonitorState,
        topic: &'static str,
        received_ns: u64,
        msg: T,
        seq: u64,
        stamp_ns: u64,
    ) {
        feed(s, topic, received_ns, true, &stamped(msg, seq, stamp_ns));
    }

    pub fn committed_to_window() -> Estimate {
        let i = Intent::new(1, [0.0, 2.5], [-1.0, 0.0, 0.0, -0.5], 0.3, 1.8, 0.5);
        let e = Estimate::new(7, i, i, 0.4, &[0.1, 0.7, 0.1, 0.1], EvidenceKind::Hint, 5).unwrap();
        stamped(e, 1, 10)
    }

    pub fn state_with_traffic() -> MonitorState {
        let mut s = MonitorState::new("demo", scene(), topics::ALL_NAMES);
        let e = committed_to_window();
        feed(&mut s, topics::ESTIMATE.name, 20, true, &e);
        let hint = DirectionalHint::new(
            HintSource::Voice,
            Label::new("decoder", "pocketsphinx-en").unwrap(),
            4,
            [0.0, -1.0],
            [0.5, 0.2],
            0.0,
            0.9,
        );
        arrive(&mut s, topics::DIRECTIONAL_HINT.name, 30, hint, 0, 25);
        let sp = Setpoint::new(SetpointMode::Yielding, [0.0; 3], 0.0, 0);
        arrive(&mut s, topics::SETPOINT.name, 1_000, sp, 0, 900);
        for (i, x) in [0.0, 0.005, 0.05, 0.1].into_iter().enumerate() {
            let p = Pose::tracked([x, 0.0, 1.0], [0.1, 0.0, 0.0], 0.0);
            arrive(
                &mut s,
                topics::POSE.name,
                40 + i as u64,
                p,
                i as u64,
                35 + i as u64,
            );
        }
        s.set_nodes(
            vec![
                NodeSummary {
                    name: Some("hint-radio".into()),
                    pid: Some(12),
                    alive: true,
                },
                NodeSummary {
                    name: Some("hint-filter".into()),
                    pid: Some(11),
                    alive: false,
                },
                NodeSummary {
                    name: Some("hint-monitor".into()),
                    pid: Some(13),
                    alive: true,
                },
            ],
            "hint-monitor",
        );
        s
    }

    #[test]
    fn messages_update_the_posterior_the_hints_the_mode_and_the_trail() {
        let s = state_with_traffic();
        let post = s.posterior();
        assert_eq!(post[1], ("window".to_string(), 0.7));
        assert_eq!(s.last_evidence.map(|e| e.committed.goal), Some(1));
        assert_eq!(s.hints[0].source, "voice");
        assert_eq!(s.hints[0].decoder, "pocketsphinx-en");
        assert_eq!(s.hints[0].word(), "left");
        assert_eq!(s.radio_mode(1_100), RadioMode::Yielding);
        // Half a second without setpoints: the radio is not streaming anything.
        assert_eq!(s.radio_mode(1_100 + SETPOINT_STALE_NS), RadioMode::Silent);
        // 5 mm is no new trail point; 5 cm is.
        assert_eq!(s.trail, vec![[0.0, 0.0], [0.05, 0.0], [0.1, 0.0]]);
        let names: Vec<_> = s.nodes.iter().map(|n| n.name.clone().unwrap()).collect();
        assert_eq!(
            names,
            ["hint-filter", "hint-radio"],
            "sorted, the monitor itself left out"
        );
    }

    #[test]
    fn an_invalid_message_is_counted_but_never_shown() {
        let mut s = MonitorState::new("demo", scene(), topics::ALL_NAMES);
        let mut e = committed_to_window();
        e.posterior[0] = f64::NAN;
        feed(&mut s, topics::ESTIMATE.name, 20, false, &e);
        assert!(s.estimate.is_none());
        assert_eq!(s.watch.invalid, 1);
        assert_eq!(s.watch.traffic(topics::ESTIMATE.name).unwrap().received, 1);
    }

    #[test]
    fn only_the_newest_hints_are_kept_newest_first() {
        let mut s = MonitorState::new("demo", scene(), topics::ALL_NAMES);
        for id in 0..10 {
            let h = DirectionalHint::new(
                HintSource::Typed,
                Label::new("d", "typed").unwrap(),
                id,
                [1.0, 0.0],
                [0.0; 2],
                0.0,
                1.0,
            );
            arrive(&mut s, topics::DIRECTIONAL_HINT.name, id, h, id, id + 1);
        }
        let ids: Vec<u64> = s.hints.iter().map(|h| h.hint_id).collect();
        assert_eq!(ids, [9, 8, 7, 6, 5, 4]);
    }

    #[test]
    fn goals_beyond_the_scene_get_a_number_for_a_name() {
        assert_eq!(scene().goal_name(1), "window");
        assert_eq!(SceneInfo::default().goal_name(5), "goal 5");
    }
}
