//! Invariants of the filter over random scenes and random evidence.

use hint_intent::{
    DirectionalHint, FilterConfig, Goal, HintSource, IntentFilter, PushIncrement, Scene,
};
use nalgebra::Vector2;
use proptest::prelude::*;
use std::f64::consts::PI;

#[derive(Debug, Clone)]
enum Cue {
    Push {
        start: (f64, f64),
        velocity: (f64, f64),
        samples: usize,
        last: bool,
    },
    Hint {
        direction: (f64, f64),
        position: (f64, f64),
        heading_deg: f64,
    },
}

fn cue() -> impl Strategy<Value = Cue> {
    prop_oneof![
        (
            (-5.0..5.0f64, -5.0..5.0f64),
            (-1.0..1.0f64, -1.0..1.0f64),
            1usize..30,
            any::<bool>()
        )
            .prop_map(|(start, velocity, samples, last)| Cue::Push {
                start,
                velocity,
                samples,
                last
            }),
        (
            (-1.0..1.0f64, -1.0..1.0f64),
            (-5.0..5.0f64, -5.0..5.0f64),
            -360.0..360.0f64
        )
            .prop_filter("non-zero direction", |(d, _, _)| d.0 != 0.0 || d.1 != 0.0)
            .prop_map(|(direction, position, heading_deg)| Cue::Hint {
                direction,
                position,
                heading_deg
            }),
    ]
}

fn scene(k: usize) -> Scene {
    // Goals on a circle, so none repeats.
    let goals = (0..k)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / k as f64;
            Goal {
                name: format!("g{i}"),
                position: Vector2::new(3.0 * a.cos(), 3.0 * a.sin()),
            }
        })
        .collect();
    Scene::uniform(goals).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn invariants_hold_after_every_step(
        k in 1usize..8,
        n in 60usize..400,
        m in 0usize..8,
        seed in any::<u64>(),
        cues in prop::collection::vec(cue(), 1..14),
    ) {
        let mut config = FilterConfig { particles: n.max(k * m), floor_m: m, ..FilterConfig::default() };
        // Strong evidence makes the floor bite.
        config.kappa_d = 500.0;
        config.kappa_p = 80.0;
        let p = config.validate().unwrap();
        let mut f = IntentFilter::new(scene(k), p, seed).unwrap();
        for c in &cues {
            match *c {
                Cue::Push { start, velocity, samples, last } => {
                    let v = Vector2::new(velocity.0, velocity.1);
                    let xs: Vec<_> = (0..samples)
                        .map(|t| Vector2::new(start.0, start.1) + v * (t as f64 / 120.0))
                        .collect();
                    let vs = vec![v; samples];
                    f.push(&PushIncrement { positions: &xs, velocities: &vs, last }).unwrap();
                }
                Cue::Hint { direction, position, heading_deg } => {
                    f.direction(&DirectionalHint {
                        direction: Vector2::new(direction.0, direction.1),
                        position: Vector2::new(position.0, position.1),
                        heading: heading_deg.to_radians(),
                        source: HintSource::Voice,
                    }).unwrap();
                }
            }
            let sum: f64 = f.posterior().iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9, "posterior sums to {}", sum);
            prop_assert!(f.posterior().iter().all(|w| w.is_finite() && *w >= 0.0));
            let set = f.particles();
            prop_assert_eq!(set.len(), p.particles);
            prop_assert_eq!(set.counts().iter().sum::<usize>(), p.particles);
            for (goal, &count) in set.counts().iter().enumerate() {
                prop_assert!(count >= m, "goal {} holds {} < {}", goal, count, m);
            }
            for i in 0..set.len() {
                let s = set.shape(i);
                prop_assert!((0.0..PI).contains(&s.theta1), "theta1 {}", s.theta1);
                prop_assert!((0.0..PI).contains(&s.theta2), "theta2 {}", s.theta2);
                prop_assert!((p.r_min..=1.0).contains(&s.r), "r {}", s.r);
                prop_assert!(s.separation() >= p.min_sep, "separation {}", s.separation());
                prop_assert!(set.goal(i) < k);
            }
            prop_assert!((0.0..=1.0).contains(&f.varsigma()));
            prop_assert!(f.committed().goal < k);
        }
    }
}
