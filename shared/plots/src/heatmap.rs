//! A heat map over a two-parameter grid, each cell annotated.

use crate::{category_label, de, Figure, Result, FONT};
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct HeatMap {
    pub title: String,
    pub x_name: String,
    pub y_name: String,
    pub x_values: Vec<String>,
    pub y_values: Vec<String>,
    /// value[iy][ix] (the colour, scaled to the grid's range).
    pub value: Vec<Vec<f64>>,
    /// Text in each cell, same indexing.
    pub annotation: Vec<Vec<String>>,
    /// The cell of the filter's defaults, outlined.
    pub highlight: Option<(usize, usize)>,
}

impl Figure for HeatMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (nx, ny) = (self.x_values.len(), self.y_values.len());
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 20))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(-0.5f64..(nx as f64 - 0.5), -0.5f64..(ny as f64 - 0.5))
            .map_err(de)?;
        let (xs, ys) = (self.x_values.clone(), self.y_values.clone());
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx + 1)
            .y_labels(ny + 1)
            .x_label_formatter(&|x| category_label(&xs, *x))
            .y_label_formatter(&|y| category_label(&ys, *y))
            .x_desc(&self.x_name)
            .y_desc(&self.y_name)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(de)?;
        // Colour spans this grid's own range, so small differences show.
        let all = self.value.iter().flatten().copied();
        let lo = all.clone().fold(f64::INFINITY, f64::min);
        let hi = all.fold(f64::NEG_INFINITY, f64::max);
        let span = if hi > lo { hi - lo } else { 1.0 };
        root.draw(&Text::new(
            format!(
                "colour: {:.0}% (dark) to {:.0}% (light)",
                100.0 * lo,
                100.0 * hi
            ),
            (14, root.dim_in_pixel().1 as i32 - 20),
            (FONT, 13).into_font(),
        ))
        .map_err(de)?;
        for iy in 0..ny {
            for ix in 0..nx {
                let v = ((self.value[iy][ix] - lo) / span).clamp(0.0, 1.0);
                let color: RGBColor = ViridisRGB.get_color(v as f32);
                let (x, y) = (ix as f64, iy as f64);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                        color.filled(),
                    )))
                    .map_err(de)?;
                let ink = if v > 0.6 { BLACK } else { WHITE };
                for (line, text) in self.annotation[iy][ix].lines().enumerate() {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            text.to_string(),
                            (x - 0.3, y + 0.22 - 0.22 * line as f64),
                            (FONT, 15).into_font().color(&ink),
                        )))
                        .map_err(de)?;
                }
            }
        }
        if let Some((ix, iy)) = self.highlight {
            let (x, y) = (ix as f64, iy as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.48, y - 0.48), (x + 0.48, y + 0.48)],
                    RED.stroke_width(3),
                )))
                .map_err(de)?;
        }
        Ok(())
    }
}
