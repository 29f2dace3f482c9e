//! A scene file as the simulated lab uses it: the filter's goals and prior,
//! plus the obstacles and the blimp's start pose.

use crate::obstacles::Circle;
use hint_intent::{Scene, SceneError, SceneFile};
use nalgebra::Vector2;

#[derive(Debug, Clone, PartialEq)]
pub struct LabScene {
    pub scene: Scene,
    pub obstacles: Vec<Circle>,
    pub start_position: Vector2<f64>,
    /// Radians, CCW from +x.
    pub start_heading: f64,
}

impl LabScene {
    /// Validate the file (goals, prior, obstacles); a missing `[start]` is the origin facing +x.
    pub fn from_file(file: &SceneFile) -> Result<Self, SceneError> {
        let scene = file.to_scene()?;
        let obstacles = file
            .obstacle
            .iter()
            .map(|o| Circle {
                center: Vector2::new(o.center[0], o.center[1]),
                radius: o.radius,
            })
            .collect();
        let (start_position, start_heading) = match &file.start {
            Some(s) => (
                Vector2::new(s.position[0], s.position[1]),
                s.heading_deg.to_radians(),
            ),
            None => (Vector2::zeros(), 0.0),
        };
        Ok(Self {
            scene,
            obstacles,
            start_position,
            start_heading,
        })
    }

    pub fn goal_positions(&self) -> Vec<Vector2<f64>> {
        self.scene.goals.iter().map(|g| g.position).collect()
    }

    /// Each goal's name and (x, y), as figures draw them.
    pub fn named_goal_points(&self) -> Vec<(String, [f64; 2])> {
        self.scene
            .goals
            .iter()
            .map(|g| (g.name.clone(), [g.position.x, g.position.y]))
            .collect()
    }

    /// Each obstacle's centre (x, y) and radius, as figures draw them.
    pub fn obstacle_discs(&self) -> Vec<([f64; 2], f64)> {
        self.obstacles
            .iter()
            .map(|o| ([o.center.x, o.center.y], o.radius))
            .collect()
    }
}
