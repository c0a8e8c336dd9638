//! Stacked time-series panels, grouped bars and tracks seen from above, drawn with plotters in
//! the bundled font. Every word is laid out by [`fonts::draw_text`] (plotters draws only the
//! tick labels), and each PNG carries its title and what it draws as text chunks
//! ([`annotate`]): `Title`, and `Description` with a line per panel (its axes and its lines).

use crate::io::fonts::{self, draw_text, text_width};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::ops::Range;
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

const SHADE: RGBColor = RGBColor(200, 200, 200);
const TITLE_PX: f64 = 24.0;
const TEXT_PX: f64 = 14.0;
/// Height of a figure's title strip.
const TITLE_H: u32 = 44;

fn e(err: impl std::fmt::Display) -> String {
    err.to_string()
}

/// The axis range of `values`: their full range, or — when a few samples lie far outside the
/// rest — the 0.5 %–99.5 % quantiles, so the rest stay readable.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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

type Root<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A white page of `size` with `title` across its top; returns it and the area below the title.
fn page<'a>(path: &'a Path, size: (u32, u32), title: &str) -> Result<(Root<'a>, Root<'a>), String> {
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
fn axis_names(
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
fn legend_size(root: &Root, entries: &[(Key, String)]) -> (i32, i32) {
    let text_w = entries
        .iter()
        .map(|(_, l)| text_width(root, l, TEXT_PX))
        .fold(0.0, f64::max) as i32;
    (text_w + 44, LEGEND_ROW * entries.len() as i32 + 10)
}

const LEGEND_ROW: i32 = 18;

/// Where in the plotting area `plot` a legend of `size` covers the fewest of `points` (pixels):
/// its upper right corner when several tie, then upper left, lower right, lower left.
fn legend_corner(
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
fn legend(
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
fn legend_at(root: &Root, at: (i32, i32), entries: &[(Key, String)]) -> Result<(), String> {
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
        let (x0, x1) = range(
            panels
                .iter()
                .flat_map(|p| p.lines.iter().flat_map(|l| l.x.iter().copied())),
        );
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

/// The runs of finite points of a line, each a polyline.
fn runs<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = Vec<(f64, f64)>> + 'a {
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

/// Where the points of `lines` fall in pixels of the page (at most about 2000 a line).
fn pixels<'a>(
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

/// The CRC-32 of PNG chunks (ISO 3309).
fn crc32(bytes: impl IntoIterator<Item = u8>) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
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
        out.extend_from_slice(&crc32(data.iter().copied()).to_be_bytes());
    }
    out.extend_from_slice(&png[AFTER_IHDR..]);
    std::fs::write(path, out).map_err(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_is_the_pngs() {
        // The CRC of an IEND chunk's type, as every PNG ends.
        assert_eq!(crc32(*b"IEND"), 0xAE42_6082);
    }

    #[test]
    fn a_nan_breaks_a_line() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::NAN];
        let r: Vec<_> = runs(&x, &y).collect();
        assert_eq!(r, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }
}
