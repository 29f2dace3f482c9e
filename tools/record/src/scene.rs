//! The lab as a Foxglove `SceneUpdate`: goals (the committed one green),
//! obstacles, the blimp, its trail, and the committed LDS ẋ = A(x − x*) as
//! a field of arrows on a grid over the scene.

use foxglove::messages::{
    ArrowPrimitive, Color, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use hint_intent::SceneFile;
use hint_msgs::Estimate;
use std::collections::VecDeque;

/// The frame every scene entity and pose is in: the lab's world frame (z up).
pub const FRAME: &str = "world";
/// Height the goals are drawn at (the blimp flies at about this height).
const GOAL_HEIGHT_M: f64 = 1.0;
/// Trail: one point per this many poses (120 Hz / 12 = 10 Hz), this many points (30 s).
const TRAIL_EVERY: u64 = 12;
const TRAIL_POINTS: usize = 300;
/// Field arrows every this many metres, over the goals' extent plus a margin.
const FIELD_SPACING_M: f64 = 0.5;
const FIELD_MARGIN_M: f64 = 1.0;
const BLIMP_RADIUS_M: f64 = 0.25;

/// What the scene shows now; updated from poses and estimates.
#[derive(Debug, Clone)]
pub struct SceneView {
    goals: Vec<(String, [f64; 2])>,
    obstacles: Vec<([f64; 2], f64)>,
    blimp: Option<([f64; 3], f64)>,
    trail: VecDeque<[f64; 3]>,
    poses_seen: u64,
    committed: Option<Estimate>,
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn yaw_pose(p: [f64; 3], yaw: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: p[2],
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: (yaw / 2.0).sin(),
            w: (yaw / 2.0).cos(),
        }),
    })
}

fn entity(id: &str, stamp: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: FRAME.into(),
        id: id.into(),
        ..Default::default()
    }
}

impl SceneView {
    pub fn new(scene: Option<&SceneFile>) -> Self {
        let (goals, obstacles) = match scene {
            Some(s) => (
                s.goal
                    .iter()
                    .map(|g| (g.name.clone(), g.position))
                    .collect(),
                s.obstacle.iter().map(|o| (o.center, o.radius)).collect(),
            ),
            None => (Vec::new(), Vec::new()),
        };
        Self {
            goals,
            obstacles,
            blimp: None,
            trail: VecDeque::with_capacity(TRAIL_POINTS),
            poses_seen: 0,
            committed: None,
        }
    }

    /// Takes a pose in; true when the trail gained a point (time to redraw the blimp).
    pub fn observe_pose(&mut self, pose: &hint_msgs::Pose) -> bool {
        if !pose.is_tracked() {
            return false;
        }
        self.blimp = Some((pose.position, pose.heading));
        self.poses_seen += 1;
        if self.poses_seen % TRAIL_EVERY != 1 {
            return false;
        }
        if self.trail.len() == TRAIL_POINTS {
            self.trail.pop_front();
        }
        self.trail.push_back(pose.position);
        true
    }

    pub fn observe_estimate(&mut self, estimate: &Estimate) {
        self.committed = Some(*estimate);
    }

    /// The blimp and its trail.
    pub fn blimp_update(&self, stamp: Timestamp) -> SceneUpdate {
        let mut entities = Vec::new();
        if let Some((p, heading)) = self.blimp {
            let mut blimp = entity("blimp", stamp);
            let d = 2.0 * BLIMP_RADIUS_M;
            blimp.spheres.push(SpherePrimitive {
                pose: yaw_pose(p, heading),
                size: Some(Vector3 {
                    x: d,
                    y: d * 0.7,
                    z: d * 0.7,
                }),
                color: color(0.9, 0.9, 0.95, 0.8),
            });
            blimp.arrows.push(ArrowPrimitive {
                pose: yaw_pose(p, heading),
                shaft_length: 0.35,
                shaft_diameter: 0.03,
                head_length: 0.1,
                head_diameter: 0.07,
                color: color(1.0, 0.5, 0.0, 1.0),
            });
            entities.push(blimp);
        }
        let mut trail = entity("trail", stamp);
        if self.trail.len() >= 2 {
            trail.lines.push(LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: yaw_pose([0.0; 3], 0.0),
                thickness: 0.02,
                scale_invariant: false,
                points: self
                    .trail
                    .iter()
                    .map(|p| Point3 {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    })
                    .collect(),
                color: color(0.2, 0.6, 1.0, 0.9),
                ..Default::default()
            });
        }
        entities.push(trail);
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// Goals (the committed one green, with its posterior), obstacles and the committed field.
    pub fn layout_update(&self, stamp: Timestamp) -> SceneUpdate {
        let committed_goal = self.committed.map(|e| e.committed.goal as usize);
        let posterior: Vec<f64> = self
            .committed
            .as_ref()
            .map(|e| e.posterior().to_vec())
            .unwrap_or_default();
        let mut goals = entity("goals", stamp);
        for (i, (name, p)) in self.goals.iter().enumerate() {
            let at = [p[0], p[1], GOAL_HEIGHT_M];
            let is_committed = committed_goal == Some(i);
            let c = if is_committed {
                color(0.1, 0.8, 0.2, 0.9)
            } else {
                color(0.6, 0.6, 0.6, 0.6)
            };
            goals.spheres.push(SpherePrimitive {
                pose: yaw_pose(at, 0.0),
                size: Some(Vector3 {
                    x: 0.3,
                    y: 0.3,
                    z: 0.3,
                }),
                color: c,
            });
            let label = match posterior.get(i) {
                Some(p) => format!("{name} {:.0}%", p * 100.0),
                None => name.clone(),
            };
            goals.texts.push(TextPrimitive {
                pose: yaw_pose([at[0], at[1], at[2] + 0.3], 0.0),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: color(1.0, 1.0, 1.0, 1.0),
                text: label,
            });
        }
        let mut obstacles = entity("obstacles", stamp);
        for (c, r) in &self.obstacles {
            obstacles.cylinders.push(CylinderPrimitive {
                pose: yaw_pose([c[0], c[1], 1.0], 0.0),
                size: Some(Vector3 {
                    x: 2.0 * r,
                    y: 2.0 * r,
                    z: 2.0,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: color(0.8, 0.2, 0.2, 0.5),
            });
        }
        let mut field = entity("lds_field", stamp);
        if let Some(e) = &self.committed {
            field.arrows = self.field_arrows(e.committed.a, e.committed.goal_position);
        }
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![goals, obstacles, field],
        }
    }

    /// ẋ = A(x − x*) on a grid: each arrow along the velocity, its length
    /// growing with the speed up to the grid spacing.
    fn field_arrows(&self, a: [f64; 4], goal: [f64; 2]) -> Vec<ArrowPrimitive> {
        let (mut lo, mut hi) = ([goal[0], goal[1]], [goal[0], goal[1]]);
        for (_, p) in &self.goals {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let steps = |k: usize| ((hi[k] - lo[k] + 2.0 * FIELD_MARGIN_M) / FIELD_SPACING_M) as usize;
        let mut arrows = Vec::new();
        for i in 0..=steps(0) {
            for j in 0..=steps(1) {
                let x = lo[0] - FIELD_MARGIN_M + i as f64 * FIELD_SPACING_M;
                let y = lo[1] - FIELD_MARGIN_M + j as f64 * FIELD_SPACING_M;
                let (dx, dy) = (x - goal[0], y - goal[1]);
                let v = [a[0] * dx + a[1] * dy, a[2] * dx + a[3] * dy];
                let speed = v[0].hypot(v[1]);
                if !speed.is_finite() || speed < 1e-6 {
                    continue;
                }
                let length = FIELD_SPACING_M * 0.8 * (speed / (speed + 0.5));
                arrows.push(ArrowPrimitive {
                    pose: yaw_pose([x, y, 0.05], v[1].atan2(v[0])),
                    shaft_length: length * 0.75,
                    shaft_diameter: 0.015,
                    head_length: length * 0.25,
                    head_diameter: 0.05,
                    color: color(0.3, 0.9, 0.9, 0.8),
                });
            }
        }
        arrows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_points_at_the_goal() {
        let view = SceneView::new(None);
        // A = −I: straight at the goal from everywhere.
        let arrows = view.field_arrows([-1.0, 0.0, 0.0, -1.0], [1.0, 0.0]);
        assert!(!arrows.is_empty());
        for arrow in &arrows {
            let pose = arrow.pose.as_ref().unwrap();
            let p = pose.position.as_ref().unwrap();
            let q = pose.orientation.as_ref().unwrap();
            let yaw = 2.0 * q.z.atan2(q.w);
            let to_goal = (0.0 - p.y).atan2(1.0 - p.x);
            let diff = (yaw - to_goal + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(
                diff.abs() < 1e-9,
                "arrow at ({}, {}) points {yaw}",
                p.x,
                p.y
            );
        }
    }
}
