//! What every chart shares: the page and its title, the axes' names, the legend and where it
//! goes, the palette, the axis range, the polylines of finite points, the plain chart of the
//! sizing figure, and the PNG's text chunks ([`annotate`]).

use crate::io::fonts::{self, draw_text, text_width};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::ops::Range;
use std::path::Path;

/// Colours of successive lines (Okabe–Ito, readable by colour-blind readers).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// The colour of the `k`th of `n` things that each need their own: the palette's first seven
/// (its yellow is faint on white), else `n` hues around the colour wheel.
pub(crate) fn colour(k: usize, n: usize) -> RGBColor {
    if n <= 7 {
        return PALETTE[k % 7];
    }
    let (r, g, b) = HSLColor(k as f64 / n as f64, 0.8, 0.42).rgb();
    RGBColor(r, g, b)
}

pub(super) const SHADE: RGBColor = RGBColor(200, 200, 200);
pub(super) const TITLE_PX: f64 = 24.0;
pub(super) const TEXT_PX: f64 = 14.0;
/// Height of a figure's title strip.
pub(super) const TITLE_H: u32 = 44;

pub(super) fn e(err: impl std::fmt::Display) -> String {
    err.to_string()
}

/// The axis range of `values`: their full range, or — when a few samples lie far outside the
/// rest — the 0.5 %–99.5 % quantiles, so the rest stay readable.
pub(super) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let (full_lo, full_hi) = (v[0], v[v.len() - 1]);
    let (q_lo, q_hi) = (q(0.005), q(0.995));
    let spread = (q_hi - q_lo).max(1e-12);
    let lo = if q_lo - full_lo > 2.0 * spread {
        q_lo
    } else {
        full_lo
    };
    let hi = if full_hi - q_hi > 2.0 * spread {
        q_hi
    } else {
        full_hi
    };
    let pad = ((hi - lo) * 0.08).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// A legend entry's sample.
#[derive(Clone, Copy)]
pub(crate) enum Key {
    Line { color: RGBColor, dashed: bool },
    Fill(RGBColor),
    Dot(RGBColor),
    Triangle(RGBColor),
    Square(RGBColor),
}

pub(super) type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A white page of `size` with `title` across its top; returns it and the area below the title.
pub(super) fn page<'a>(
    path: &'a Path,
    size: (u32, u32),
    title: &str,
) -> Result<(Root<'a>, Root<'a>), String> {
    fonts::register()?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    draw_text(
        &root,
        title,
        (size.0 as i32 / 2, 10),
        TITLE_PX,
        BLACK,
        (HPos::Center, VPos::Top),
        true,
    )?;
    let body = root.margin(TITLE_H, 0, 0, 0);
    Ok((root, body))
}

/// The axes' names of the plotting area `plot` (pixels of `root`): `x` centred below its tick
/// labels, `y` upright to the left of them (and `y2` to the right, for a second axis), each in
/// its colour.
pub(super) fn axis_names(
    root: &Root,
    plot: &(Range<i32>, Range<i32>),
    x: &str,
    y: (&str, RGBColor),
    y2: Option<(&str, RGBColor)>,
) -> Result<(), String> {
    let (xs, ys) = plot;
    let mid = (ys.start + ys.end) / 2;
    if !x.is_empty() {
        let at = ((xs.start + xs.end) / 2, ys.end + 26);
        draw_text(root, x, at, TEXT_PX, BLACK, (HPos::Center, VPos::Top), true)?;
    }
    draw_text(
        root,
        y.0,
        (xs.start - 66, mid),
        TEXT_PX,
        y.1,
        (HPos::Center, VPos::Center),
        false,
    )?;
    if let Some((name, c)) = y2 {
        let at = (xs.end + 66, mid);
        draw_text(
            root,
            name,
            at,
            TEXT_PX,
            c,
            (HPos::Center, VPos::Center),
            false,
        )?;
    }
    Ok(())
}

/// A legend's size in pixels.
pub(super) fn legend_size(root: &Root, entries: &[(Key, String)]) -> (i32, i32) {
    let text_w = entries
        .iter()
        .map(|(_, l)| text_width(root, l, TEXT_PX))
        .fold(0.0, f64::max) as i32;
    (text_w + 44, LEGEND_ROW * entries.len() as i32 + 10)
}

pub(super) const LEGEND_ROW: i32 = 18;

/// Where in the plotting area `plot` a legend of `size` covers the fewest of `points` (pixels):
/// its upper right corner when several tie, then upper left, lower right, lower left.
pub(super) fn legend_corner(
    plot: &(Range<i32>, Range<i32>),
    size: (i32, i32),
    points: &[(i32, i32)],
) -> (i32, i32) {
    let (w, h) = size;
    let (l, r) = (plot.0.start + 8, plot.0.end - 8 - w);
    let (t, b) = (plot.1.start + 8, plot.1.end - 8 - h);
    [(r, t), (l + 80, t), (r, b), (l + 80, b)]
        .into_iter()
        .min_by_key(|&(x, y)| {
            points
                .iter()
                .filter(|p| (x..x + w).contains(&p.0) && (y..y + h).contains(&p.1))
                .count()
        })
        .unwrap_or((r, t))
}

/// A legend in the upper (or `lower`) right corner of the plotting area `plot`.
pub(super) fn legend(
    root: &Root,
    plot: &(Range<i32>, Range<i32>),
    entries: &[(Key, String)],
    lower: bool,
) -> Result<(), String> {
    let (w, h) = legend_size(root, entries);
    let x0 = plot.0.end - 8 - w;
    let y0 = if lower {
        plot.1.end - 8 - h
    } else {
        plot.1.start + 8
    };
    legend_at(root, (x0, y0), entries)
}

/// A legend with its upper left corner at `at` (pixels of `root`).
pub(super) fn legend_at(
    root: &Root,
    at: (i32, i32),
    entries: &[(Key, String)],
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let row = LEGEND_ROW;
    let (w, h) = legend_size(root, entries);
    let (x0, y0) = at;
    let x1 = x0 + w;
    root.draw(&Rectangle::new(
        [(x0, y0), (x1, y0 + h)],
        WHITE.mix(0.88).filled(),
    ))
    .map_err(e)?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x1, y0 + h)],
        BLACK.stroke_width(1),
    ))
    .map_err(e)?;
    for (k, (key, label)) in entries.iter().enumerate() {
        let y = y0 + 5 + row * k as i32 + row / 2;
        let (a, b) = (x0 + 8, x0 + 30);
        match *key {
            Key::Line {
                color,
                dashed: false,
            } => root
                .draw(&PathElement::new(
                    vec![(a, y), (b, y)],
                    color.stroke_width(3),
                ))
                .map_err(e)?,
            Key::Line {
                color,
                dashed: true,
            } => {
                for s in [a, a + 9, a + 18] {
                    root.draw(&PathElement::new(
                        vec![(s, y), (s + 5, y)],
                        color.stroke_width(2),
                    ))
                    .map_err(e)?;
                }
            }
            Key::Fill(color) => root
                .draw(&Rectangle::new([(a, y - 6), (b, y + 6)], color.filled()))
                .map_err(e)?,
            Key::Dot(color) => root
                .draw(&Circle::new(((a + b) / 2, y), 5, color.filled()))
                .map_err(e)?,
            Key::Triangle(color) => root
                .draw(&TriangleMarker::new(((a + b) / 2, y), 6, color.filled()))
                .map_err(e)?,
            Key::Square(color) => root
                .draw(&Rectangle::new(
                    [(a + 5, y - 6), (b - 5, y + 6)],
                    color.stroke_width(2),
                ))
                .map_err(e)?,
        }
        draw_text(
            root,
            label,
            (b + 6, y),
            TEXT_PX,
            BLACK,
            (HPos::Left, VPos::Center),
            true,
        )?;
    }
    Ok(())
}

/// Where the points of `lines` fall in pixels of the page (at most about 2000 a line).
pub(super) fn pixels<'a>(
    chart: &ChartContext<BitMapBackend, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    lines: impl Iterator<Item = (&'a [f64], &'a [f64])>,
) -> Vec<(i32, i32)> {
    lines
        .flat_map(|(x, y)| {
            let step = (x.len() / 2000).max(1);
            x.iter()
                .zip(y)
                .step_by(step)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| chart.backend_coord(&(*a, *b)))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// A chart of one or more labelled series with their keys: `draw` draws on a chart built over
/// `x` and `y`; the title, axis names and legend are laid out here (for the sizing figure).
pub(crate) fn plain(
    path: &Path,
    size: (u32, u32),
    title: &str,
    (x, x_desc): (Range<f64>, &str),
    (y, y_desc): (Range<f64>, &str),
    keys: &[(Key, String)],
    draw: impl FnOnce(
        &mut ChartContext<BitMapBackend, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ) -> Result<(), String>,
) -> Result<(), String> {
    {
        let (root, body) = page(path, size, title)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x, y)
            .map_err(e)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", TEXT_PX))
            .draw()
            .map_err(e)?;
        draw(&mut chart)?;
        let plot = chart.plotting_area().get_pixel_range();
        axis_names(&root, &plot, x_desc, (y_desc, BLACK), None)?;
        legend(&root, &plot, keys, true)?;
        root.present().map_err(e)?;
    }
    let labels: Vec<&str> = keys.iter().map(|k| k.1.as_str()).collect();
    annotate(
        path,
        title,
        &format!("x: {x_desc} | y: {y_desc} | keys: {}", labels.join("; ")),
    )
}

/// Writes `title` and `description` into the PNG at `path` as international text chunks
/// (`iTXt`, UTF-8) after its header: image viewers show them, and a test can read what a figure
/// draws without reading its pixels.
pub(crate) fn annotate(path: &Path, title: &str, description: &str) -> Result<(), String> {
    let png = std::fs::read(path).map_err(e)?;
    // Signature (8 bytes) and IHDR (4 length, 4 type, 13 data, 4 CRC).
    const AFTER_IHDR: usize = 33;
    if png.len() < AFTER_IHDR || &png[12..16] != b"IHDR" {
        return Err(format!("{} is not a PNG", path.display()));
    }
    let mut out = png[..AFTER_IHDR].to_vec();
    for (key, text) in [
        ("Title", title),
        ("Description", description),
        ("Software", "dronecoil"),
    ] {
        let mut data = b"iTXt".to_vec();
        data.extend_from_slice(key.as_bytes());
        data.extend_from_slice(&[0, 0, 0, 0, 0]);
        data.extend_from_slice(text.as_bytes());
        out.extend_from_slice(&((data.len() - 4) as u32).to_be_bytes());
        out.extend_from_slice(&data);
        out.extend_from_slice(&crc32fast::hash(&data).to_be_bytes());
    }
    out.extend_from_slice(&png[AFTER_IHDR..]);
    std::fs::write(path, out).map_err(e)
}

/// The runs of finite points of a line, each a polyline.
pub(super) fn runs<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = Vec<(f64, f64)>> + 'a {
    let mut i = 0;
    std::iter::from_fn(move || {
        let ok = |k: usize| x[k].is_finite() && y[k].is_finite();
        let n = x.len().min(y.len());
        while i < n && !ok(i) {
            i += 1;
        }
        if i >= n {
            return None;
        }
        let start = i;
        while i < n && ok(i) {
            i += 1;
        }
        Some((start..i).map(|k| (x[k], y[k])).collect())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_breaks_a_line() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::NAN];
        let r: Vec<_> = runs(&x, &y).collect();
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }
}
