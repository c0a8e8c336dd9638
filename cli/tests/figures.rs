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
    let (w, h) = png_size(&figs.join("states.png").with_file_name("quad1/states.png"));
    // A multirotor's states: the table's height-above-the-surface, current-based tilt and
    // attitude panels.
    assert_eq!((w, h), (1200, 960), "three panels");
    assert!(drawn(&figs.join("fleet.png")) && drawn(&figs.join("fleet_tracks.png")));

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
