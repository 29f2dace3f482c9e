//! Grouped bar charts, with the paper's value as a black bar where it has one.

use crate::{category_label, de, draw_legend, Figure, Result, FONT, PALETTE};
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct BarChart {
    pub title: String,
    pub y_label: String,
    pub categories: Vec<String>,
    /// (series name, one value per category).
    pub series: Vec<(String, Vec<f64>)>,
    /// The paper's value per category, drawn as a black line across the group.
    pub paper: Option<Vec<Option<f64>>>,
    pub y_max: f64,
    /// How a bar's value is printed above it.
    pub value_text: fn(f64) -> String,
    /// How the y axis' tick values are printed.
    pub tick_text: fn(&f64) -> String,
}

/// At most two decimals, no trailing zeros (tick values carry rounding noise).
pub fn ticks_plain(v: &f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// A probability axis: nothing above 1.
pub fn ticks_probability(v: &f64) -> String {
    if *v <= 1.0 + 1e-9 {
        ticks_plain(v)
    } else {
        String::new()
    }
}

pub fn ticks_integer(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        String::new()
    }
}

pub fn ticks_percent(v: &f64) -> String {
    if *v <= 1.0 + 1e-9 {
        format!("{:.0}%", 100.0 * v)
    } else {
        String::new()
    }
}

impl Figure for BarChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let n = self.categories.len();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 22))
            .margin(14)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..self.y_max)
            .map_err(de)?;
        let names = self.categories.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n + 1)
            .x_label_formatter(&|x| category_label(&names, *x))
            .y_label_formatter(&self.tick_text)
            .y_desc(&self.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(de)?;
        let m = self.series.len().max(1) as f64;
        let group = 0.8;
        let w = group / m;
        for (s, (name, values)) in self.series.iter().enumerate() {
            let color = PALETTE[s % PALETTE.len()];
            let x0 = |i: usize| i as f64 - group / 2.0 + s as f64 * w;
            chart
                .draw_series(values.iter().enumerate().map(|(i, v)| {
                    Rectangle::new(
                        [(x0(i) + 0.01, 0.0), (x0(i) + w - 0.01, *v)],
                        color.filled(),
                    )
                }))
                .map_err(de)?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 6), (x + 14, y + 6)], color.filled())
                });
            chart
                .draw_series(values.iter().enumerate().map(|(i, v)| {
                    Text::new(
                        (self.value_text)(*v),
                        (x0(i) + w * 0.15, v + self.y_max * 0.045),
                        (FONT, 14).into_font(),
                    )
                }))
                .map_err(de)?;
        }
        if let Some(paper) = &self.paper {
            let marks: Vec<(usize, f64)> = paper
                .iter()
                .enumerate()
                .filter_map(|(i, v)| v.map(|v| (i, v)))
                .collect();
            if !marks.is_empty() {
                chart
                    .draw_series(marks.iter().map(|&(i, v)| {
                        let x = i as f64;
                        PathElement::new(vec![(x - 0.45, v), (x + 0.45, v)], BLACK.stroke_width(3))
                    }))
                    .map_err(de)?
                    .label("paper")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(3))
                    });
                chart
                    .draw_series(marks.iter().map(|&(i, v)| {
                        Text::new(
                            format!("paper {}", (self.value_text)(v)),
                            (i as f64 + 0.12, v + self.y_max * 0.06),
                            (FONT, 13).into_font(),
                        )
                    }))
                    .map_err(de)?;
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 14)
    }
}
