//! `dronecoil plot RUN_DIR`: figures from a run's outputs, drawn with plotters in the bundled
//! font (no system font library). A figure is a stack of the signal table's panels
//! ([`crate::io::columns`]), read from the CSV through the [`Layout`] its header was written
//! with: a signal added to the table is drawn in its panel's figure. Per vehicle, into
//! `OUT/<name>/`:
//!
//! - `states.png` — a bench's height and pitch (paper 000's Fig. 7 layout); a multirotor's
//!   height above the surface, current-based tilt and attitude;
//! - `currents.png` — each rotor's true and measured current, and its ground-effect factor;
//! - `link.png` — with a receiver: coupling k and efficiency η, the link's powers, the power
//!   drawn;
//! - `laps_energy.png`, `laps.png` — with laps: energy drawn and received per lap, and the
//!   state of charge over time.
//!
//! With more than one vehicle, `OUT/fleet_tracks.png` (every vehicle's track seen from above)
//! and `OUT/fleet.png` (each one's state of charge, or height, over time). `dronecoil sweep
//! --plot` draws a metric per run as bars ([`sweep_bars`]).

mod chart;
pub mod sizing;

pub use crate::io::table::Columns;

use crate::error::{Error, Result};
use crate::io::columns::{self, Layout, Table};
use crate::io::sweep::SweepRow;
use chart::{Line, PALETTE, Panel};
use std::path::{Path, PathBuf};

/// The columns of the signal table's `panel` in a run, each as (label, values × `scale`); a
/// column equal throughout to one before it (a bench's observer when it has none: it then
/// reports the estimate) is left out rather than drawn over it.
fn series(c: &Columns, layout: &Layout, panel: columns::Panel, scale: f64) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for &i in layout.panel(panel) {
        let Some(y) = c.get(&layout.names()[i]) else {
            continue;
        };
        let y: Vec<f64> = y.iter().map(|v| v * scale).collect();
        if !out.iter().any(|s| s.y == y) {
            out.push(Series {
                label: layout.labels()[i].clone(),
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

/// A figure's panel over time from table panels' series: a rotor's lines share its colour,
/// references, commands and measurements are dashed.
fn over_time<'a>(t: &'a [f64], y_desc: String, series: &'a [Series]) -> Panel<'a> {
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
            let dashed = ["reference", "command", "measured", "requested"]
                .iter()
                .any(|w| s.label.contains(w));
            Line {
                label: s.label.clone(),
                x: t,
                y: &s.y,
                color: PALETTE[k % PALETTE.len()],
                dashed,
            }
        })
        .collect();
    Panel {
        min_span: 0.0,
        y_desc,
        lines,
    }
}

/// The signal table's panels as one figure over time, each scaled to the unit its title gives.
fn table_figure(
    path: &Path,
    title: &str,
    t: &[f64],
    c: &Columns,
    layout: &Layout,
    panels: &[(columns::Panel, f64, &str)],
) -> Result<()> {
    let series: Vec<(String, Vec<Series>)> = panels
        .iter()
        .map(|(p, scale, unit)| {
            let title = match p.title.rsplit_once(" [") {
                Some((what, _)) if !unit.is_empty() => format!("{what} [{unit}]"),
                _ => p.title.to_string(),
            };
            (title, series(c, layout, *p, *scale))
        })
        .filter(|(_, s)| !s.is_empty())
        .collect();
    let drawn: Vec<Panel> = series
        .iter()
        .map(|(title, s)| over_time(t, title.clone(), s))
        .collect();
    chart::panels(path, title, "t [s]", &drawn).map_err(|e| draw_err(path, e))
}

fn draw_err(path: &Path, e: String) -> Error {
    Error::invalid(path, "figure", e)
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
        written.extend(vehicle_figures(name, &c, &layout, &metrics, &dir)?);
        fleet.push((name.clone(), c, layout));
    }
    if fleet.len() > 1 {
        let p = out_dir.join("fleet.png");
        fleet_figure(&fleet, &p).map_err(|e| draw_err(&p, e))?;
        written.push(p.with_file_name("fleet_tracks.png"));
        written.push(p);
    }
    Ok(written)
}

fn vehicle_figures(
    name: &str,
    c: &Columns,
    layout: &Layout,
    metrics: &serde_json::Value,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let t = c.get(time_key()).unwrap_or(&[]);
    let mut out = Vec::new();
    // Height and attitude in mm and mrad.
    let p = dir.join("states.png");
    match layout.table() {
        Table::Bench => table_figure(
            &p,
            &format!("{name}: height and pitch (paper 000, Fig. 7)"),
            t,
            c,
            layout,
            &[(columns::HEIGHT, 1e3, "mm"), (columns::PITCH, 1e3, "mrad")],
        )?,
        Table::Multirotor => table_figure(
            &p,
            &format!("{name}: height and attitude"),
            t,
            c,
            layout,
            &[
                (columns::SURFACE, 1e3, "mm"),
                (columns::ESTIMATED_TILT, 1e3, "mrad"),
                (columns::ATTITUDE, 1e3, "mrad"),
            ],
        )?,
    }
    out.push(p);
    let p = dir.join("currents.png");
    table_figure(
        &p,
        &format!("{name}: rotor currents and ground effect"),
        t,
        c,
        layout,
        &[
            (columns::ROTOR_CURRENT, 1.0, ""),
            (columns::GE_FACTOR, 1.0, ""),
        ],
    )?;
    out.push(p);
    if !layout.panel(columns::COUPLING).is_empty() {
        let p = dir.join("link.png");
        table_figure(
            &p,
            &format!("{name}: inductive link"),
            t,
            c,
            layout,
            &[
                (columns::COUPLING, 1.0, ""),
                (columns::LINK_POWER, 1.0, ""),
                (columns::POWER, 1.0, ""),
            ],
        )?;
        out.push(p);
    }
    if let Some(laps) = metrics["laps"].as_array().filter(|l| !l.is_empty()) {
        let p = dir.join("laps.png");
        laps_figure(name, laps, t, &series(c, layout, columns::SOC, 100.0), &p)
            .map_err(|e| draw_err(&p, e))?;
        out.push(p.with_file_name("laps_energy.png"));
        out.push(p);
    }
    Ok(out)
}

/// The key of the time column (the tables' first).
fn time_key() -> &'static str {
    columns::MULTIROTOR[0].name
}

fn laps_figure(
    name: &str,
    laps: &[serde_json::Value],
    t: &[f64],
    soc: &[Series],
    path: &Path,
) -> Result<(), String> {
    let field = |l: &serde_json::Value, k: &str| l[k].as_f64().unwrap_or(f64::NAN);
    let x: Vec<f64> = laps.iter().map(|l| field(l, "lap")).collect();
    let drawn: Vec<f64> = laps
        .iter()
        .map(|l| field(l, "energy_drawn_j") / 1e3)
        .collect();
    let received: Vec<f64> = laps
        .iter()
        .map(|l| field(l, "energy_received_j") / 1e3)
        .collect();
    let panels = [Panel {
        min_span: 0.0,
        y_desc: "energy per lap [kJ]".into(),
        lines: vec![
            Line {
                label: "drawn".into(),
                x: &x,
                y: &drawn,
                color: PALETTE[1],
                dashed: false,
            },
            Line {
                label: "received from the pads".into(),
                x: &x,
                y: &received,
                color: PALETTE[2],
                dashed: false,
            },
        ],
    }];
    // Laps on their own axis, the state of charge over time beside them.
    let lap_path = path.with_file_name("laps_energy.png");
    chart::panels(
        &lap_path,
        &format!("{name}: energy per lap"),
        "lap",
        &panels,
    )?;
    chart::panels(
        path,
        &format!("{name}: state of charge"),
        "t [s]",
        &[over_time(t, "state of charge [%]".into(), soc)],
    )
}

/// Each vehicle's track from above and its state of charge (or, without a battery that moves,
/// its height) over time: the table's position panel (x, y, z in its order) and its
/// state-of-charge panel.
fn fleet_figure(fleet: &[(String, Columns, Layout)], path: &Path) -> Result<(), String> {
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
    let mut track = Panel {
        min_span: 2.0,
        y_desc: "y [m]".into(),
        lines: Vec::new(),
    };
    let mut over = Panel {
        min_span: 0.0,
        y_desc: "state of charge (or height z [m])".into(),
        lines: Vec::new(),
    };
    for (k, (n, c, l)) in fleet.iter().take(16).enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        if let (Some(x), Some(y)) = (
            column(c, l, columns::POSITION, 0),
            column(c, l, columns::POSITION, 1),
        ) {
            track.lines.push(Line {
                label: n.to_string(),
                x,
                y,
                color,
                dashed: false,
            });
        }
        let y = column(c, l, columns::SOC, 0)
            .filter(|s| s.iter().any(|v| *v != 0.0))
            .or_else(|| column(c, l, columns::POSITION, 2))
            .unwrap_or(empty);
        over.lines.push(Line {
            label: n.to_string(),
            x: c.get(time_key()).unwrap_or(empty),
            y,
            color,
            dashed: false,
        });
    }
    let more = if fleet.len() > 16 {
        format!(" (first 16 of {})", fleet.len())
    } else {
        String::new()
    };
    chart::panels(
        path.with_file_name("fleet_tracks.png").as_path(),
        &format!("fleet tracks from above{more}"),
        "x [m]",
        &[track],
    )?;
    chart::panels(path, &format!("fleet over time{more}"), "t [s]", &[over])
}

/// Draws the metric `key` of every row of a sweep as bars labelled by the row's overrides.
pub fn sweep_bars(rows: &[SweepRow], key: &str, path: &Path) -> Result<()> {
    let bars: Vec<(String, f64)> = rows
        .iter()
        .map(|r| {
            let label = r
                .overrides
                .iter()
                .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
                .collect::<Vec<_>>()
                .join(" ");
            (label, r.metrics.get(key).copied().unwrap_or(f64::NAN))
        })
        .collect();
    let present = rows.iter().any(|r| r.metrics.contains_key(key));
    if present && bars.iter().all(|b| !b.1.is_finite()) {
        return Err(Error::invalid(
            path,
            key,
            "has no value in any run (outside every steady window?)",
        ));
    }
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
    chart::bars(path, &format!("{key} per run"), key, &bars).map_err(|e| draw_err(path, e))
}
