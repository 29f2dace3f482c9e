//! The scene as the paper's Figure 1 draws it: goals, obstacles, the vector
//! field of the committed LDS, the executed trajectory (and the blimp where it
//! is now), and the goal posterior as bars. Experiment 2's figure and the
//! monitor's snapshot.

use crate::{de, draw_legend, BarChart, Figure, Result, FONT, PALETTE};
use nalgebra::Vector2;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct SceneFigure {
    pub title: String,
    pub goals: Vec<(String, [f64; 2])>,
    /// The goal drawn in the highlight colour (the trial's target, the committed goal).
    pub highlight: Option<usize>,
    pub obstacles: Vec<([f64; 2], f64)>,
    pub start: [f64; 2],
    /// The committed LDS ẋ = A(x − x*) drawn as a field: A row-major, and x*.
    pub field: Option<([f64; 4], [f64; 2])>,
    /// The trial shown.
    pub trajectory: Vec<[f64; 2]>,
    /// The blimp now: position and heading ψ (rad, CCW from +x).
    pub blimp: Option<([f64; 2], f64)>,
    /// Every other trial's path, faint.
    pub others: Vec<Vec<[f64; 2]>>,
    /// Where each cue took effect, labelled.
    pub cue_marks: Vec<(String, [f64; 2])>,
    /// (x_min, x_max, y_min, y_max), metres.
    pub bounds: (f64, f64, f64, f64),
    pub posterior: BarChart,
}

impl Figure for SceneFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (w, _) = root.dim_in_pixel();
        let (left, right) = root.split_horizontally(w * 60 / 100);
        self.draw_scene(&left)?;
        self.posterior.draw(&right)
    }
}

impl SceneFigure {
    fn draw_scene<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        let (x0, x1, y0, y1) = self.bounds;
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.05))
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(de)?;

        if let Some((a, goal)) = &self.field {
            let a = nalgebra::Matrix2::new(a[0], a[1], a[2], a[3]);
            let g = Vector2::new(goal[0], goal[1]);
            let step = 0.35;
            let mut arrows = Vec::new();
            let mut y = y0 + step / 2.0;
            while y < y1 {
                let mut x = x0 + step / 2.0;
                while x < x1 {
                    let p = Vector2::new(x, y);
                    let v = a * (p - g);
                    if v.norm() > 1e-9 && (p - g).norm() > 0.15 {
                        arrows.push(arrow(p, v.normalize() * step * 0.7));
                    }
                    x += step;
                }
                y += step;
            }
            let field = RGBColor(120, 150, 200);
            chart
                .draw_series(
                    arrows
                        .into_iter()
                        .map(|pts| PathElement::new(pts, field.stroke_width(1))),
                )
                .map_err(de)?
                .label("committed LDS ẋ = A(x − x*)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], field));
        }
        for (c, r) in &self.obstacles {
            let pts: Vec<(f64, f64)> = (0..72)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 72.0;
                    (c[0] + r * a.cos(), c[1] + r * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts,
                    RGBColor(90, 90, 90).mix(0.6).filled(),
                )))
                .map_err(de)?;
        }
        let faint = BLACK.mix(0.12);
        if !self.others.is_empty() {
            chart
                .draw_series(self.others.iter().map(|t| {
                    PathElement::new(t.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(), faint)
                }))
                .map_err(de)?
                .label("other trials")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], faint));
        }
        let shown = PALETTE[5];
        chart
            .draw_series(std::iter::once(PathElement::new(
                self.trajectory
                    .iter()
                    .map(|p| (p[0], p[1]))
                    .collect::<Vec<_>>(),
                shown.stroke_width(3),
            )))
            .map_err(de)?
            .label("executed trajectory")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], shown.stroke_width(3))
            });
        for (i, (name, p)) in self.goals.iter().enumerate() {
            let color = if Some(i) == self.highlight {
                PALETTE[2]
            } else {
                PALETTE[0]
            };
            labelled_dot(&mut chart, *p, (7, color), name, [0.12, 0.32], 15)?;
        }
        chart
            .draw_series(std::iter::once(TriangleMarker::new(
                (self.start[0], self.start[1]),
                8,
                BLACK.filled(),
            )))
            .map_err(de)?;
        if let Some((p, heading)) = self.blimp {
            let p = Vector2::new(p[0], p[1]);
            let nose = Vector2::new(heading.cos(), heading.sin()) * 0.3;
            let blimp = PALETTE[3];
            chart
                .draw_series(std::iter::once(Circle::new((p.x, p.y), 9, blimp.filled())))
                .map_err(de)?
                .label("blimp (heading)")
                .legend(move |(x, y)| Circle::new((x + 7, y), 5, blimp.filled()));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    arrow(p, nose),
                    blimp.stroke_width(3),
                )))
                .map_err(de)?;
        }
        // A ring, drawn over the blimp, so the highlighted goal shows even when the blimp sits on it.
        if let Some((_, p)) = self.highlight.and_then(|i| self.goals.get(i)) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (p[0], p[1]),
                    13,
                    PALETTE[2].stroke_width(3),
                )))
                .map_err(de)?;
        }
        for (label, p) in &self.cue_marks {
            labelled_dot(&mut chart, *p, (5, BLACK), label, [0.1, -0.1], 14)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerLeft, 13)
    }
}

/// A dot of `radius` px at `p` and `text` beside it, `offset` metres away.
fn labelled_dot<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    p: [f64; 2],
    (radius, color): (u32, RGBColor),
    text: &str,
    offset: [f64; 2],
    font_size: u32,
) -> Result<()> {
    chart
        .draw_series(std::iter::once(Circle::new(
            (p[0], p[1]),
            radius,
            color.filled(),
        )))
        .map_err(de)?;
    chart
        .draw_series(std::iter::once(Text::new(
            text.to_string(),
            (p[0] + offset[0], p[1] + offset[1]),
            (FONT, font_size).into_font(),
        )))
        .map_err(de)?;
    Ok(())
}

/// A shaft from `p` along `d` with a two-stroke head.
fn arrow(p: Vector2<f64>, d: Vector2<f64>) -> Vec<(f64, f64)> {
    let tip = p + d;
    let back = -d * 0.3;
    let left = nalgebra::Rotation2::new(0.5) * back;
    let right = nalgebra::Rotation2::new(-0.5) * back;
    let pt = |v: Vector2<f64>| (v.x, v.y);
    vec![pt(p), pt(tip), pt(tip + left), pt(tip), pt(tip + right)]
}
