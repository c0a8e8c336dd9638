//! `dronecoil plot RUN_DIR`: figures from a run's outputs, drawn with plotters in the bundled
//! font (no system font library). Per vehicle, into `OUT/<name>/`:
//!
//! - `states.png` — paper 000's Fig. 7 layout: height (true, reference, current-based estimate)
//!   and attitude (a bench's pitch; a multirotor's roll and pitch) with references and estimates;
//! - `currents.png` — each rotor's true and measured current, and its ground-effect factor;
//! - `link.png` — with a receiver: coupling k, efficiency η and the power received;
//! - `laps_energy.png`, `laps.png` — with laps: energy drawn and received per lap, and the
//!   state of charge over time.
//!
//! With more than one vehicle, `OUT/fleet_tracks.png` (every vehicle's track seen from above)
//! and `OUT/fleet.png` (each one's state of charge, or height, over time). `dronecoil sweep --plot` draws a metric per run as
//! bars ([`sweep_bars`]).

mod chart;
pub mod sizing;

pub use crate::io::table::Columns;

use crate::error::{Error, Result};
use crate::io::columns::Table;
use crate::io::sweep::SweepRow;
use chart::{Line, PALETTE, Panel};
use std::path::{Path, PathBuf};

fn line<'a>(
    t: &'a [f64],
    c: &'a Columns,
    name: &str,
    label: &str,
    k: usize,
    dashed: bool,
) -> Option<Line<'a>> {
    c.get(name).map(|y| Line {
        label: label.to_string(),
        x: t,
        y,
        color: PALETTE[k % PALETTE.len()],
        dashed,
    })
}

fn scaled(c: &Columns, name: &str, k: f64) -> Option<Vec<f64>> {
    c.get(name).map(|v| v.iter().map(|x| x * k).collect())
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
    let mut fleet: Vec<(String, Columns)> = Vec::new();
    for name in &names {
        let csv = run_dir.join(name).join("timeseries.csv");
        let c = Columns::read(&csv)?;
        if c.get("t_s").is_none() {
            return Err(Error::invalid(csv, "t_s", "no time column in the header"));
        }
        let metrics =
            crate::io::read_json::<serde_json::Value>(&run_dir.join(name).join("metrics.json"))
                .unwrap_or_default();
        let dir = out_dir.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        written.extend(vehicle_figures(name, &c, &metrics, &dir)?);
        fleet.push((name.clone(), c));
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
    metrics: &serde_json::Value,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let Some(t) = c.get("t_s") else {
        return Err(Error::invalid(
            dir,
            "t_s",
            format!("the CSV of `{name}` has no time column"),
        ));
    };
    let mut out = Vec::new();
    let bench = match Table::of_header(c.names()) {
        Some(Table::Bench) => true,
        Some(Table::Multirotor) => false,
        None => {
            return Err(Error::invalid(
                dir,
                "timeseries.csv",
                format!("the CSV of `{name}` holds neither a bench's nor a multirotor's columns"),
            ));
        }
    };
    // Height and attitude, in mm and mrad.
    let z: Vec<Option<Vec<f64>>> = ["z_m", "z_ref_m", "z_est_m"]
        .iter()
        .map(|k| scaled(c, k, 1e3))
        .collect();
    let height = Panel {
        min_span: 0.0,
        y_desc: "height z [mm]".into(),
        lines: [
            ("true", false),
            ("reference", true),
            ("estimate (currents)", false),
        ]
        .iter()
        .zip(&z)
        .enumerate()
        .filter_map(|(k, ((label, dashed), v))| {
            v.as_ref().map(|y| Line {
                label: label.to_string(),
                x: t,
                y,
                color: PALETTE[k],
                dashed: *dashed,
            })
        })
        .collect(),
    };
    let angles: &[(&str, &str, bool)] = if bench {
        &[
            ("pitch_rad", "pitch", false),
            ("pitch_ref_rad", "pitch reference", true),
            ("pitch_est_rad", "pitch estimate", false),
        ]
    } else {
        &[
            ("roll_rad", "roll", false),
            ("roll_est_rad", "roll estimate", false),
            ("pitch_rad", "pitch", false),
            ("pitch_est_rad", "pitch estimate", false),
        ]
    };
    let a: Vec<(String, bool, Vec<f64>)> = angles
        .iter()
        .filter_map(|(k, label, dashed)| scaled(c, k, 1e3).map(|v| (label.to_string(), *dashed, v)))
        .collect();
    let attitude = Panel {
        min_span: 0.0,
        y_desc: "attitude [mrad]".into(),
        lines: a
            .iter()
            .enumerate()
            .map(|(k, (label, dashed, y))| Line {
                label: label.clone(),
                x: t,
                y,
                color: PALETTE[k],
                dashed: *dashed,
            })
            .collect(),
    };
    let p = dir.join("states.png");
    let what = if bench {
        "height and pitch (paper 000, Fig. 7)"
    } else {
        "height and attitude"
    };
    chart::panels(&p, &format!("{name}: {what}"), "t [s]", &[height, attitude])
        .map_err(|e| draw_err(&p, e))?;
    out.push(p);

    let n = c.rotors();
    let names: Vec<[String; 3]> = (1..=n)
        .map(|i| {
            [
                format!("rotor{i}_current_a"),
                format!("rotor{i}_current_meas_a"),
                format!("rotor{i}_ge_factor"),
            ]
        })
        .collect();
    let mut current = Panel {
        min_span: 0.0,
        y_desc: "current [A]".into(),
        lines: Vec::new(),
    };
    let mut ge = Panel {
        min_span: 0.0,
        y_desc: "ground-effect factor".into(),
        lines: Vec::new(),
    };
    for (i, [ci, cm, g]) in names.iter().enumerate() {
        current.lines.extend(line(
            t,
            c,
            cm,
            &format!("rotor {} measured", i + 1),
            i,
            true,
        ));
        current
            .lines
            .extend(line(t, c, ci, &format!("rotor {}", i + 1), i, false));
        ge.lines
            .extend(line(t, c, g, &format!("rotor {}", i + 1), i, false));
    }
    let p = dir.join("currents.png");
    chart::panels(
        &p,
        &format!("{name}: rotor currents and ground effect"),
        "t [s]",
        &[current, ge],
    )
    .map_err(|e| draw_err(&p, e))?;
    out.push(p);

    if c.get("k").is_some() {
        let eta = scaled(c, "eta", 100.0);
        let panels = [
            Panel {
                min_span: 0.0,
                y_desc: "coupling k".into(),
                lines: line(t, c, "k", "k", 0, false).into_iter().collect(),
            },
            Panel {
                min_span: 0.0,
                y_desc: "efficiency η [%]".into(),
                lines: eta
                    .iter()
                    .map(|y| Line {
                        label: "η".into(),
                        x: t,
                        y,
                        color: PALETTE[1],
                        dashed: false,
                    })
                    .collect(),
            },
            Panel {
                min_span: 0.0,
                y_desc: "power [W]".into(),
                lines: line(t, c, "p_received_w", "received", 2, false)
                    .into_iter()
                    .chain(line(t, c, "p_input_w", "transmitter input", 3, true))
                    .chain(line(t, c, "p_draw_w", "drawn by the vehicle", 0, false))
                    .collect(),
            },
        ];
        let p = dir.join("link.png");
        chart::panels(&p, &format!("{name}: inductive link"), "t [s]", &panels)
            .map_err(|e| draw_err(&p, e))?;
        out.push(p);
    }
    if let Some(laps) = metrics["laps"].as_array().filter(|l| !l.is_empty()) {
        let p = dir.join("laps.png");
        laps_figure(name, laps, c, &p).map_err(|e| draw_err(&p, e))?;
        out.push(p.with_file_name("laps_energy.png"));
        out.push(p);
    }
    Ok(out)
}

fn laps_figure(
    name: &str,
    laps: &[serde_json::Value],
    c: &Columns,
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
    let t = c.get("t_s").unwrap_or(&[]);
    let soc = scaled(c, "soc", 100.0);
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
    let soc_panel = Panel {
        min_span: 0.0,
        y_desc: "state of charge [%]".into(),
        lines: soc
            .iter()
            .map(|y| Line {
                label: "state of charge".into(),
                x: t,
                y,
                color: PALETTE[0],
                dashed: false,
            })
            .collect(),
    };
    chart::panels(
        path,
        &format!("{name}: state of charge"),
        "t [s]",
        &[soc_panel],
    )
}

fn fleet_figure(fleet: &[(String, Columns)], path: &Path) -> Result<(), String> {
    let empty: &[f64] = &[];
    let track = Panel {
        min_span: 2.0,
        y_desc: "y [m]".into(),
        lines: fleet
            .iter()
            .enumerate()
            .take(16)
            .filter_map(|(k, (n, c))| {
                Some(Line {
                    label: n.clone(),
                    x: c.get("x_m")?,
                    y: c.get("y_m")?,
                    color: PALETTE[k % PALETTE.len()],
                    dashed: false,
                })
            })
            .collect(),
    };
    let over_time = Panel {
        min_span: 0.0,
        y_desc: "state of charge (or height z [m])".into(),
        lines: fleet
            .iter()
            .enumerate()
            .take(16)
            .map(|(k, (n, c))| Line {
                label: n.clone(),
                x: c.get("t_s").unwrap_or(empty),
                y: c.get("soc")
                    .filter(|s| s.iter().any(|v| *v != 0.0))
                    .or(c.get("z_m"))
                    .unwrap_or(empty),
                color: PALETTE[k % PALETTE.len()],
                dashed: false,
            })
            .collect(),
    };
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
    chart::panels(
        path,
        &format!("fleet over time{more}"),
        "t [s]",
        &[over_time],
    )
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
