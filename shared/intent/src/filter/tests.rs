//! The filter's rules, each against numbers worked by hand.

use super::*;
use crate::evidence::{HintSource, NAME_CONFUSION};
use crate::likelihood::{direction_log_likelihood, named_goal_log_likelihood, push_log_likelihood};
use crate::params::FilterConfig;
use crate::scene::{Goal, GoalPrior};
use nalgebra::Vector2;
use std::f64::consts::PI;

fn goal(name: &str, x: f64, y: f64) -> Goal {
    Goal {
        name: name.into(),
        position: Vector2::new(x, y),
    }
}

/// Left (0, 2), ahead (3, 0), right (0, −2) of a robot at the origin facing +x.
fn three_goals() -> Scene {
    Scene::uniform(vec![
        goal("left", 0.0, 2.0),
        goal("ahead", 3.0, 0.0),
        goal("right", 0.0, -2.0),
    ])
    .unwrap()
}

fn params(n: usize) -> FilterParams {
    let mut c = FilterConfig::default();
    c.particles = n;
    c.validate().unwrap()
}

fn hint(dx: f64, dy: f64) -> DirectionalHint {
    DirectionalHint {
        direction: Vector2::new(dx, dy),
        position: Vector2::zeros(),
        heading: 0.0,
        source: HintSource::Voice,
    }
}

/// A straight push from the origin towards `to` at 0.3 m/s, `n` samples at 120 Hz.
fn push_towards(to: Vector2<f64>, n: usize) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
    let dir = to.normalize();
    let xs = (0..n).map(|t| dir * 0.3 * t as f64 / 120.0).collect();
    let vs = vec![dir * 0.3; n];
    (xs, vs)
}

/// Every particle's shape, bit for bit (also used by the new-task tests).
pub(super) fn shapes(f: &IntentFilter) -> Vec<(u64, u64, u64)> {
    let p = f.particles();
    (0..p.len())
        .map(|i| {
            let s = p.shape(i);
            (s.theta1.to_bits(), s.theta2.to_bits(), s.r.to_bits())
        })
        .collect()
}

#[test]
fn right_hint_favours_goal_on_the_right() {
    let mut f = IntentFilter::new(three_goals(), params(2000), 1).unwrap();
    f.direction(&hint(0.0, 1.0)).unwrap();
    let post = f.posterior();
    assert!(post[2] > 0.6 && post[2] > 5.0 * post[0], "{post:?}");
    assert_eq!(f.committed().goal, 2);
    // Turned to face +y, the robot has the goal at (3, 0) on its right.
    let mut f = IntentFilter::new(three_goals(), params(2000), 1).unwrap();
    f.direction(&DirectionalHint {
        heading: PI / 2.0,
        ..hint(0.0, 1.0)
    })
    .unwrap();
    assert_eq!(f.committed().goal, 1, "{:?}", f.posterior());
}

#[test]
fn hint_posterior_is_the_prior_times_the_likelihood() {
    // With a uniform prior the posterior is exact up to the particle counts.
    let mut f = IntentFilter::new(three_goals(), params(3000), 4).unwrap();
    let counts: Vec<f64> = f.particles().counts().iter().map(|&c| c as f64).collect();
    f.direction(&hint(1.0, 0.0)).unwrap();
    let p = *f.params();
    let lik: Vec<f64> = f
        .scene()
        .goals
        .iter()
        .map(|g| {
            direction_log_likelihood(
                &p,
                g.position,
                Vector2::new(1.0, 0.0),
                Vector2::zeros(),
                0.0,
            )
            .exp()
        })
        .collect();
    let z: f64 = counts.iter().zip(&lik).map(|(c, l)| c * l).sum();
    for k in 0..3 {
        assert!((f.posterior()[k] - counts[k] * lik[k] / z).abs() < 1e-12);
    }
}

#[test]
fn push_kernel_matches_the_reference_likelihood() {
    // Before the first push ς = 1, so the first increment sees the prior's shapes as drawn.
    let mut f = IntentFilter::new(three_goals(), params(500), 2).unwrap();
    let before = f.clone();
    let (xs, vs) = push_towards(Vector2::new(1.0, -0.4), 12);
    f.push(&PushIncrement {
        positions: &xs,
        velocities: &vs,
        last: false,
    })
    .unwrap();
    let p = *f.params();
    for i in 0..before.particles().len() {
        let g = before.scene().position(before.particles().goal(i));
        let reference = push_log_likelihood(&p, &before.particles().shape(i), g, &xs, &vs);
        // The push loop works in f32 (see kernels::push_log_likelihood): a few
        // 1e-6 per cosine for the stiffest shapes, so ~1e-6 on an increment
        // worth ~0.2; the f64 reference is the exact value.
        assert!(
            (f.log_w[i] - reference).abs() < 2e-6,
            "particle {i}: {} vs {reference}",
            f.log_w[i]
        );
    }
}

#[test]
fn increments_sum_to_the_one_shot_log_likelihood() {
    let p = params(100);
    let shape = Shape {
        theta1: 0.3,
        theta2: 1.9,
        r: 0.4,
    };
    let g = Vector2::new(2.0, -1.0);
    let (xs, vs) = push_towards(Vector2::new(1.0, -0.2), 600);
    let whole = push_log_likelihood(&p, &shape, g, &xs, &vs);
    // Splits of 12, of 7, and one uneven split.
    for cut in [12usize, 7, 250] {
        let parts: f64 = xs
            .chunks(cut)
            .zip(vs.chunks(cut))
            .map(|(x, v)| push_log_likelihood(&p, &shape, g, x, v))
            .sum();
        assert!((parts - whole).abs() < 1e-12, "{parts} vs {whole}");
    }
    // N_τ = 600 samples: the total is κ_p times the mean cosine.
    let mean_cos: f64 = xs
        .iter()
        .zip(&vs)
        .map(|(x, v)| crate::likelihood::push_cosine(&shape, g, *x, *v))
        .sum::<f64>()
        / 600.0;
    assert!((whole - 10.0 * mean_cos).abs() < 1e-12);
}

#[test]
fn a_push_towards_a_goal_commits_to_it_after_its_last_increment() {
    let mut f = IntentFilter::new(three_goals(), params(2000), 3).unwrap();
    let (xs, vs) = push_towards(Vector2::new(3.0, 0.0), 600);
    let initial = *f.committed();
    let increments: Vec<_> = xs.chunks(12).zip(vs.chunks(12)).collect();
    for (i, (x, v)) in increments.iter().enumerate() {
        let last = i + 1 == increments.len();
        let out = f
            .push(&PushIncrement {
                positions: x,
                velocities: v,
                last,
            })
            .unwrap();
        assert_eq!(out.committed, last);
        if !last {
            assert_eq!(*f.committed(), initial, "no commitment mid-push");
        }
    }
    assert_eq!(f.committed().goal, 1, "{:?}", f.posterior());
    assert!(!f.push_active());
}

#[test]
fn an_abandoned_push_commits_on_the_samples_that_arrived() {
    let mut f = IntentFilter::new(three_goals(), params(2000), 3).unwrap();
    assert!(f.abandon_push().is_none(), "no push under way");
    let (xs, vs) = push_towards(Vector2::new(3.0, 0.0), 600);
    // Half the window arrives, then the detector dies.
    for (x, v) in xs.chunks(12).zip(vs.chunks(12)).take(25) {
        let out = f
            .push(&PushIncrement {
                positions: x,
                velocities: v,
                last: false,
            })
            .unwrap();
        assert!(!out.committed);
    }
    let commitments = f.commitments();
    let out = f.abandon_push().expect("a push was under way");
    assert!(out.committed);
    assert_eq!(f.commitments(), commitments + 1);
    assert!(!f.push_active());
    assert_eq!(f.committed().goal, 1, "{:?}", f.posterior());
}

#[test]
fn shapes_are_frozen_before_the_first_push() {
    let mut f = IntentFilter::new(three_goals(), params(1000), 5).unwrap();
    let mut known = shapes(&f);
    known.sort();
    for d in [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
        f.direction(&hint(d.0, d.1)).unwrap();
        assert_eq!(f.varsigma(), 1.0);
    }
    // Resampling copies shapes; with no push none has moved. (The floor is not
    // reached by three mild hints on 1000 particles.)
    for s in shapes(&f) {
        assert!(
            known.binary_search(&s).is_ok(),
            "a shape moved before the first push"
        );
    }
}

/// ς worked by hand: the mean cosine between each sample's velocity and the
/// velocity `est` predicts there, over `xs`/`vs`, floored at 0.
fn mean_cosine_at(
    f: &IntentFilter,
    est: &Estimate,
    xs: &[Vector2<f64>],
    vs: &[Vector2<f64>],
) -> f64 {
    let g = f.scene().position(est.goal);
    let sum: f64 = xs
        .iter()
        .zip(vs)
        .map(|(x, v)| {
            let predicted = est.matrix() * (x - g);
            predicted.dot(v) / (predicted.norm() * v.norm())
        })
        .sum();
    (sum / xs.len() as f64).max(0.0)
}

#[test]
fn varsigma_is_the_mean_cosine_so_far_at_the_estimate_each_step_leaves() {
    let mut f = IntentFilter::new(three_goals(), params(1000), 6).unwrap();
    // A push that sets off towards "ahead" and swings round towards "left":
    // the estimate moves during the push, and ς follows the estimate of
    // each step over every sample so far, the last step included.
    let xs: Vec<_> = (0..240)
        .map(|t| Vector2::new(0.002 * t as f64, 0.2 * (t as f64 / 240.0).powi(2)))
        .collect();
    let vs: Vec<_> = (0..240)
        .map(|t| {
            let turn = std::f64::consts::FRAC_PI_2 * t as f64 / 240.0;
            Vector2::new(turn.cos(), turn.sin()) * 0.3
        })
        .collect();
    let committed_before = *f.committed();
    let mut provisional_goals = Vec::new();
    for (i, (x, v)) in xs.chunks(12).zip(vs.chunks(12)).enumerate() {
        let last = i == 19;
        f.push(&PushIncrement {
            positions: x,
            velocities: v,
            last,
        })
        .unwrap();
        let so_far = 12 * (i + 1);
        let want = mean_cosine_at(&f, f.provisional(), &xs[..so_far], &vs[..so_far]);
        assert!(
            (f.varsigma() - want).abs() < 1e-12,
            "step {i}: ς {} but the mean cosine at the provisional estimate is {want}",
            f.varsigma()
        );
        provisional_goals.push(f.provisional().goal);
        if !last {
            assert_eq!(*f.committed(), committed_before, "no commitment mid-push");
        }
    }
    // After the last increment the estimate ς was taken at is the committed one.
    assert_eq!(f.committed(), f.provisional());
    let at_committed = mean_cosine_at(&f, f.committed(), &xs, &vs);
    assert!((f.varsigma() - at_committed).abs() < 1e-12);
    // ς keeps its value after the push, through a hint.
    let kept = f.varsigma();
    f.direction(&hint(1.0, 0.0)).unwrap();
    assert_eq!(f.varsigma(), kept);
    // A new push starts its own mean.
    let (px, pv) = push_towards(Vector2::new(0.0, -2.0), 12);
    f.push(&PushIncrement {
        positions: &px,
        velocities: &pv,
        last: false,
    })
    .unwrap();
    let want = mean_cosine_at(&f, f.provisional(), &px, &pv);
    assert!((f.varsigma() - want).abs() < 1e-12);
}

#[test]
fn during_a_first_push_varsigma_rises_as_samples_agree_with_the_provisional_estimate() {
    let mut f = IntentFilter::new(three_goals(), params(2000), 3).unwrap();
    let (xs, mut vs) = push_towards(Vector2::new(3.0, 0.0), 600);
    // The hand fumbles first: the first increment's velocities turn a full
    // circle, which no estimate agrees with; then the blimp coasts straight
    // at "ahead".
    for (t, v) in vs.iter_mut().take(12).enumerate() {
        let a = std::f64::consts::TAU * t as f64 / 12.0;
        *v = Vector2::new(a.cos(), a.sin()) * 0.3;
    }
    let mut sigmas = Vec::new();
    for (i, (x, v)) in xs.chunks(12).zip(vs.chunks(12)).enumerate() {
        f.push(&PushIncrement {
            positions: x,
            velocities: v,
            last: i == 49,
        })
        .unwrap();
        sigmas.push(f.varsigma());
    }
    assert_eq!(f.committed().goal, 1, "{:?}", f.posterior());
    // Scored at each step's own estimate, ς climbs as the straight samples
    // outweigh the fumble: low after the first increment, near 1 at the end.
    assert!(sigmas[0] < 0.5, "first increment: ς = {}", sigmas[0]);
    assert!(sigmas[5] > sigmas[0] + 0.2, "{sigmas:?}");
    assert!(sigmas[49] > sigmas[5] && sigmas[49] > 0.9, "{sigmas:?}");
}

#[test]
fn varsigma_is_floored_at_zero() {
    // r_min = 1 makes every particle's A = −I: each predicts the straight
    // flow to its goal, so a push away from every goal has a negative mean
    // cosine at any estimate, and ς is its floor.
    let mut c = FilterConfig::default();
    c.particles = 300;
    c.r_min = 1.0;
    let mut f = IntentFilter::new(three_goals(), c.validate().unwrap(), 4).unwrap();
    // Far out beyond "ahead" (3, 0) and drifting further: away from all three.
    let xs: Vec<_> = (0..24)
        .map(|t| Vector2::new(10.0 + 0.01 * t as f64, 0.0))
        .collect();
    let vs = vec![Vector2::new(0.3, 0.0); 24];
    for (i, (x, v)) in xs.chunks(12).zip(vs.chunks(12)).enumerate() {
        f.push(&PushIncrement {
            positions: x,
            velocities: v,
            last: i == 1,
        })
        .unwrap();
        let g = f.scene().position(f.provisional().goal);
        let raw: f64 = xs[..12 * (i + 1)]
            .iter()
            .zip(&vs)
            .map(|(x, v)| {
                let p = f.provisional().matrix() * (x - g);
                p.dot(v) / (p.norm() * v.norm())
            })
            .sum::<f64>()
            / (12 * (i + 1)) as f64;
        assert!(raw < -0.9, "the push disagrees with the estimate: {raw}");
        assert_eq!(f.varsigma(), 0.0);
    }
}

#[test]
fn the_floor_holds_and_a_correct_cue_recovers_the_true_goal() {
    let mut f = IntentFilter::new(three_goals(), params(2000), 7).unwrap();
    // Ten strongly misleading "left" hints.
    for _ in 0..10 {
        f.direction(&hint(0.0, -1.0)).unwrap();
        assert!(
            f.particles().counts().iter().all(|&c| c >= 5),
            "{:?}",
            f.particles().counts()
        );
    }
    assert_eq!(f.committed().goal, 0);
    assert_eq!(
        f.particles().counts()[2],
        5,
        "the right goal sits on the floor"
    );
    // The truth was "right": a few correct hints bring it back.
    let mut steps = 0;
    while f.committed().goal != 2 {
        f.direction(&hint(0.0, 1.0)).unwrap();
        steps += 1;
        assert!(
            steps <= 3,
            "no recovery after {steps} hints: {:?}",
            f.posterior()
        );
    }
}

#[test]
fn explicit_fractions_place_exact_particle_counts() {
    let scene = Scene::new(
        three_goals().goals,
        GoalPrior::Fractions(vec![0.4, 0.3, 0.3]),
    )
    .unwrap();
    let f = IntentFilter::new(scene, params(2000), 8).unwrap();
    assert_eq!(f.particles().counts(), &[800, 600, 600]);
    assert_eq!(f.committed().goal, 0);
}

#[test]
fn a_fixed_seed_gives_identical_output() {
    let run = |seed| {
        let mut f = IntentFilter::new(three_goals(), params(1000), seed).unwrap();
        let (xs, vs) = push_towards(Vector2::new(1.0, -1.0), 120);
        for (i, (x, v)) in xs.chunks(12).zip(vs.chunks(12)).enumerate() {
            f.push(&PushIncrement {
                positions: x,
                velocities: v,
                last: i == 9,
            })
            .unwrap();
        }
        f.direction(&hint(0.0, 1.0)).unwrap();
        (
            f.posterior().to_vec(),
            *f.committed(),
            f.varsigma(),
            shapes(&f),
        )
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11).3, run(12).3);
}

#[test]
fn rejected_evidence_leaves_the_state_unchanged() {
    let mut f = IntentFilter::new(three_goals(), params(300), 9).unwrap();
    f.direction(&hint(1.0, 0.0)).unwrap();
    let before = f.clone();
    let x = [Vector2::new(0.0, 0.0), Vector2::new(f64::NAN, 0.0)];
    let v = [Vector2::new(0.1, 0.0); 2];
    let bad_pushes = [
        PushIncrement {
            positions: &x,
            velocities: &v,
            last: true,
        },
        PushIncrement {
            positions: &x[..1],
            velocities: &v,
            last: false,
        },
        PushIncrement {
            positions: &[],
            velocities: &[],
            last: false,
        },
    ];
    for p in &bad_pushes {
        assert!(f.push(p).is_err());
        assert_eq!(f, before);
    }
    let bad_hints = [
        hint(0.0, 0.0),
        hint(f64::INFINITY, 0.0),
        DirectionalHint {
            heading: f64::NAN,
            ..hint(1.0, 0.0)
        },
        DirectionalHint {
            position: Vector2::new(0.0, f64::NAN),
            ..hint(1.0, 0.0)
        },
    ];
    for h in &bad_hints {
        assert!(f.direction(h).is_err());
        assert_eq!(f, before);
    }
}

#[test]
fn too_few_particles_for_the_floor_is_refused() {
    assert!(matches!(
        IntentFilter::new(three_goals(), params(14), 0),
        Err(FilterError::TooFewParticles { .. })
    ));
    assert!(IntentFilter::new(three_goals(), params(15), 0).is_ok());
}

#[test]
fn a_restored_checkpoint_continues_exactly() {
    let mut f = IntentFilter::new(three_goals(), params(800), 13).unwrap();
    let (xs, vs) = push_towards(Vector2::new(1.0, -1.0), 36);
    for (i, (x, v)) in xs.chunks(12).zip(vs.chunks(12)).enumerate() {
        f.push(&PushIncrement {
            positions: x,
            velocities: v,
            last: i == 1,
        })
        .unwrap();
    }
    let c = f.checkpoint();
    let mut g = IntentFilter::restore(three_goals(), params(800), c.clone()).unwrap();
    assert_eq!(g, f);
    // Mid-push state and generator carry over: both go on identically.
    f.direction(&hint(0.0, 1.0)).unwrap();
    g.direction(&hint(0.0, 1.0)).unwrap();
    assert_eq!(g, f);
    // Another scene or other parameters are refused.
    let other = Scene::uniform(vec![
        goal("a", 1.0, 1.0),
        goal("b", 2.0, 2.0),
        goal("c", 3.0, 3.0),
    ])
    .unwrap();
    assert_eq!(
        IntentFilter::restore(other, params(800), c.clone()),
        Err(FilterError::CheckpointMismatch)
    );
    assert!(IntentFilter::restore(three_goals(), params(900), c).is_err());
}

fn named(goal: usize, confusion: f64) -> NamedGoal {
    NamedGoal {
        goal,
        confusion,
        source: HintSource::Voice,
    }
}

#[test]
fn a_named_goal_posterior_is_the_prior_times_the_confusion_likelihood() {
    // Worked by hand: K = 3, c = 0.1: the named goal's particles are each
    // worth 0.9, the other two goals' 0.05.
    let mut f = IntentFilter::new(three_goals(), params(3000), 4).unwrap();
    let counts: Vec<f64> = f.particles().counts().iter().map(|&c| c as f64).collect();
    let out = f.named_goal(&named(2, 0.1)).unwrap();
    assert!(out.committed);
    let lik = [0.05, 0.05, 0.9];
    for (k, l) in lik.iter().enumerate() {
        assert!((named_goal_log_likelihood(k, 2, 3, 0.1).exp() - l).abs() < 1e-15);
    }
    let z: f64 = counts.iter().zip(&lik).map(|(c, l)| c * l).sum();
    for k in 0..3 {
        assert!((f.posterior()[k] - counts[k] * lik[k] / z).abs() < 1e-12);
    }
    assert_eq!(f.committed().goal, 2);
    // With one goal a name says nothing.
    assert_eq!(named_goal_log_likelihood(0, 0, 1, 0.1), 0.0);
}

#[test]
fn a_misheard_name_is_outweighed_by_the_next_cues() {
    // "right" heard as the name of "left", then two hints that say "right":
    // a documented 5% confusion leaves room for the truth.
    let mut f = IntentFilter::new(three_goals(), params(2000), 5).unwrap();
    f.named_goal(&named(0, NAME_CONFUSION)).unwrap();
    assert_eq!(f.committed().goal, 0);
    f.direction(&hint(0.0, 1.0)).unwrap();
    f.direction(&hint(0.0, 1.0)).unwrap();
    assert_eq!(f.committed().goal, 2, "{:?}", f.posterior());
}

#[test]
fn a_bad_named_goal_is_refused_and_changes_nothing() {
    let mut f = IntentFilter::new(three_goals(), params(300), 9).unwrap();
    let before = f.clone();
    assert_eq!(
        f.named_goal(&named(3, 0.05)),
        Err(EvidenceError::UnknownGoal { goal: 3, goals: 3 })
    );
    for c in [0.0, 1.0, -0.1, f64::NAN] {
        assert!(matches!(
            f.named_goal(&named(1, c)),
            Err(EvidenceError::BadConfusion(_))
        ));
    }
    assert_eq!(f, before);
}

/// Two threads split every particle loop (the resampling's running sums
/// too); the steps must still come out bit for bit as on one. 40 000
/// particles: several walk blocks per thread, resampling split mid-goal
/// once a hint has made the goals uneven. The workspace builds this crate
/// with `parallel` (the bench needs it), so the workspace's tests run this.
#[cfg(feature = "parallel")]
#[test]
fn two_threads_step_to_the_same_bits_as_one() {
    let mut one = IntentFilter::new(three_goals(), params(40_000), 17).unwrap();
    let mut two = IntentFilter::new(three_goals(), params(40_000), 17).unwrap();
    two.set_threads(2);
    let (xs, vs) = push_towards(Vector2::new(1.0, 1.0), 120);
    let increments: Vec<_> = xs.chunks(12).zip(vs.chunks(12)).collect();
    for f in [&mut one, &mut two] {
        f.direction(&hint(0.3, 1.0)).unwrap();
        for (i, (x, v)) in increments.iter().enumerate() {
            f.push(&PushIncrement {
                positions: x,
                velocities: v,
                last: i + 1 == increments.len(),
            })
            .unwrap();
        }
        f.direction(&hint(1.0, -0.2)).unwrap();
    }
    assert_eq!(shapes(&one), shapes(&two));
    let goals = |f: &IntentFilter| {
        (0..f.particles().len())
            .map(|i| f.particles().goal(i))
            .collect::<Vec<_>>()
    };
    assert_eq!(goals(&one), goals(&two));
    let bits = |f: &IntentFilter| {
        f.posterior()
            .iter()
            .map(|p| p.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&two));
    let middle = one.particles().len() / 2;
    assert!(
        (0..3).any(|g| {
            let r = one.particles().group(g);
            r.start < middle && middle < r.end
        }),
        "the resampling split falls inside a goal: {:?}",
        one.particles().counts()
    );
}
