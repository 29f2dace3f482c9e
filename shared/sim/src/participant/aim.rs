//! Where the participant aims a cue: straight at the target, or, when an
//! obstacle blocks that line, at a visible goal that leads around it.

use crate::obstacles::Circle;
use nalgebra::Vector2;
use rand::Rng;

/// Is the straight line from `from` to `to` blocked by any obstacle?
pub fn blocked(obstacles: &[Circle], from: Vector2<f64>, to: Vector2<f64>, clearance: f64) -> bool {
    obstacles
        .iter()
        .any(|o| o.blocks_segment(from, to, clearance))
}

/// A goal (other than the target) reachable in a straight line from `from`
/// and with a clear line on to the target, with the shortest detour; near-ties
/// (within `tie_fraction`) are broken at random.
pub fn waypoint<R: Rng + ?Sized>(
    rng: &mut R,
    goals: &[Vector2<f64>],
    target: usize,
    obstacles: &[Circle],
    from: Vector2<f64>,
    clearance: f64,
    tie_fraction: f64,
) -> Option<usize> {
    let t = goals[target];
    let candidates: Vec<(usize, f64)> = goals
        .iter()
        .enumerate()
        .filter(|(i, g)| {
            *i != target
                && !blocked(obstacles, from, **g, clearance)
                && !blocked(obstacles, **g, t, clearance)
        })
        .map(|(i, g)| (i, (g - from).norm() + (t - g).norm()))
        .collect();
    let best = candidates.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
    let near: Vec<usize> = candidates
        .iter()
        .filter(|c| c.1 <= best * (1.0 + tie_fraction))
        .map(|c| c.0)
        .collect();
    if near.is_empty() {
        None
    } else {
        Some(near[rng.random_range(0..near.len())])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_blocked_target_is_approached_by_a_neighbour_on_either_side() {
        let goals = [
            Vector2::new(4.0, 0.0),
            Vector2::new(2.0, 2.2),
            Vector2::new(2.0, -2.2),
            Vector2::new(-3.0, 0.0),
        ];
        let obstacles = [Circle {
            center: Vector2::new(2.0, 0.0),
            radius: 0.6,
        }];
        assert!(blocked(&obstacles, Vector2::zeros(), goals[0], 0.3));
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let picks: Vec<_> = (0..40)
            .map(|_| waypoint(&mut rng, &goals, 0, &obstacles, Vector2::zeros(), 0.3, 0.1).unwrap())
            .collect();
        assert!(
            picks.iter().all(|&p| p == 1 || p == 2),
            "never the far goal: {picks:?}"
        );
        assert!(picks.contains(&1) && picks.contains(&2));
    }
}
