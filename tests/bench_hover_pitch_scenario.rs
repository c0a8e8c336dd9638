//! Paper 000's Fig. 7 scenario: hover at 0.3 m in ground effect, pitch to 0.05 rad and back.
//! In the steady windows z stays within ±2 mm of 0.3 m and pitch within ±2 mrad of its
//! reference; the outputs hold every metric key and no NaN.

mod common;

use dronecoil::io::run::{RunOptions, run};

#[test]
fn hover_and_pitch_hold_their_references_and_write_every_output() {
    let world = common::load("bench_hover_pitch.toml", &[]);
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let out = run(&world, &opts).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    let m = common::bench_metrics(&out);
    assert!(m.steady_samples > 20_000);
    let z_err = m.z_track_max_abs_err_m.unwrap();
    let p_err = m.pitch_track_max_abs_err_rad.unwrap();
    assert!(z_err < 2e-3, "z error {z_err} m");
    assert!(p_err < 2e-3, "pitch error {p_err} rad");
    assert!(!m.nonfinite_seen);

    let read = |rel: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(rel)).unwrap()).unwrap()
    };
    let world_json = read("metrics.json");
    for key in [
        "steps",
        "dt_s",
        "sim_time_s",
        "wall_time_s",
        "steps_per_second",
        "vehicle_steps_per_second",
        "vehicles",
        "collisions",
    ] {
        assert!(!world_json[key].is_null(), "metrics.json lacks {key}");
    }
    assert_eq!(world_json["steps"], 40_000);
    assert_eq!(world_json["vehicles"], serde_json::json!(["bench"]));
    let json = read("bench/metrics.json");
    for key in [
        "z_final_m",
        "z_track_rmse_m",
        "pitch_track_rmse_rad",
        "rotor1_current_mean_a",
        "rotor2_current_mean_a",
    ] {
        let v = &json[key];
        assert!(!v.is_null(), "metrics.json lacks {key}");
    }
    assert_eq!(json["rotor1_current_mean_a"].as_array().unwrap().len(), 3);
    assert!((json["z_final_m"].as_f64().unwrap() - 0.3).abs() < 2e-3);

    let csv = std::fs::read_to_string(dir.path().join("bench/timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t_s",
        "z_m",
        "z_ref_m",
        "pitch_rad",
        "pitch_ref_rad",
        "rotor1_height_m",
        "rotor1_omega_rad_s",
        "rotor1_thrust_n",
        "rotor1_ge_factor",
        "rotor1_current_a",
        "rotor1_current_meas_a",
        "rotor2_current_meas_a",
    ] {
        assert!(header.contains(&col), "timeseries.csv lacks {col}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4001, "one row every 10 steps, t = 0 included");
    for row in &rows {
        assert_eq!(row.split(',').count(), header.len());
        assert!(!row.contains("NaN") && !row.contains("inf"), "{row}");
    }
    // Pitch reaches its 0.05 rad reference in the middle window.
    let pitch_col = header.iter().position(|c| *c == "pitch_rad").unwrap();
    let t_col = header.iter().position(|c| *c == "t_s").unwrap();
    let at_25: Vec<f64> = rows
        .iter()
        .map(|r| r.split(',').collect::<Vec<_>>())
        .filter(|c| (c[t_col].parse::<f64>().unwrap() - 25.0).abs() < 1e-6)
        .map(|c| c[pitch_col].parse().unwrap())
        .collect();
    assert!((at_25[0] - 0.05).abs() < 2e-3);
}
