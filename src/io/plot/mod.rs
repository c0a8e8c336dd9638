//! `dronecoil plot RUN_DIR`: figures from a run's outputs, drawn with plotters in the bundled
//! font (no system font library). A figure is a stack of the signal table's panels
//! ([`crate::io::columns`]), read from the CSV through the [`Layout`] its header was written
//! with: a signal added to the table is drawn in its panel's figure. Estimates are drawn under
//! the truth, references dashed over it; where the vehicle is out of ground effect or a rotor's
//! current estimate is saturated (the table's flags), estimates are not drawn and the time is
//! shaded. Each title names the run's folder (and its world, when `metrics.json` records it).
//! Per vehicle, into `OUT/<name>/`:
//!
//! - `states.png` — a bench's height and pitch (paper 000's Fig. 7 layout); a multirotor's
//!   world z, height above the surface, current-based tilt and attitude;
//! - `currents.png` — each rotor's true and measured current, and its ground-effect factor;
//! - `link.png` — with a receiver: coupling k and efficiency η, the link's powers, the power
//!   drawn;
//! - `laps_energy.png`, `laps.png` — with laps: energy drawn and received per lap as grouped
//!   bars (each on its own axis), and the state of charge in % over time.
//!
//! With more than one vehicle, `OUT/fleet_tracks.png` (every vehicle's track seen from above at
//! one scale, a colour each, with the pads when `metrics.json` lists them) and `OUT/fleet.png`
//! (each one's state of charge in % and height over time). `dronecoil sweep --plot` draws a
//! metric per run as bars in its display unit ([`sweep_bars`]).

mod chart;
pub mod sizing;

pub use crate::io::table::Columns;

use crate::error::{Error, Result};
use crate::io::columns::{self, Layout, Table};
use crate::io::metrics::headline;
use crate::io::sweep::SweepRow;
use chart::{Bars, Layer, Line, PALETTE, Panel, Track};
use std::path::{Path, PathBuf};

/// The columns of the signal table's `panel` in a run, each as (label, values × `scale`); a
/// column equal throughout to one before it (a bench's observer when it has none: it then
/// reports the estimate) is left out rather than drawn over it. `only`: just the columns whose
/// label is that word or starts with it (`z` of the position panel: `z`, `z reference`).
fn series(
    c: &Columns,
    layout: &Layout,
    panel: columns::Panel,
    scale: f64,
    only: Option<&str>,
) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for &i in layout.panel(panel) {
        let label = &layout.labels()[i];
        if only.is_some_and(|w| label != w && !label.starts_with(&format!("{w} "))) {
            continue;
        }
        let Some(y) = c.get(&layout.names()[i]) else {
            continue;
        };
        let y: Vec<f64> = y.iter().map(|v| v * scale).collect();
        if !out.iter().any(|s| s.y == y) {
            out.push(Series {
                label: label.clone(),
                y,
            });
        }
    }
    out
}

/// One line's label and values.
struct Series {
    label: String,
    y: Vec<f64>,
}

/// What a line of the table is, from its label: an estimate or observer output, a reference,
/// command, measurement or request (dashed), or the truth.
fn layer(label: &str) -> Layer {
    if ["estimate", "observer"].iter().any(|w| label.contains(w)) {
        Layer::Estimate
    } else if ["reference", "command", "measured", "requested"]
        .iter()
        .any(|w| label.contains(w))
    {
        Layer::Reference
    } else {
        Layer::Truth
    }
}

/// Where a vehicle's current-based estimates mean something, sample by sample: in ground
/// effect (every rotor over a surface below the estimator's ceiling: the table's flag in its
/// modes panel, when the vehicle has one), no rotor's estimate saturated (the rotor flags
/// panel) and no ESC at its current limit (the ESC flags panel: the estimate assumes a rotor at
/// a steady speed, paper 000's eq. 7, and a limited ESC is accelerating it). `None` when the
/// table has none of the flags; with the legend's words for the rest.
fn estimate_valid(c: &Columns, layout: &Layout) -> Option<(Vec<bool>, String)> {
    let flag = |i: usize| c.get(&layout.names()[i]);
    let in_ge = layout
        .panel(columns::MODES)
        .iter()
        .find(|&&i| layout.labels()[i].contains("ground effect"))
        .and_then(|&i| flag(i));
    let saturated: Vec<&[f64]> = layout
        .panel(columns::ROTOR_FLAGS)
        .iter()
        .chain(layout.panel(columns::ESC_FLAGS))
        .filter_map(|&i| flag(i))
        .collect();
    if in_ge.is_none() && saturated.is_empty() {
        return None;
    }
    let n = c.get(time_key()).map_or(0, <[f64]>::len);
    let valid = (0..n)
        .map(|k| {
            in_ge.is_none_or(|g| g.get(k).is_some_and(|v| *v != 0.0))
                && saturated.iter().all(|s| s.get(k).is_none_or(|v| *v == 0.0))
        })
        .collect();
    let words = if in_ge.is_some() {
        "out of ground effect, an estimate saturated or an ESC at its limit: estimates not drawn"
    } else {
        "an estimate saturated or an ESC at its limit: estimates not drawn"
    };
    Some((valid, words.to_string()))
}

/// The spans of `t` where `valid` is false, each from its first sample to the next valid one.
fn invalid_spans(t: &[f64], valid: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for (k, ok) in valid.iter().enumerate().take(t.len()) {
        match (start, ok) {
            (None, false) => start = Some(k),
            (Some(s), true) => {
                out.push((t[s], t[k]));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(last)) = (start, t.last()) {
        out.push((t[s], *last));
    }
    out
}

/// A figure's panel over time from table panels' series: a rotor's lines share its colour,
/// references, commands and measurements are dashed; estimates are drawn only where `valid`
/// (the rest of the time shaded).
fn over_time<'a>(
    t: &'a [f64],
    y_desc: String,
    series: &'a [Series],
    valid: Option<&(Vec<bool>, String)>,
) -> Panel<'a> {
    let mut next = 0;
    let lines = series
        .iter()
        .map(|s| {
            let rotor = s
                .label
                .strip_prefix("rotor ")
                .and_then(|r| r.split(' ').next())
                .and_then(|n| n.parse::<usize>().ok());
            let k = rotor.map_or_else(
                || {
                    next += 1;
                    next - 1
                },
                |n| n.saturating_sub(1),
            );
            Line {
                label: s.label.clone(),
                x: t,
                y: &s.y,
                color: PALETTE[k % PALETTE.len()],
                layer: layer(&s.label),
            }
        })
        .collect::<Vec<_>>();
    let estimates = series.iter().any(|s| s.label.contains("estimate"));
    let (shade, shade_label) = match valid {
        Some((v, words)) if estimates => (invalid_spans(t, v), words.clone()),
        _ => (Vec::new(), String::new()),
    };
    Panel {
        min_span: 0.0,
        y_desc,
        lines,
        shade,
        shade_label,
    }
}

/// A panel of a figure: the table's panel, the scale to the unit given (`""`: the table's),
/// and `only` (see [`series`]).
struct Part {
    panel: columns::Panel,
    scale: f64,
    unit: &'static str,
    only: Option<&'static str>,
}

const fn part(panel: columns::Panel, scale: f64, unit: &'static str) -> Part {
    Part {
        panel,
        scale,
        unit,
        only: None,
    }
}

/// A table panel's title in `unit` (appended when the table's title has none: `state of charge
/// [%]`).
fn unit_title(p: columns::Panel, unit: &str) -> String {
    match p.title.rsplit_once(" [") {
        Some((what, _)) if !unit.is_empty() => format!("{what} [{unit}]"),
        None if !unit.is_empty() => format!("{} [{unit}]", p.title),
        _ => p.title.to_string(),
    }
}

/// The signal table's panels as one figure over time, each scaled to the unit its title gives;
/// estimates masked where they mean nothing.
fn table_figure(
    path: &Path,
    title: &str,
    t: &[f64],
    c: &Columns,
    layout: &Layout,
    parts: &[Part],
) -> Result<()> {
    let valid = estimate_valid(c, layout);
    let series: Vec<(String, Vec<Series>, &Part)> = parts
        .iter()
        .map(|p| {
            let mut title = unit_title(p.panel, p.unit);
            if let Some(w) = p.only {
                // `z, world frame [m]` from `position, world frame [m]`.
                title = match title.split_once(", ") {
                    Some((_, rest)) => format!("{w}, {rest}"),
                    None => format!("{w}: {title}"),
                };
            }
            let mut s = series(c, layout, p.panel, p.scale, p.only);
            if let Some((v, _)) = &valid {
                for line in s.iter_mut().filter(|l| l.label.contains("estimate")) {
                    for (y, ok) in line.y.iter_mut().zip(v) {
                        if !ok {
                            *y = f64::NAN;
                        }
                    }
                }
            }
            (title, s, p)
        })
        .filter(|(_, s, _)| !s.is_empty())
        .collect();
    let limited = esc_free(c, layout);
    let drawn: Vec<Panel> = series
        .iter()
        .map(|(title, s, part)| {
            let mut panel = over_time(t, title.clone(), s, valid.as_ref());
            // The currents' panel shades where an ESC held its limit: the current there is the
            // ESC's, not the speed loop's ask (and may lie beyond the axis).
            if part.panel.key == columns::ROTOR_CURRENT.key
                && let Some(free) = &limited
            {
                let spans = invalid_spans(t, free);
                if !spans.is_empty() {
                    panel.shade = spans;
                    panel.shade_label = "an ESC at its current limit".into();
                }
            }
            panel
        })
        .collect();
    chart::panels(path, title, "t [s]", &drawn).map_err(|e| draw_err(path, e))
}

/// Sample by sample, whether every ESC was clear of its current limit (the table's ESC flags
/// panel); `None` for a CSV without the flags.
fn esc_free(c: &Columns, layout: &Layout) -> Option<Vec<bool>> {
    let flags: Vec<&[f64]> = layout
        .panel(columns::ESC_FLAGS)
        .iter()
        .filter_map(|&i| c.get(&layout.names()[i]))
        .collect();
    let n = flags.first()?.len();
    Some(
        (0..n)
            .map(|k| flags.iter().all(|f| f.get(k).is_none_or(|v| *v == 0.0)))
            .collect(),
    )
}

fn draw_err(path: &Path, e: String) -> Error {
    Error::invalid(path, "figure", e)
}

/// What a figure is of: the run's (or sweep's) folder — `run NAME` — and, when its
/// `metrics.json` (`sweep.json`) records it, the world.
struct Source {
    run: String,
    world: Option<String>,
}

impl Source {
    fn of(run_dir: &Path, world_metrics: &serde_json::Value) -> Self {
        let dir = std::fs::canonicalize(run_dir).unwrap_or_else(|_| run_dir.to_path_buf());
        let name = |p: &Path| {
            p.file_stem()
                .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
        };
        Self {
            run: format!("run {}", name(&dir)),
            world: world_metrics["world"].as_str().map(|w| name(Path::new(w))),
        }
    }

    /// `what — world W, run R`.
    fn title(&self, what: &str) -> String {
        match &self.world {
            Some(w) => format!("{what} — world {w}, {}", self.run),
            None => format!("{what} — {}", self.run),
        }
    }
}

/// Draws every figure of the run in `run_dir` into `out_dir`; returns the files written.
pub fn plot_run(run_dir: &Path, out_dir: &Path) -> Result<Vec<PathBuf>> {
    let world_metrics = crate::io::read_json::<serde_json::Value>(&run_dir.join("metrics.json"))?;
    let names: Vec<String> = world_metrics["vehicles"]
        .as_array()
        .map(|v| {
            v.iter()
                .filter_map(|n| n.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    if names.is_empty() {
        return Err(Error::invalid(
            run_dir.join("metrics.json"),
            "vehicles",
            "the run names no vehicle",
        ));
    }
    let source = Source::of(run_dir, &world_metrics);
    let mut written = Vec::new();
    let mut fleet: Vec<(String, Columns, Layout)> = Vec::new();
    for name in &names {
        let csv = run_dir.join(name).join("timeseries.csv");
        let c = Columns::read(&csv)?;
        if c.get(time_key()).is_none() {
            return Err(Error::invalid(
                csv,
                time_key(),
                "no time column in the header",
            ));
        }
        let metrics =
            crate::io::read_json::<serde_json::Value>(&run_dir.join(name).join("metrics.json"))
                .unwrap_or_default();
        let Some(layout) = Layout::of_header(c.names()) else {
            return Err(Error::invalid(
                csv,
                "timeseries.csv",
                format!(
                    "the columns of `{name}`'s CSV are not those a vehicle of this version writes"
                ),
            ));
        };
        let dir = out_dir.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        written.extend(vehicle_figures(name, &source, &c, &layout, &metrics, &dir)?);
        fleet.push((name.clone(), c, layout));
    }
    if fleet.len() > 1 {
        let p = out_dir.join("fleet.png");
        let pads = pads(&world_metrics);
        fleet_figure(&fleet, &source, &pads, &p).map_err(|e| draw_err(&p, e))?;
        written.push(p.with_file_name("fleet_tracks.png"));
        written.push(p);
    }
    Ok(written)
}

/// The pads a run's `metrics.json` lists (`pads`: each with its `name` and `center_m`), as
/// (name, x, y); none when it lists none.
fn pads(world_metrics: &serde_json::Value) -> Vec<(String, f64, f64)> {
    world_metrics["pads"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| {
                    let c = p["center_m"].as_array()?;
                    Some((
                        p["name"].as_str().unwrap_or("pad").to_string(),
                        c.first()?.as_f64()?,
                        c.get(1)?.as_f64()?,
                    ))
                })
                .collect()
        })
        .unwrap_or_default()
}

fn vehicle_figures(
    name: &str,
    source: &Source,
    c: &Columns,
    layout: &Layout,
    metrics: &serde_json::Value,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let t = c.get(time_key()).unwrap_or(&[]);
    let mut out = Vec::new();
    // Height and attitude in mm and mrad; world z in m.
    let p = dir.join("states.png");
    match layout.table() {
        Table::Bench => table_figure(
            &p,
            &source.title(&format!("{name}: height and pitch (paper 000, Fig. 7)")),
            t,
            c,
            layout,
            &[
                part(columns::HEIGHT, 1e3, "mm"),
                part(columns::PITCH, 1e3, "mrad"),
            ],
        )?,
        Table::Multirotor => table_figure(
            &p,
            &source.title(&format!("{name}: height and attitude")),
            t,
            c,
            layout,
            &[
                Part {
                    only: Some("z"),
                    ..part(columns::POSITION, 1.0, "")
                },
                part(columns::SURFACE, 1e3, "mm"),
                part(columns::ESTIMATED_TILT, 1e3, "mrad"),
                part(columns::ATTITUDE, 1e3, "mrad"),
            ],
        )?,
    }
    out.push(p);
    let p = dir.join("currents.png");
    table_figure(
        &p,
        &source.title(&format!("{name}: rotor currents and ground effect")),
        t,
        c,
        layout,
        &[
            part(columns::ROTOR_CURRENT, 1.0, ""),
            part(columns::GE_FACTOR, 1.0, ""),
        ],
    )?;
    out.push(p);
    if !layout.panel(columns::COUPLING).is_empty() {
        let p = dir.join("link.png");
        table_figure(
            &p,
            &source.title(&format!("{name}: inductive link")),
            t,
            c,
            layout,
            &[
                part(columns::COUPLING, 1.0, ""),
                part(columns::LINK_POWER, 1.0, ""),
                part(columns::POWER, 1.0, ""),
            ],
        )?;
        out.push(p);
    }
    if let Some(laps) = metrics["laps"].as_array().filter(|l| !l.is_empty()) {
        let p = dir.join("laps.png");
        laps_figure(name, source, laps, &p).map_err(|e| draw_err(&p, e))?;
        table_figure(
            &p,
            &source.title(&format!("{name}: state of charge")),
            t,
            c,
            layout,
            &[part(columns::SOC, 100.0, "%")],
        )?;
        out.push(p.with_file_name("laps_energy.png"));
        out.push(p);
    }
    Ok(out)
}

/// The key of the time column (the tables' first).
fn time_key() -> &'static str {
    columns::MULTIROTOR[0].name
}

/// Energy drawn and received per lap, as grouped bars: each quantity on its own axis (the
/// received energy is a few per cent of the drawn), each bar's value written over it.
fn laps_figure(
    name: &str,
    source: &Source,
    laps: &[serde_json::Value],
    path: &Path,
) -> Result<(), String> {
    let field = |l: &serde_json::Value, k: &str| l[k].as_f64().unwrap_or(f64::NAN);
    let kj = |k: &str| -> Vec<f64> { laps.iter().map(|l| field(l, k) / 1e3).collect() };
    let (drawn, received) = (kj("energy_drawn_j"), kj("energy_received_j"));
    let categories: Vec<String> = laps
        .iter()
        .map(|l| {
            let n = l["lap"].as_u64().map_or("?".into(), |n| n.to_string());
            if l["completed"].as_bool() == Some(false) {
                format!("lap {n} (not completed)")
            } else {
                format!("lap {n}")
            }
        })
        .collect();
    let kilojoules = |v: f64| format!("{v:.2} kJ").replace('-', "−");
    chart::bars(
        &path.with_file_name("laps_energy.png"),
        &source.title(&format!("{name}: energy per lap")),
        "",
        &categories,
        &[
            Bars {
                label: "drawn (left axis)".into(),
                values: &drawn,
                color: PALETTE[1],
                y_desc: "energy drawn per lap [kJ]".into(),
                value: Some(&kilojoules),
            },
            Bars {
                label: "received from the pads (right axis)".into(),
                values: &received,
                color: PALETTE[2],
                y_desc: "energy received per lap [kJ]".into(),
                value: Some(&kilojoules),
            },
        ],
    )
}

/// Each vehicle's track from above (the table's position panel: x, y in its order), at one
/// scale with the pads, and its state of charge in % and height over time (the table's
/// state-of-charge panel and the first column of its height panel), a colour per vehicle.
fn fleet_figure(
    fleet: &[(String, Columns, Layout)],
    source: &Source,
    pads: &[(String, f64, f64)],
    path: &Path,
) -> Result<(), String> {
    const SHOWN: usize = 16;
    let empty: &[f64] = &[];
    fn column<'a>(
        c: &'a Columns,
        l: &Layout,
        panel: columns::Panel,
        k: usize,
    ) -> Option<&'a [f64]> {
        let i = *l.panel(panel).get(k)?;
        c.get(&l.names()[i])
    }
    let shown = &fleet[..fleet.len().min(SHOWN)];
    let n = shown.len();
    let more = if fleet.len() > SHOWN {
        format!(" (first {SHOWN} of {})", fleet.len())
    } else {
        String::new()
    };
    let tracks: Vec<Track> = shown
        .iter()
        .enumerate()
        .filter_map(|(k, (name, c, l))| {
            Some(Track {
                label: name.clone(),
                x: column(c, l, columns::POSITION, 0)?,
                y: column(c, l, columns::POSITION, 1)?,
                color: chart::colour(k, n),
            })
        })
        .collect();
    chart::tracks(
        &path.with_file_name("fleet_tracks.png"),
        &source.title(&format!("fleet tracks from above{more}")),
        &tracks,
        pads,
    )?;
    // State of charge in %, for the vehicles whose battery holds one.
    let soc: Vec<Vec<f64>> = shown
        .iter()
        .map(|(_, c, l)| {
            column(c, l, columns::SOC, 0)
                .filter(|s| s.iter().any(|v| *v != 0.0))
                .map_or_else(Vec::new, |s| s.iter().map(|v| v * 100.0).collect())
        })
        .collect();
    // Height: a multirotor's above the surface, a bench's z (its table's first height column),
    // each table's panel its own axis.
    let heights: Vec<(columns::Panel, &[f64])> = shown
        .iter()
        .map(|(_, c, l)| {
            [columns::SURFACE, columns::HEIGHT]
                .into_iter()
                .find_map(|p| Some((p, column(c, l, p, 0)?)))
                .unwrap_or((columns::SURFACE, empty))
        })
        .collect();
    fn line<'a>(
        shown: &'a [(String, Columns, Layout)],
        k: usize,
        y: &'a [f64],
    ) -> Option<Line<'a>> {
        let (name, c, _) = &shown[k];
        (!y.is_empty()).then(|| Line {
            label: name.clone(),
            x: c.get(time_key()).unwrap_or(&[]),
            y,
            color: chart::colour(k, shown.len()),
            layer: Layer::Truth,
        })
    }
    fn panel(y_desc: String, lines: Vec<Line<'_>>) -> Panel<'_> {
        Panel {
            y_desc,
            lines,
            min_span: 0.0,
            shade: Vec::new(),
            shade_label: String::new(),
        }
    }
    let mut panels = vec![panel(
        unit_title(columns::SOC, "%"),
        soc.iter()
            .enumerate()
            .filter_map(|(k, y)| line(shown, k, y))
            .collect(),
    )];
    for p in [columns::SURFACE, columns::HEIGHT] {
        let lines: Vec<Line> = (heights.iter().enumerate())
            .filter(|(_, (q, _))| *q == p)
            .filter_map(|(k, (_, y))| line(shown, k, y))
            .collect();
        panels.push(panel(p.title.to_string(), lines));
    }
    panels.retain(|p| !p.lines.is_empty());
    chart::panels(
        path,
        &source.title(&format!("fleet: state of charge and height{more}")),
        "t [s]",
        &panels,
    )
}

/// How a metric is shown: its words, the factor to its display unit and the unit — a
/// headline's own ([`headline::KINDS`]), else read from its key's SI suffix (m shown in mm and
/// rad in mrad as the headlines are, J in kJ, a state of charge in %).
fn display(key: &str) -> (String, f64, &'static str) {
    let (vehicle, k) = key
        .split_once('.')
        .map_or((None, key), |(v, k)| (Some(v), k));
    let words = |w: &str| match vehicle {
        Some(v) => format!("{v}: {w}"),
        None => w.to_string(),
    };
    if let Some(h) = headline::KINDS
        .iter()
        .flat_map(|kind| kind.metrics)
        .find(|h| h.key == k)
    {
        return (words(h.label), h.scale, h.unit);
    }
    const SUFFIXES: [(&str, f64, &str); 10] = [
        ("_m", 1e3, "mm"),
        ("_rad", 1e3, "mrad"),
        ("_j", 1e-3, "kJ"),
        ("_w", 1.0, "W"),
        ("_a", 1.0, "A"),
        ("_v", 1.0, "V"),
        ("_ah", 1.0, "Ah"),
        ("_s", 1.0, "s"),
        ("_min", 1.0, "min"),
        ("_hz", 1.0, "Hz"),
    ];
    let (stem, scale, unit) = SUFFIXES
        .iter()
        .find_map(|&(sfx, f, u)| k.strip_suffix(sfx).map(|s| (s, f, u)))
        .unwrap_or(if k.contains("soc") {
            (k, 100.0, "%")
        } else {
            (k, 1.0, "")
        });
    (words(&stem.replace('_', " ")), scale, unit)
}

/// The sweep of folder `dir` (its `sweep.json`), with the world it records.
fn sweep_source(dir: &Path) -> Option<Source> {
    let j = crate::io::read_json::<serde_json::Value>(&dir.join("sweep.json")).ok()?;
    let mut s = Source::of(dir, &j);
    s.run = s.run.replacen("run ", "sweep ", 1);
    Some(s)
}

/// Draws the metric `key` of every row of the sweep in folder `sweep_dir` as bars in its
/// display unit, labelled by the row's overrides (by run number when there are many), each
/// bar's value written over it, into `path`; the title names the sweep and its world.
pub fn sweep_bars(rows: &[SweepRow], key: &str, sweep_dir: &Path, path: &Path) -> Result<()> {
    let present = rows.iter().any(|r| r.metrics.contains_key(key));
    if !present {
        let known: Vec<String> = rows
            .first()
            .map(|r| r.metrics.keys().cloned().collect())
            .unwrap_or_default();
        return Err(Error::UnknownName {
            path: path.to_path_buf(),
            kind: "sweep metric",
            name: key.to_string(),
            known,
        });
    }
    let (words, scale, unit) = display(key);
    let values: Vec<f64> = rows
        .iter()
        .map(|r| r.metrics.get(key).copied().unwrap_or(f64::NAN) * scale)
        .collect();
    if values.iter().all(|v| !v.is_finite()) {
        return Err(Error::invalid(
            path,
            key,
            "has no value in any run (outside every steady window?)",
        ));
    }
    // Few bars carry their overrides as labels; many carry their run numbers.
    let wide = rows.len() > 8;
    let categories: Vec<String> = rows
        .iter()
        .map(|r| {
            if wide {
                return r.run.to_string();
            }
            r.overrides
                .iter()
                .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    let y_desc = if unit.is_empty() {
        words.clone()
    } else {
        format!("{words} [{unit}]")
    };
    let written = |v: f64| format!("{v:.3} {unit}").replace('-', "−");
    let source = sweep_source(sweep_dir);
    let what = format!("{words} per run ({key})");
    let title = source.map_or(what.clone(), |s| s.title(&what));
    chart::bars(
        path,
        &title,
        if wide { "run" } else { "" },
        &categories,
        &[Bars {
            label: words.clone(),
            values: &values,
            color: PALETTE[0],
            y_desc,
            value: (rows.len() <= 12).then_some(&written as &dyn Fn(f64) -> String),
        }],
    )
    .map_err(|e| draw_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_in_ground_effect_flag_is_the_modes_panels_ground_effect_column() {
        let names: Vec<String> = columns::MULTIROTOR.iter().map(|c| c.name.into()).collect();
        let l = Layout::of_header(&names).expect("a multirotor's header");
        let hits: Vec<&str> = l
            .panel(columns::MODES)
            .iter()
            .filter(|&&i| l.labels()[i].contains("ground effect"))
            .map(|&i| l.names()[i].as_str())
            .collect();
        assert_eq!(hits, ["in_ge"]);
    }

    #[test]
    fn spans_run_from_the_first_invalid_sample_to_the_next_valid_one() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let v = [false, true, true, false, false, true];
        assert_eq!(invalid_spans(&t, &v), [(0.0, 1.0), (3.0, 5.0)]);
        assert_eq!(invalid_spans(&t[..5], &v[..5]), [(0.0, 1.0), (3.0, 4.0)]);
    }

    #[test]
    fn a_metric_is_shown_in_its_display_unit() {
        assert_eq!(
            display("bench.z_est_mean_err_m"),
            ("bench: z est mean err".into(), 1e3, "mm")
        );
        assert_eq!(
            display("quad.energy_drawn_j"),
            ("quad: energy drawn".into(), 1e-3, "kJ")
        );
        assert_eq!(
            display("quad.soc_final"),
            ("quad: soc final".into(), 100.0, "%")
        );
    }
}
