//! Stacked time-series panels and bar charts drawn with plotters in the bundled font.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One line of a panel.
pub(crate) struct Line<'a> {
    pub(crate) label: String,
    pub(crate) x: &'a [f64],
    pub(crate) y: &'a [f64],
    pub(crate) color: RGBColor,
    /// Dashed (references).
    pub(crate) dashed: bool,
}

/// One panel: its y axis and its lines.
pub(crate) struct Panel<'a> {
    pub(crate) y_desc: String,
    pub(crate) lines: Vec<Line<'a>>,
    /// Smallest span of the y axis (a track seen from above keeps metres readable).
    pub(crate) min_span: f64,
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

fn e(err: impl std::fmt::Display) -> String {
    err.to_string()
}

/// The axis range of `values`: their full range, or — when a few samples (a take-off's
/// saturated estimate) lie far outside the rest — the 0.5 %–99.5 % quantiles, so the rest stay
/// readable.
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

/// Draws `panels` stacked over a shared time axis into `path` (PNG).
pub(crate) fn panels(
    path: &Path,
    title: &str,
    x_desc: &str,
    panels: &[Panel],
) -> Result<(), String> {
    super::super::fonts::register()?;
    let height = 60 + 300 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1200, height)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 24)).map_err(e)?;
    let areas = root.split_evenly((panels.len(), 1));
    let (x0, x1) = range(
        panels
            .iter()
            .flat_map(|p| p.lines.iter().flat_map(|l| l.x.iter().copied())),
    );
    for (area, p) in areas.iter().zip(panels) {
        draw_panel(area, p, (x0, x1), x_desc)?;
    }
    root.present().map_err(e)
}

fn draw_panel(
    area: &DrawingArea<BitMapBackend, Shift>,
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
        .x_desc(x_desc)
        .y_desc(p.y_desc.as_str())
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for l in &p.lines {
        let pts =
            l.x.iter()
                .zip(l.y)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| (*a, *b));
        let style = l.color.stroke_width(1);
        let color = l.color;
        if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                .map_err(e)?
                .label(l.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
                });
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(e)?
                .label(l.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(e)
}

/// One bar per label with its value (NaN: no bar), into `path`.
pub(crate) fn bars(
    path: &Path,
    title: &str,
    y_desc: &str,
    bars: &[(String, f64)],
) -> Result<(), String> {
    super::super::fonts::register()?;
    let root = BitMapBackend::new(path, (1200, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (mut y0, mut y1) = range(bars.iter().map(|b| b.1).chain([0.0]));
    if y0 > 0.0 {
        y0 = 0.0;
    }
    if y1 < 0.0 {
        y1 = 0.0;
    }
    let n = bars.len().max(1);
    // Few bars carry their overrides as labels; many carry their run numbers.
    let wide = n > 8;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d((0..n - 1).into_segmented(), y0..y1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc(y_desc)
        .x_labels(n)
        .x_label_style(("sans-serif", 13))
        .x_desc(if wide { "run" } else { "" })
        .x_label_formatter(&|s| match s {
            SegmentValue::CenterOf(i) if wide => i.to_string(),
            SegmentValue::CenterOf(i) => bars.get(*i).map_or(String::new(), |b| b.0.clone()),
            _ => String::new(),
        })
        .draw()
        .map_err(e)?;
    chart
        .draw_series(
            bars.iter()
                .enumerate()
                .filter(|(_, b)| b.1.is_finite())
                .map(|(i, b)| {
                    let mut r = Rectangle::new(
                        [
                            (SegmentValue::Exact(i), 0.0),
                            (SegmentValue::Exact(i + 1), b.1),
                        ],
                        PALETTE[0].filled(),
                    );
                    r.set_margin(0, 0, 6, 6);
                    r
                }),
        )
        .map_err(e)?;
    root.present().map_err(e)
}
