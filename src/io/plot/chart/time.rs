//! Stacked time-series panels over one time axis: each line drawn in its layer's order
//! (estimates, the truth over them, references dashed on top), the spans where estimates mean
//! nothing shaded, the legend in the corner that hides the fewest points.

use super::frame::{
    Key, Root, SHADE, TEXT_PX, annotate, axis_names, e, legend_at, legend_corner, legend_size,
    page, pixels, range, runs,
};
use plotters::prelude::*;
use std::path::Path;

/// What a line is, which sets the order lines are drawn in: estimates first, the truth over
/// them, references and commands (dashed) on top.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Layer {
    /// An estimate or an observer's output.
    Estimate,
    /// What the simulation holds true (and any other signal).
    Truth,
    /// A reference, command or measurement: dashed.
    Reference,
}

/// One line of a panel (a NaN breaks it: nothing is drawn there).
pub(crate) struct Line<'a> {
    pub(crate) label: String,
    pub(crate) x: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) color: RGBColor,
    pub(crate) layer: Layer,
}

/// One panel: its y axis, its lines, and the spans of x shaded behind them.
pub(crate) struct Panel<'a> {
    pub(crate) y_desc: String,
    pub(crate) lines: Vec<Line<'a>>,
    /// Smallest span of the y axis.
    pub(crate) min_span: f64,
    /// Spans of x shaded grey, and the legend's words for them.
    pub(crate) shade: Vec<(f64, f64)>,
    pub(crate) shade_label: String,
}

/// Draws `panels` stacked over a shared time axis into `path` (PNG).
pub(crate) fn panels(
    path: &Path,
    title: &str,
    x_desc: &str,
    panels: &[Panel],
) -> Result<(), String> {
    let height = 60 + 300 * panels.len() as u32;
    {
        let (root, body) = page(path, (1200, height), title)?;
        let areas = body.split_evenly((panels.len(), 1));
        // Time runs from the first sample to the last, without the values' padding.
        let (x0, x1) = panels
            .iter()
            .flat_map(|p| p.lines.iter().flat_map(|l| l.x.iter().copied()))
            .filter(|t| t.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(&root, area, p, (x0, x1), x_desc)?;
        }
        root.present().map_err(e)?;
    }
    let description: Vec<String> = panels
        .iter()
        .map(|p| {
            let lines: Vec<&str> = p.lines.iter().map(|l| l.label.as_str()).collect();
            let mut d = format!(
                "panel: {} | x: {x_desc} | lines: {}",
                p.y_desc,
                lines.join("; ")
            );
            if !p.shade.is_empty() {
                d += &format!(" | shaded: {} ({} spans)", p.shade_label, p.shade.len());
            }
            d
        })
        .collect();
    annotate(path, title, &description.join("\n"))
}

fn draw_panel(
    root: &Root,
    area: &Root,
    p: &Panel,
    x: (f64, f64),
    x_desc: &str,
) -> Result<(), String> {
    let (mut y0, mut y1) = range(p.lines.iter().flat_map(|l| l.y.iter().copied()));
    if y1 - y0 < p.min_span {
        let mid = 0.5 * (y0 + y1);
        (y0, y1) = (mid - 0.5 * p.min_span, mid + 0.5 * p.min_span);
    }
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", TEXT_PX))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(p.shade.iter().map(|&(a, b)| {
            // At least 3 px wide (of the about 1100 across), so a brief span still shows.
            let b = b.max(a + 3.0 * (x.1 - x.0) / 1100.0);
            Rectangle::new(
                [(a.max(x.0), y0), (b.min(x.1), y1)],
                SHADE.mix(0.45).filled(),
            )
        }))
        .map_err(e)?;
    let mut order: Vec<&Line> = p.lines.iter().collect();
    order.sort_by_key(|l| l.layer);
    for l in order {
        for pts in runs(l.x, l.y) {
            // A value beyond the axis (its range leaves out a few far samples) is drawn on the
            // frame, so that no line leaves its panel.
            let pts: Vec<(f64, f64)> = pts.into_iter().map(|(a, b)| (a, b.clamp(y0, y1))).collect();
            match l.layer {
                Layer::Reference => chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, l.color.stroke_width(1)))
                    .map(|_| ()),
                Layer::Truth => chart
                    .draw_series(LineSeries::new(pts, l.color.stroke_width(2)))
                    .map(|_| ()),
                Layer::Estimate => chart
                    .draw_series(LineSeries::new(pts, l.color.stroke_width(1)))
                    .map(|_| ()),
            }
            .map_err(e)?;
        }
    }
    let plot = chart.plotting_area().get_pixel_range();
    axis_names(root, &plot, x_desc, (&p.y_desc, BLACK), None)?;
    let mut keys: Vec<(Key, String)> = p
        .lines
        .iter()
        .map(|l| {
            let dashed = l.layer == Layer::Reference;
            (
                Key::Line {
                    color: l.color,
                    dashed,
                },
                l.label.clone(),
            )
        })
        .collect();
    if !p.shade.is_empty() {
        keys.push((Key::Fill(SHADE), p.shade_label.clone()));
    }
    let points = pixels(&chart, p.lines.iter().map(|l| (l.x, l.y)));
    let at = legend_corner(&plot, legend_size(root, &keys), &points);
    legend_at(root, at, &keys)
}
