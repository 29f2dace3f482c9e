//! Circular obstacles and the record of every contact with them.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub center: Vector2<f64>,
    pub radius: f64,
}

impl Circle {
    /// Does a body of radius `body` at `position` touch this circle?
    pub fn touches(&self, position: Vector2<f64>, body: f64) -> bool {
        (position - self.center).norm() < self.radius + body
    }

    /// Does the segment a→b pass within `margin` of this circle?
    pub fn blocks_segment(&self, a: Vector2<f64>, b: Vector2<f64>, margin: f64) -> bool {
        let ab = b - a;
        let len2 = ab.norm_squared();
        let s = if len2 > 0.0 {
            ((self.center - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * s - self.center).norm() < self.radius + margin
    }
}

/// The start of one contact between the blimp and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    pub t: f64,
    pub obstacle: usize,
    pub position: [f64; 2],
}

/// Records each contact once, when it begins; the blimp is not deflected
/// (the sim reports collisions rather than hiding them with contact forces).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactTracker {
    in_contact: Vec<bool>,
    pub collisions: Vec<Collision>,
}

impl ContactTracker {
    pub fn new(obstacles: usize) -> Self {
        Self {
            in_contact: vec![false; obstacles],
            collisions: Vec::new(),
        }
    }

    pub fn update(&mut self, t: f64, obstacles: &[Circle], position: Vector2<f64>, body: f64) {
        for (i, o) in obstacles.iter().enumerate() {
            let touching = o.touches(position, body);
            if touching && !self.in_contact[i] {
                self.collisions.push(Collision {
                    t,
                    obstacle: i,
                    position: [position.x, position.y],
                });
            }
            self.in_contact[i] = touching;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blimp::{Blimp, BlimpParams, Drive};

    #[test]
    fn flying_through_a_circle_records_one_collision_at_first_contact() {
        let obstacles = [Circle {
            center: Vector2::new(2.0, 0.0),
            radius: 0.5,
        }];
        let p = BlimpParams::default();
        let mut b = Blimp::at_rest(Vector2::zeros(), 0.0);
        b.velocity = Vector2::new(0.4, 0.0);
        let mut contacts = ContactTracker::new(1);
        let dt = 1.0 / 120.0;
        for k in 0..(120 * 12) {
            b.step(&p, Drive::Track(Vector2::new(0.4, 0.0)), dt);
            contacts.update((k + 1) as f64 * dt, &obstacles, b.position, p.body_radius_m);
        }
        assert!(b.position.x > 4.0, "passed the obstacle: {}", b.position.x);
        assert_eq!(contacts.collisions.len(), 1);
        let c = contacts.collisions[0];
        // First contact when the body's edge reaches the circle: x ≈ 2 − 0.5 − 0.25.
        assert!((c.position[0] - 1.25).abs() < 0.01, "{:?}", c);
    }

    #[test]
    fn passing_beside_a_circle_records_nothing() {
        let obstacles = [Circle {
            center: Vector2::new(2.0, 0.0),
            radius: 0.5,
        }];
        let mut contacts = ContactTracker::new(1);
        for k in 0..50 {
            let x = Vector2::new(k as f64 * 0.1, 0.8);
            contacts.update(k as f64, &obstacles, x, 0.25);
        }
        assert!(contacts.collisions.is_empty());
        assert!(obstacles[0].blocks_segment(Vector2::zeros(), Vector2::new(4.0, 0.0), 0.0));
        assert!(!obstacles[0].blocks_segment(Vector2::zeros(), Vector2::new(0.0, 4.0), 0.3));
    }
}
