//! Tracks seen from above at one scale, a colour and a legend entry per vehicle, the pads
//! marked with their names.

use super::frame::*;
use crate::io::fonts::draw_text;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::path::Path;

/// One vehicle's track seen from above.
pub(crate) struct Track<'a> {
    pub(crate) label: String,
    pub(crate) x: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) color: RGBColor,
}

/// Tracks seen from above into `path`, x and y at one scale (a metre is as long across as up),
/// with `pads` (name, x, y) marked. Each track is drawn narrower than the one before it, so
/// tracks flown over the same ground show as nested stripes, every one visible.
pub(crate) fn tracks(
    path: &Path,
    title: &str,
    tracks: &[Track],
    pads: &[(String, f64, f64)],
) -> Result<(), String> {
    let (margin, x_area, y_area) = (12u32, 40u32, 80u32);
    let finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect::<Vec<_>>()
    };
    let xs: Vec<f64> = tracks
        .iter()
        .flat_map(|t| finite(t.x))
        .chain(pads.iter().map(|p| p.1))
        .collect();
    let ys: Vec<f64> = tracks
        .iter()
        .flat_map(|t| finite(t.y))
        .chain(pads.iter().map(|p| p.2))
        .collect();
    let span = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
    };
    let ((xl, xh), (yl, yh)) = (span(&xs), span(&ys));
    let pad = 0.06 * (xh - xl).max(yh - yl).max(1.0);
    let (xl, xh, yl, yh) = (xl - pad, xh + pad, yl - pad, yh + pad);
    let width = 1200u32;
    let pw = f64::from(width - 2 * margin - y_area);
    let ph = (pw * (yh - yl) / (xh - xl)).clamp(360.0, 1000.0);
    // One scale for both axes: the smaller of the two, the other range widened to fit.
    let s = (pw / (xh - xl)).min(ph / (yh - yl));
    let (cx, cy) = (0.5 * (xl + xh), 0.5 * (yl + yh));
    let (hx, hy) = (0.5 * pw / s, 0.5 * ph / s);
    let height = TITLE_H + ph as u32 + 2 * margin + x_area;
    let n = tracks.len();
    {
        let (root, body) = page(path, (width, height), title)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(cx - hx..cx + hx, cy - hy..cy + hy)
            .map_err(e)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", TEXT_PX))
            .draw()
            .map_err(e)?;
        for (k, t) in tracks.iter().enumerate() {
            let w = if n <= 6 {
                2 + 2 * (n - 1 - k) as u32
            } else {
                2
            };
            for pts in runs(t.x, t.y) {
                chart
                    .draw_series(LineSeries::new(pts, t.color.stroke_width(w)))
                    .map_err(e)?;
            }
        }
        let plot = chart.plotting_area().get_pixel_range();
        for (name, x, y) in pads {
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.15, y - 0.15), (x + 0.15, y + 0.15)],
                    BLACK.stroke_width(2),
                )])
                .map_err(e)?;
            let fx = (x - (cx - hx)) / (2.0 * hx);
            let fy = (y - (cy - hy)) / (2.0 * hy);
            let px = plot.0.start + (fx * f64::from(plot.0.end - plot.0.start)) as i32;
            let py = plot.1.end - (fy * f64::from(plot.1.end - plot.1.start)) as i32;
            draw_text(
                &root,
                name,
                (px, py + 14),
                12.0,
                BLACK,
                (HPos::Center, VPos::Top),
                true,
            )?;
        }
        axis_names(&root, &plot, "x [m]", ("y [m]", BLACK), None)?;
        let mut keys: Vec<(Key, String)> = tracks
            .iter()
            .map(|t| {
                (
                    Key::Line {
                        color: t.color,
                        dashed: false,
                    },
                    t.label.clone(),
                )
            })
            .collect();
        if !pads.is_empty() {
            keys.push((Key::Square(BLACK), "pad".into()));
        }
        let points = pixels(&chart, tracks.iter().map(|t| (t.x, t.y)));
        let at = legend_corner(&plot, legend_size(&root, &keys), &points);
        legend_at(&root, at, &keys)?;
        root.present().map_err(e)?;
    }
    let names: Vec<&str> = tracks.iter().map(|t| t.label.as_str()).collect();
    let pad_names: Vec<String> = pads
        .iter()
        .map(|(n, x, y)| format!("{n} ({x}, {y})"))
        .collect();
    annotate(
        path,
        title,
        &format!(
            "tracks from above | x: x [m] | y: y [m] | scale: {:.3} px/m across and up | lines: {} | pads: {}",
            s,
            names.join("; "),
            pad_names.join("; ")
        ),
    )
}
