//! Grouped bars: a value per category for one or two sets, each set on its own y axis, each
//! bar's value written over it.

use super::frame::*;
use crate::io::fonts::draw_text;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::path::Path;

/// One set of bars: a value per category, on its own y axis.
pub(crate) struct Bars<'a> {
    pub(crate) label: String,
    pub(crate) values: &'a [f64],
    pub(crate) color: RGBColor,
    /// The axis's name.
    pub(crate) y_desc: String,
    /// How a bar's value is written above it (`None`: not written).
    pub(crate) value: Option<&'a dyn Fn(f64) -> String>,
}

/// Grouped bars into `path`: per category, one bar of each set side by side (NaN: no bar). One
/// set has the left axis; a second has its own on the right, its name in its colour.
pub(crate) fn bars(
    path: &Path,
    title: &str,
    x_desc: &str,
    categories: &[String],
    sets: &[Bars],
) -> Result<(), String> {
    if sets.is_empty() || sets.len() > 2 {
        return Err("grouped bars take one or two sets".into());
    }
    let n = categories.len().max(1);
    let axis = |s: &Bars| {
        let (lo, hi) = range(s.values.iter().copied().chain([0.0]));
        let span = hi - lo;
        // Bars stand on zero: the axis starts there unless a value is below it, with room over
        // the bars for the values written there.
        let room = if s.value.is_some() { 0.08 * span } else { 0.0 };
        let finite = || s.values.iter().copied().filter(|v| v.is_finite());
        let lo = if finite().any(|v| v < 0.0) {
            lo - room
        } else {
            0.0
        };
        let hi = if finite().any(|v| v > 0.0) {
            hi + room
        } else {
            0.0_f64.max(hi)
        };
        (lo, hi)
    };
    let (a0, a1) = axis(&sets[0]);
    let right_axis = if sets.len() == 2 { 90 } else { 0 };
    {
        let (root, body) = page(path, (1200, 700), title)?;
        let chart = ChartBuilder::on(&body)
            .margin(16)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .right_y_label_area_size(right_axis)
            .build_cartesian_2d(0.0..n as f64, a0..a1)
            .map_err(e)?;
        // The second set's axis on the right (one set: the same axis again, not drawn); set
        // before the mesh, which then leaves the right side to it.
        let (b0, b1) = sets.get(1).map_or((a0, a1), axis);
        let mut chart = chart.set_secondary_coord(0.0..n as f64, b0..b1);
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .label_style(("sans-serif", TEXT_PX))
            .draw()
            .map_err(e)?;
        let k = sets.len() as f64;
        let slot = |i: usize, j: usize| {
            let w = 0.8 / k;
            let x = i as f64 + 0.1 + w * j as f64;
            (x + 0.04 * w, x + 0.96 * w)
        };
        let bar = |i: usize, j: usize, v: f64, c: RGBColor| {
            let (l, r) = slot(i, j);
            Rectangle::new([(l, 0.0), (r, v)], c.filled())
        };
        let finite = |s: &'_ Bars<'_>| {
            s.values
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .collect::<Vec<_>>()
        };
        chart
            .draw_series(
                finite(&sets[0])
                    .into_iter()
                    .map(|(i, v)| bar(i, 0, v, sets[0].color)),
            )
            .map_err(e)?;
        let plot = chart.plotting_area().get_pixel_range();
        let to_px = |x: f64, y: f64, (lo, hi): (f64, f64)| {
            let fx = x / n as f64;
            let fy = (y - lo) / (hi - lo);
            (
                plot.0.start + (fx * f64::from(plot.0.end - plot.0.start)) as i32,
                plot.1.end - (fy * f64::from(plot.1.end - plot.1.start)) as i32,
            )
        };
        let mut written = vec![((a0, a1), 0usize)];
        if let Some(s) = sets.get(1) {
            chart
                .configure_secondary_axes()
                .label_style(("sans-serif", TEXT_PX))
                .draw()
                .map_err(e)?;
            chart
                .draw_secondary_series(finite(s).into_iter().map(|(i, v)| bar(i, 1, v, s.color)))
                .map_err(e)?;
            written.push(((b0, b1), 1));
        }
        for &(ax, j) in &written {
            let s = &sets[j];
            if let Some(f) = s.value {
                for (i, v) in finite(s) {
                    let (l, r) = slot(i, j);
                    let (px, py) = to_px(0.5 * (l + r), v, ax);
                    let (vpos, dy) = if v >= 0.0 {
                        (VPos::Bottom, -4)
                    } else {
                        (VPos::Top, 4)
                    };
                    draw_text(
                        &root,
                        &f(v),
                        (px, py + dy),
                        13.0,
                        BLACK,
                        (HPos::Center, vpos),
                        true,
                    )?;
                }
            }
        }
        // Category labels under their groups: every one while they fit, else every k-th.
        let every = n.div_ceil(24);
        for (i, c) in categories
            .iter()
            .enumerate()
            .filter(|(i, _)| i % every == 0)
        {
            let (px, _) = to_px(i as f64 + 0.5, a0, (a0, a1));
            draw_text(
                &root,
                c,
                (px, plot.1.end + 8),
                13.0,
                BLACK,
                (HPos::Center, VPos::Top),
                true,
            )?;
        }
        let y2 = sets.get(1).map(|s| (s.y_desc.as_str(), s.color));
        let y1c = if sets.len() == 2 {
            sets[0].color
        } else {
            BLACK
        };
        axis_names(&root, &plot, "", (&sets[0].y_desc, y1c), y2)?;
        if !x_desc.is_empty() {
            let at = ((plot.0.start + plot.0.end) / 2, plot.1.end + 34);
            draw_text(
                &root,
                x_desc,
                at,
                TEXT_PX,
                BLACK,
                (HPos::Center, VPos::Top),
                true,
            )?;
        }
        if sets.len() > 1 {
            let keys: Vec<(Key, String)> = sets
                .iter()
                .map(|s| (Key::Fill(s.color), s.label.clone()))
                .collect();
            legend(&root, &plot, &keys, false)?;
        }
        root.present().map_err(e)?;
    }
    let description: Vec<String> = sets
        .iter()
        .map(|s| {
            let v: Vec<String> = s.values.iter().map(|v| format!("{v}")).collect();
            format!(
                "bars: {} | y: {} | x: {x_desc} | categories: {} | values: {}",
                s.label,
                s.y_desc,
                categories.join("; "),
                v.join("; ")
            )
        })
        .collect();
    annotate(path, title, &description.join("\n"))
}
