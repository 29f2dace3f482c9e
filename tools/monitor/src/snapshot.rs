//! `--snapshot FILE.png|svg`: the scene as the monitor sees it, drawn by
//! `hint-plots` (the same figure as Experiment 2's): goals (the committed
//! one highlighted), obstacles, the committed LDS field, the blimp's trail
//! and where it is now, the hints where they were given, the posterior bars.

use crate::state::MonitorState;
use hint_plots::{ticks_probability, BarChart, SceneFigure};
use std::path::Path;

/// Pixels of the snapshot.
pub const SIZE: (u32, u32) = (1300, 800);

pub fn figure(s: &MonitorState) -> SceneFigure {
    let mut goals = s.scene.goals.clone();
    if let Some(e) = &s.estimate {
        // Without a scene file the committed goal still shows, from the estimate.
        let g = e.committed.goal as usize;
        if g >= goals.len() {
            goals.resize_with(g + 1, || (String::new(), [f64::NAN; 2]));
            goals[g] = (s.scene.goal_name(g), e.committed.goal_position);
        }
    }
    goals.retain(|(_, p)| p[0].is_finite());
    let posterior = s.posterior();
    let bars = BarChart {
        title: "goal posterior now".into(),
        y_label: "P(goal)".into(),
        categories: posterior.iter().map(|(n, _)| n.clone()).collect(),
        series: vec![(
            "posterior".into(),
            posterior.iter().map(|(_, p)| *p).collect(),
        )],
        paper: None,
        y_max: 1.15,
        value_text: |v| format!("{v:.2}"),
        tick_text: ticks_probability,
    };
    let pose = s.pose.filter(|p| p.is_tracked());
    SceneFigure {
        title: format!("hint-monitor · domain {}", s.domain),
        highlight: s.estimate.map(|e| e.committed.goal as usize),
        obstacles: s.scene.obstacles.clone(),
        start: s.scene.start,
        // Before the first commitment on evidence the radio holds still: no field.
        field: s
            .estimate
            .filter(|e| e.commitments > 0)
            .map(|e| (e.committed.a, e.committed.goal_position)),
        trajectory: s.trail.clone(),
        blimp: pose.map(|p| ([p.position[0], p.position[1]], p.heading)),
        others: Vec::new(),
        cue_marks: s
            .hints
            .iter()
            .map(|h| (format!("{} \"{}\"", h.source, h.word()), h.position))
            .collect(),
        bounds: bounds(&goals, &s.trail, s.scene.start),
        goals,
        posterior: bars,
    }
}

/// Everything drawn, with a margin, as (x_min, x_max, y_min, y_max).
fn bounds(
    goals: &[(String, [f64; 2])],
    trail: &[[f64; 2]],
    start: [f64; 2],
) -> (f64, f64, f64, f64) {
    let pts = goals
        .iter()
        .map(|(_, p)| *p)
        .chain(trail.iter().copied())
        .chain([start]);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    const MARGIN_M: f64 = 0.8;
    (x0 - MARGIN_M, x1 + MARGIN_M, y0 - MARGIN_M, y1 + MARGIN_M)
}

pub fn save(s: &MonitorState, path: &Path) -> Result<(), hint_plots::PlotError> {
    hint_plots::save_as(&figure(s), path, SIZE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::tests::state_with_traffic;

    #[test]
    fn the_figure_holds_the_scene_the_commitment_the_trail_and_the_hints() {
        let mut s = state_with_traffic();
        s.estimate.as_mut().unwrap().commitments = 1;
        let f = figure(&s);
        assert_eq!(f.goals.len(), 4);
        assert_eq!(f.highlight, Some(1));
        assert_eq!(f.field, Some(([-1.0, 0.0, 0.0, -0.5], [0.0, 2.5])));
        assert_eq!(f.trajectory.len(), 3);
        assert_eq!(f.blimp, Some(([0.1, 0.0], 0.0)));
        assert_eq!(f.cue_marks[0].0, "voice \"left\"");
        assert_eq!(f.posterior.series[0].1, vec![0.1, 0.7, 0.1, 0.1]);
        let (x0, x1, y0, y1) = f.bounds;
        assert!(x0 < -2.5 && x1 > 2.5 && y0 < -2.5 && y1 > 2.5);
    }

    #[test]
    fn before_any_commitment_no_field_is_drawn() {
        let s = state_with_traffic();
        assert_eq!(s.estimate.unwrap().commitments, 0);
        assert!(figure(&s).field.is_none());
    }
}
