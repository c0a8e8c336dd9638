//! `dronecoil plot` and `sweep --plot` draw PNGs from a run's outputs with the bundled font (no
//! system font library), one set per vehicle and a fleet overview; a folder that is not a run
//! is an error naming the file.

#[path = "../../tests/common.rs"]
mod common;

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dronecoil"));
    c.current_dir(common::root());
    c
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// The variance of a figure's grey levels (0–255): a blank or single-colour image has none; a
/// white figure with axes, text and lines has hundreds.
fn pixel_variance(path: &Path) -> f64 {
    let img = image::open(path).unwrap().to_luma8();
    let n = img.pixels().len() as f64;
    let mean = img.pixels().map(|p| f64::from(p.0[0])).sum::<f64>() / n;
    img.pixels()
        .map(|p| (f64::from(p.0[0]) - mean).powi(2))
        .sum::<f64>()
        / n
}

/// The text chunks (`iTXt`) of a PNG by keyword: a figure's `Title` and `Description` (a line
/// per panel: its axes and its lines).
fn png_text(path: &Path) -> std::collections::BTreeMap<String, String> {
    let b = std::fs::read(path).unwrap();
    let mut out = std::collections::BTreeMap::new();
    let mut i = 8;
    while i + 8 <= b.len() {
        let n = u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]) as usize;
        let (kind, data) = (&b[i + 4..i + 8], &b[i + 8..i + 8 + n]);
        if kind == b"iTXt" {
            let key_end = data.iter().position(|c| *c == 0).unwrap();
            let key = String::from_utf8(data[..key_end].to_vec()).unwrap();
            // Keyword, NUL, compression flag and method, language and translated keyword (NUL
            // each), then the text.
            let mut rest = &data[key_end + 3..];
            for _ in 0..2 {
                let z = rest.iter().position(|c| *c == 0).unwrap();
                rest = &rest[z + 1..];
            }
            out.insert(key, String::from_utf8(rest.to_vec()).unwrap());
        }
        i += 12 + n;
    }
    out
}

/// The `Description` line of a figure's panel whose y axis is `y_desc`.
fn panel_line(path: &Path, y_desc: &str) -> Option<String> {
    png_text(path)["Description"]
        .lines()
        .find(|l| l.starts_with(&format!("panel: {y_desc} |")))
        .map(str::to_string)
}

/// A drawn figure: well above the variance of a blank page, and of a page with only a frame.
fn drawn(path: &Path) -> bool {
    pixel_variance(path) > 100.0
}

#[test]
fn a_run_and_a_fleet_are_drawn_per_vehicle_with_an_overview() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("fleet");
    let ok = bin()
        .args([
            "run",
            "worlds/fleet_patrol.toml",
            "--duration",
            "3",
            "--out",
        ])
        .arg(&run)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let out = bin().arg("plot").arg(&run).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let figs = run.join("figures");
    // quad6 starts its patrol at 70 s (the fleet's stagger): no lap yet, so no lap figures.
    for (v, laps) in [("quad1", true), ("quad6", false)] {
        let mut want = vec!["states.png", "currents.png", "link.png"];
        if laps {
            want.extend(["laps.png", "laps_energy.png"]);
        } else {
            assert!(!figs.join(v).join("laps.png").exists());
        }
        for f in want {
            let p = figs.join(v).join(f);
            assert!(p.exists(), "{}", p.display());
            assert_eq!(png_size(&p).0, 1200);
            assert!(drawn(&p), "{} has content", p.display());
        }
    }
    let states = figs.join("quad1/states.png");
    // A multirotor's states: world z, then the table's height-above-the-surface, current-based
    // tilt and attitude panels, each on its own axis.
    assert_eq!(png_size(&states), (1200, 1260), "four panels");
    assert!(panel_line(&states, "z, world frame [m]").is_some());
    assert!(panel_line(&states, "height above the surface [mm]").is_some());
    assert!(drawn(&figs.join("fleet.png")) && drawn(&figs.join("fleet_tracks.png")));
    // Every title names the world and the run (its folder).
    for f in [
        "quad1/states.png",
        "quad1/laps_energy.png",
        "fleet.png",
        "fleet_tracks.png",
    ] {
        let title = &png_text(&figs.join(f))["Title"];
        assert!(
            title.ends_with("— world fleet_patrol, run fleet"),
            "{f}: {title}"
        );
    }
    // quad1 starts parked 1.5 m up, out of ground effect (its CSV's flag says so): its
    // estimates are shaded out there, in the panels that hold them and only those.
    let table = std::fs::read_to_string(run.join("quad1/timeseries.csv")).unwrap();
    let mut rows = table.lines();
    let ge = rows
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "in_ge")
        .unwrap();
    assert!(rows.any(|r| r.split(',').nth(ge) == Some("0")));
    let surface = panel_line(&states, "height above the surface [mm]").unwrap();
    assert!(
        surface.contains("| shaded: out of ground effect"),
        "{surface}"
    );
    let world_z = panel_line(&states, "z, world frame [m]").unwrap();
    assert!(!world_z.contains("shaded"), "{world_z}");
    // The fleet's state of charge in %, its heights on their own axis, a line per vehicle.
    let fleet = figs.join("fleet.png");
    let soc = panel_line(&fleet, "state of charge [%]").expect("a state-of-charge panel in %");
    assert!(
        soc.contains("quad1; quad2; quad3; quad4; quad5; quad6"),
        "{soc}"
    );
    assert!(panel_line(&fleet, "height above the surface [m]").is_some());
    assert!(!png_text(&fleet)["Description"].contains("(or height"));
    // The tracks: all six, x and y at one scale.
    let tracks = png_text(&figs.join("fleet_tracks.png"))["Description"].clone();
    assert!(
        tracks.contains("px/m across and up") && tracks.contains("quad6"),
        "{tracks}"
    );
    // The world's five pads (worlds/fleet_patrol.toml: every 1.2 m along y = 0), where its
    // file puts them.
    assert!(
        tracks.contains(
            "pads: pad1 (-2.4, 0); pad2 (-1.2, 0); pad3 (0, 0); pad4 (1.2, 0); pad5 (2.4, 0)"
        ),
        "{tracks}"
    );
    // Energy per lap: grouped bars, drawn and received each on its own axis, in kJ, the values
    // those of quad1's metrics.json.
    let laps = png_text(&figs.join("quad1/laps_energy.png"))["Description"].clone();
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("quad1/metrics.json")).unwrap()).unwrap();
    let drawn_kj = m["laps"][0]["energy_drawn_j"].as_f64().unwrap() / 1e3;
    let (d, r) = laps.split_once('\n').expect("two sets of bars");
    assert!(
        d.contains("y: energy drawn per lap [kJ]") && d.contains("categories: lap 1"),
        "{d}"
    );
    assert!(r.contains("y: energy received per lap [kJ]"), "{r}");
    let first: f64 = d
        .split("values: ")
        .nth(1)
        .unwrap()
        .split(';')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (first - drawn_kj).abs() < 1e-9,
        "{first} kJ against {drawn_kj} kJ"
    );

    // A blank page is not taken for a figure.
    let blank = tmp.path().join("blank.png");
    image::GrayImage::from_pixel(1200, 660, image::Luma([255]))
        .save(&blank)
        .unwrap();
    assert!(!drawn(&blank));

    // A run cut short (its CSV only a header) or truncated mid-row: the file and line named.
    let csv = run.join("quad1/timeseries.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap().to_string();
    for (broken, line) in [
        (format!("{header}\n"), 2),
        (
            text[..text.len() / 2].to_string(),
            text[..text.len() / 2].lines().count(),
        ),
    ] {
        std::fs::write(&csv, &broken).unwrap();
        let bad = bin().arg("plot").arg(&run).output().unwrap();
        assert!(!bad.status.success());
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(
            err.contains(&format!("timeseries.csv:{line}")) && !err.contains("panicked"),
            "line {line}: {err}"
        );
    }

    // Not a run: the missing file is named.
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let bad = bin().arg("plot").arg(&empty).output().unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("metrics.json") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn a_sweep_draws_its_metric_per_run_as_bars() {
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("table2.png");
    let out = bin()
        .args(["sweep", "worlds/bench_table2.toml"])
        .args(["--set", "vehicle.bench.estimator.ca_scale:vehicle.bench.estimator.cb_scale=1:1,1.05:1.05,0.95:0.95"])
        .arg("--out")
        .arg(tmp.path().join("sweep"))
        .arg("--plot")
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("bench.z_est_mean_err_m"));
    assert_eq!(png_size(&png), (1200, 700));
    assert!(drawn(&png));
    // `plot` on the sweep's folder draws the same metric's bars from its sweep.csv.
    let plotted = bin()
        .arg("plot")
        .arg(tmp.path().join("sweep"))
        .output()
        .unwrap();
    assert!(
        plotted.status.success(),
        "{}",
        String::from_utf8_lossy(&plotted.stderr)
    );
    let again = tmp.path().join("sweep/figures/sweep.png");
    assert_eq!(png_size(&again), (1200, 700));
    assert!(drawn(&again));
    // The bars in the metric's display unit (mm), under its label; the title names the world
    // (sweep.json's) and the sweep.
    let text = png_text(&again);
    assert!(
        text["Title"].ends_with("— world bench_table2, sweep sweep"),
        "{}",
        text["Title"]
    );
    let d = &text["Description"];
    assert!(d.contains("| y: bench: z est mean err [mm] |"), "{d}");
    let table = std::fs::read_to_string(tmp.path().join("sweep/sweep.csv")).unwrap();
    let mut rows = table.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "bench.z_est_mean_err_m")
        .unwrap();
    let metres: f64 = rows
        .next()
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap();
    let mm: f64 = d
        .split("values: ")
        .nth(1)
        .unwrap()
        .split(';')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (mm - 1e3 * metres).abs() < 1e-9,
        "{mm} mm against {metres} m"
    );
    assert!(String::from_utf8_lossy(&plotted.stdout).contains("bench.z_est_mean_err_m"));
    let bad = bin()
        .args([
            "sweep",
            "worlds/bench_table2.toml",
            "--set",
            "duration_s=0.1",
            "--out",
        ])
        .arg(tmp.path().join("s2"))
        .args(["--plot-metric", "no.such_metric", "--plot"])
        .arg(tmp.path().join("x.png"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no.such_metric"));
}

/// The bench starts at 0.1 m with its rotors at the free-air hover speed, twice the thrust asked
/// in ground effect there: its ESCs brake at their current limit for the first few tens of
/// milliseconds (the CSV's flags say when). The currents' panel shades that span, and the
/// estimates are not drawn in it (a rotor at its ESC's limit is not at the steady speed the
/// estimate assumes).
#[test]
fn an_esc_at_its_limit_is_shaded_and_hides_the_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("bench");
    let o = bin()
        .args([
            "run",
            "worlds/bench_hover_pitch.toml",
            "--duration",
            "1",
            "--out",
        ])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(run.join("bench/timeseries.csv")).unwrap();
    let mut rows = table.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "rotor1_current_limited")
        .expect("the ESC flag column");
    let limited = rows.filter(|r| r.split(',').nth(k) == Some("1")).count();
    assert!(limited > 0, "the spin-up holds the ESC at its limit");
    let o = bin().arg("plot").arg(&run).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let figs = run.join("figures/bench");
    let currents = png_text(&figs.join("currents.png"))["Description"].clone();
    let current_panel = currents
        .lines()
        .find(|l| l.starts_with("panel: rotor current [A]"))
        .unwrap_or_else(|| panic!("{currents}"));
    assert!(
        current_panel.contains("shaded: an ESC at its current limit"),
        "{current_panel}"
    );
    let states = png_text(&figs.join("states.png"))["Description"].clone();
    assert!(
        states
            .lines()
            .all(|l| l.contains("shaded: an estimate saturated or an ESC at its limit")),
        "{states}"
    );
}
