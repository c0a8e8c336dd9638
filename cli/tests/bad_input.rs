//! Bad input gives a clear error naming the file and line (or field), a non-zero exit, and
//! never a panic; a diverging run stops, names time, body and quantity, and keeps its outputs.

#[path = "../../tests/common.rs"]
mod common;

use std::path::Path;
use std::process::Command;

fn dronecoil(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.success(), stderr)
}

fn write_world(dir: &Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_string_lossy().to_string()
}

const GOOD: &str = "duration_s = 0.1\n[[vehicle]]\nname = \"bench\"\nmodel = \"models/bench_2dof.urdf\"\n[vehicle.reference]\nz = [{ t_s = 0.0, value = 0.3 }]\n";

#[test]
fn malformed_world_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let w = write_world(
        dir.path(),
        "bad.toml",
        "model = \"models/bench_2dof.urdf\"\nduration_s = 1.0\ndt_s = = 0.001\n",
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok);
    assert!(err.contains("bad.toml:3:"), "{err}");
}

#[test]
fn unknown_field_and_nonphysical_values_are_named() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let w = write_world(
        dir.path(),
        "typo.toml",
        &format!("{GOOD}[vehicle.control]\nrate_hzz = 100\n"),
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok);
    assert!(
        err.contains("typo.toml:8:") && err.contains("rate_hzz"),
        "{err}"
    );

    let w = write_world(dir.path(), "dt.toml", &format!("dt_s = 0.02\n{GOOD}"));
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok);
    assert!(err.contains("dt.toml:1") && err.contains("dt_s"), "{err}");

    let w = write_world(dir.path(), "neg.toml", &format!("dt_s = -0.001\n{GOOD}"));
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("dt_s"), "{err}");

    let w = write_world(
        dir.path(),
        "nan.toml",
        &format!("gravity_m_s2 = nan\n{GOOD}"),
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("gravity_m_s2"), "{err}");

    let w = write_world(
        dir.path(),
        "rotor.toml",
        &format!("{GOOD}[vehicle.aero.ground_effect.rotor9]\nmodel = \"none\"\n"),
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("rotor9"), "{err}");
}

#[test]
fn malformed_urdf_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let urdf = dir.path().join("models/bench_2dof.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    // Break the closing tag of the carriage link's <inertial>.
    let line = text
        .lines()
        .position(|l| l.contains("<mass value=\"2.0\"/>"))
        .unwrap()
        + 1;
    let broken = text.replacen("<mass value=\"2.0\"/>", "<mass value=\"2.0\">", 1);
    std::fs::write(&urdf, broken).unwrap();
    let w = write_world(dir.path(), "w.toml", GOOD);
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok);
    assert!(err.contains("bench_2dof.urdf:"), "{err}");
    let reported: usize = err
        .split("bench_2dof.urdf:")
        .nth(1)
        .and_then(|s| s.split(':').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(
        reported >= line && reported <= line + 3,
        "line {reported}, fault near {line}: {err}"
    );
}

#[test]
fn nonphysical_urdf_and_sidecar_values_are_named() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let urdf = dir.path().join("models/bench_2dof.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    std::fs::write(
        &urdf,
        text.replacen("<mass value=\"3.0\"/>", "<mass value=\"-3.0\"/>", 1),
    )
    .unwrap();
    let w = write_world(dir.path(), "w.toml", GOOD);
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("beam") && err.contains("mass"), "{err}");
    std::fs::write(&urdf, text).unwrap();

    let side = dir.path().join("models/bench_2dof.toml");
    let text = std::fs::read_to_string(&side).unwrap();
    std::fs::write(&side, text.replacen("radius_m = 0.34", "radius_m = 0.0", 1)).unwrap();
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("rotor[0].propeller.radius_m"), "{err}");
    std::fs::write(
        &side,
        text.replacen("link = \"rotor2\"", "link = \"rotor7\"", 1),
    )
    .unwrap();
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok && err.contains("unknown link `rotor7`"), "{err}");
}

#[test]
fn missing_file_is_named() {
    let (ok, err) = dronecoil(&["check", "no/such/world.toml"]);
    assert!(!ok && err.contains("no/such/world.toml"), "{err}");
}

#[test]
fn diverging_run_stops_and_keeps_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    // A speed limit below hover speed: the first spin-up past it is a divergence.
    let side = dir.path().join("models/bench_2dof.toml");
    let text = std::fs::read_to_string(&side).unwrap();
    std::fs::write(
        &side,
        text.replace("omega_max_rad_s = 1000.0", "omega_max_rad_s = 300.0"),
    )
    .unwrap();
    let w = write_world(
        dir.path(),
        "w.toml",
        "duration_s = 5.0\n[[vehicle]]\nname = \"bench\"\nmodel = \"models/bench_2dof.urdf\"\n[vehicle.start]\nz_m = 0.3\n[vehicle.reference]\nz = [{ t_s = 0.0, value = 0.3 }, { t_s = 0.5, value = 1.4, ramp_s = 0.2 }]\n",
    );
    let out = dir.path().join("out");
    let (ok, err) = dronecoil(&["run", &w, "--out", out.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("diverged at t =") && err.contains("rotor") && err.contains("omega_rad_s"),
        "{err}"
    );
    let csv = std::fs::read_to_string(out.join("bench/timeseries.csv")).unwrap();
    assert!(
        csv.lines().count() > 10,
        "rows written before the divergence are kept"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["completed"], false);
    assert!(metrics["error"].as_str().unwrap().contains("diverged"));
}

#[test]
fn a_world_in_the_old_one_vehicle_form_is_shown_the_new_form() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let w = write_world(
        dir.path(),
        "old.toml",
        "model = \"models/bench_2dof.urdf\"\nduration_s = 0.1\n[reference]\nz = [{ t_s = 0.0, value = 0.3 }]\n",
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(!ok);
    assert!(
        err.contains("old.toml:1")
            && err.contains("old one-vehicle form")
            && err.contains("[[vehicle]]")
            && err.contains("[vehicle.control]"),
        "{err}"
    );
}

#[test]
fn vehicle_names_must_be_unique_and_set_names_known_vehicles() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let quad = "[[vehicle]]\nname = \"quad\"\nmodel = \"models/quadrotor.urdf\"\n[vehicle.start]\nposition_m = [0.0, 0.0, 1.0]\n";
    let quad3 = "[[vehicle]]\nname = \"quad3\"\nmodel = \"models/quadrotor.urdf\"\n[vehicle.start]\nposition_m = [9.0, 0.0, 1.0]\n";
    let w = write_world(
        dir.path(),
        "dup.toml",
        &format!("duration_s = 0.1\n{quad}{quad}"),
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(
        !ok && err.contains("dup.toml:") && err.contains("unique"),
        "{err}"
    );
    // `quad` with count = 3 makes quad1..quad3: the second entry's name collides.
    let w = write_world(
        dir.path(),
        "count.toml",
        &format!(
            "duration_s = 0.1\n{}{quad3}",
            quad.replace("[vehicle.start]", "count = 3\n[vehicle.start]")
        ),
    );
    let (ok, err) = dronecoil(&["check", &w]);
    assert!(
        !ok && err.contains("`quad3`") && err.contains("unique"),
        "{err}"
    );

    let w = write_world(dir.path(), "one.toml", &format!("duration_s = 0.1\n{quad}"));
    let (ok, err) = dronecoil(&["run", &w, "--set", "vehicle.qaud.count=2"]);
    assert!(
        !ok && err.contains("qaud") && err.contains("known: quad"),
        "{err}"
    );
    // An override the world refuses is named as the user gave it, with the closest key or
    // value, never at a line of the file it did not write; `check` takes `--set` too.
    for (set, hint) in [
        (
            "vehicle.quad.control.feedbak=estimate",
            "did you mean `feedback`?",
        ),
        (
            "vehicle.quad.control.feedback=estimat",
            "did you mean `estimate`?",
        ),
    ] {
        let (ok, err) = dronecoil(&["check", &w, "--set", set]);
        assert!(!ok, "{set} accepted");
        assert!(
            err.contains(&format!("one.toml: override `{set}`: ")) && err.contains(hint),
            "{err}"
        );
    }
    let (ok, err) = dronecoil(&["check", &w, "--set", "vehicle.quad.count=2"]);
    assert!(ok, "{err}");
    let out = dir.path().join("out");
    let (ok, err) = dronecoil(&[
        "run",
        &w,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "vehicle.quad.count=3",
        "--set",
        "vehicle.quad.grid={ spacing_m = [30.0, 30.0], columns = 2 }",
    ]);
    assert!(ok, "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(
        m["vehicles"],
        serde_json::json!(["quad1", "quad2", "quad3"])
    );
    let csv = std::fs::read_to_string(out.join("quad3/timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let at = |c: &str| row[header.iter().position(|h| *h == c).unwrap()];
    // quad3 sits in the second row of the grid: offset (0, 30) m.
    assert!((at("x_m") - 0.0).abs() < 1e-6 && (at("y_m") - 30.0).abs() < 1e-6);
}

#[test]
fn an_unknown_vehicle_in_the_library_is_an_error_naming_the_known_ones() {
    let world = common::load("bench_hover_pitch.toml", &[]);
    let mut sim = dronecoil::Simulation::new(&world).unwrap();
    let e = sim
        .command_rotor_speeds("quad", &[100.0, 100.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("quad") && e.contains("known: bench"), "{e}");
    let e = sim
        .command_rotor_speeds("bench", &[100.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 rotors"), "{e}");
}

#[test]
fn nonsense_that_runs_is_warned_with_field_value_and_limit() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    // A pole above the 100 Hz control rate's Nyquist frequency (π·100 rad/s).
    let body = format!("dt_s = 0.01\n{GOOD}[vehicle.control]\npitch_pole_rad_s = 400.0\n");
    let w = write_world(dir.path(), "pole.toml", &body);
    let world = dronecoil::World::load(Path::new(&w)).unwrap();
    let warnings = world.warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let msg = warnings[0].to_string();
    assert!(
        msg.contains(&format!("{w}:9")) && msg.contains("pitch_pole_rad_s") && msg.contains("400"),
        "{msg}"
    );
    assert!((warnings[0].limit - std::f64::consts::PI * 100.0).abs() < 1e-9);
    let (ok, stderr) = dronecoil(&["check", &w]);
    assert!(ok && stderr.contains("warning"), "{stderr}");

    // A physics step coarser than 64 sub-steps of a motor's current time constant.
    let sidecar = dir.path().join("models/bench_2dof.toml");
    let text = std::fs::read_to_string(&sidecar).unwrap();
    std::fs::write(
        &sidecar,
        text.replace("current_tau_s = 0.25e-3", "current_tau_s = 1e-5"),
    )
    .unwrap();
    let w = write_world(dir.path(), "tau.toml", GOOD);
    let warnings = dronecoil::World::load(Path::new(&w)).unwrap().warnings();
    assert_eq!(warnings.len(), 2, "one per rotor: {warnings:?}");
    assert!(
        warnings
            .iter()
            .all(|w| w.field == "dt_s" && (w.limit - 64e-5).abs() < 1e-12)
    );

    // A value from an override: the warning names it, not the file's line, and the limit has
    // its unit.
    let w = common::load(
        "bench_hover_pitch.toml",
        &[("vehicle.bench.control.pitch_pole_rad_s", "4000")],
    );
    let msg = w.warnings()[0].to_string();
    assert!(
        msg.contains("override `vehicle.bench.control.pitch_pole_rad_s=4000`: warning:")
            && msg.contains("(limit 3141.5927 rad/s)")
            && !msg.contains(".toml:3"),
        "{msg}"
    );

    // A multirotor flying beyond the ground's 3 m half-extent: no surface under it.
    let w = common::load(
        "quad_hover_pad.toml",
        &[("vehicle.quad.start.position_m", "[10.0, 0.0, 0.5]")],
    );
    let warnings = w.warnings();
    assert!(
        warnings
            .iter()
            .any(|w| w.field == "vehicle[0].start.position_m" && w.value == 10.0 && w.limit == 3.0),
        "{warnings:?}"
    );

    // A pad inside the ground.
    let mut spec = common::load("bench_ipt.toml", &[]).spec;
    spec.coil.as_mut().unwrap().transmitter[0].center_m[2] = -0.05;
    let pad = dronecoil::World::from_spec(spec, &common::root().join("worlds")).unwrap();
    let warnings = pad.warnings();
    assert!(
        warnings
            .iter()
            .any(|w| w.field == "coil.transmitter[0].center_m" && w.value == -0.05),
        "{warnings:?}"
    );
    // Every shipped world is free of warnings.
    for e in std::fs::read_dir(common::root().join("worlds")).unwrap() {
        let p = e.unwrap().path();
        let w = dronecoil::World::load(&p).unwrap();
        assert!(
            w.warnings().is_empty(),
            "{}: {:?}",
            p.display(),
            w.warnings()
        );
    }
}

#[test]
fn urdf_meshes_must_exist_be_a_known_format_and_have_a_positive_scale() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_models(dir.path());
    let urdf = dir.path().join("models/quadrotor.urdf");
    let text = std::fs::read_to_string(&urdf).unwrap();
    let mesh_line = |t: &str, needle: &str| t.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let load = |t: &str| {
        std::fs::write(&urdf, t).unwrap();
        dronecoil::config::model::Model::load(&urdf).map(|_| ())
    };
    // The shipped model loads with its meshes.
    load(&text).unwrap();
    for (broken, needle, says) in [
        (
            text.replacen("\"meshes/propeller_ccw.stl", "\"meshes/missing.stl", 1),
            "meshes/missing.stl",
            "no such file",
        ),
        (
            text.replacen("\"meshes/propeller_ccw.stl", "\"meshes/propeller.dae", 1),
            "meshes/propeller.dae",
            "mesh format `dae`",
        ),
        (
            text.replacen(
                "\"meshes/propeller_ccw.stl",
                "\"package://quad/meshes/propeller_ccw.stl",
                1,
            ),
            "package://",
            "package:// URIs",
        ),
        (
            text.replacen(
                "scale=\"0.1524 0.1524 0.1524\"",
                "scale=\"0.1524 0 0.1524\"",
                1,
            ),
            "scale=\"0.1524 0 0.1524\"",
            "scale must be finite and > 0",
        ),
    ] {
        let line = mesh_line(&broken, needle);
        let e = match load(&broken) {
            Ok(()) => panic!("{needle}: loaded"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains(&format!("quadrotor.urdf:{line}")) && e.contains(says),
            "line {line}: {e}"
        );
    }
    // A file:// URI and an absolute path are read as paths.
    let abs = dir.path().join("models/meshes/propeller_ccw.stl");
    load(&text.replacen(
        "\"meshes/propeller_ccw.stl",
        &format!("\"file://{}", abs.display()),
        1,
    ))
    .unwrap();
}

#[test]
fn coupling_takes_one_gap_and_refuses_a_reversed_range() {
    let root = common::root();
    let world = root.join("worlds/quad_hover_pad.toml");
    let run = |gap: &str| {
        Command::new(env!("CARGO_BIN_EXE_dronecoil"))
            .current_dir(&root)
            .args(["coupling", "--csv", "--gap", gap])
            .arg(&world)
            .output()
            .unwrap()
    };
    let one = run("0.1");
    assert!(
        one.status.success(),
        "{}",
        String::from_utf8_lossy(&one.stderr)
    );
    let csv = String::from_utf8_lossy(&one.stdout).to_string();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "a header and one row: {csv}");
    let gap: f64 = lines[1].split(',').next().unwrap().parse().unwrap();
    assert_eq!(gap, 0.1, "{csv}");
    let (ok, err) = dronecoil(&["coupling", "--gap", "0.2:0.1:0.01", world.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        err.contains("0.2:0.1:0.01") && err.contains("A ≤ B"),
        "{err}"
    );
}

#[test]
fn a_steady_window_past_the_runs_end_is_warned() {
    // bench_table2's window is [10, 20] s: a 5 s run leaves it empty, a 15 s one cuts it.
    for (duration, value, says) in [("5", 10.0, "stay empty"), ("15", 20.0, "cover [10, 15] s")] {
        let w = common::load("bench_table2.toml", &[("duration_s", duration)]);
        let warnings = w.warnings();
        let warning = warnings
            .iter()
            .find(|w| w.field == "metrics.steady_windows_s[0]")
            .unwrap_or_else(|| panic!("no window warning at {duration} s: {warnings:?}"));
        assert_eq!(warning.value, value);
        assert_eq!(warning.limit, duration.parse::<f64>().unwrap());
        assert!(warning.to_string().contains(says), "{warning}");
        assert!(warning.line.is_some(), "{warning}");
    }
    let world = common::root().join("worlds/bench_table2.toml");
    let (ok, stderr) = dronecoil(&["check", world.to_str().unwrap(), "--set", "duration_s=5"]);
    assert!(ok && stderr.contains("steady_windows_s[0]"), "{stderr}");
    // The run's summary says why its steady figures are empty.
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["run", world.to_str().unwrap(), "--duration", "5", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        stdout.contains("z track RMSE                  —")
            && stdout.contains("no sample fell in the steady windows 10–20 s"),
        "{stdout}"
    );
}

#[test]
fn a_mistaken_argument_is_named_for_what_it_is() {
    let root = common::root();
    let at = |rel: &str| root.join(rel).to_string_lossy().to_string();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().to_string_lossy().to_string();
    // A negative duration reaches the world's check (not clap's "unexpected argument").
    let (ok, e) = dronecoil(&[
        "run",
        &at("worlds/bench_hover_pitch.toml"),
        "--duration",
        "-5",
        "--out",
        &out,
    ]);
    assert!(
        !ok && e.contains("override `duration_s=-5`: must be finite and > 0"),
        "{e}"
    );
    // Shorter than one step: no step would be taken.
    let (ok, e) = dronecoil(&[
        "check",
        &at("worlds/bench_hover_pitch.toml"),
        "--set",
        "duration_s=0.0001",
    ]);
    assert!(!ok && e.contains("shorter than one step"), "{e}");
    // `plot` on a recording, `identify` on a run's folder.
    let rrd = tmp.path().join("x.rrd");
    std::fs::write(&rrd, b"").unwrap();
    let (ok, e) = dronecoil(&["plot", rrd.to_str().unwrap()]);
    assert!(
        !ok && e.contains("not a folder; `plot` takes the folder a run"),
        "{e}"
    );
    let (ok, e) = dronecoil(&["identify", &out]);
    assert!(
        !ok && e.contains("a folder; `identify` takes a vehicle's CSV"),
        "{e}"
    );
    // `coupling`: a misspelt vehicle, a tilt past edge-on.
    let ipt = at("worlds/bench_ipt.toml");
    let (ok, e) = dronecoil(&["coupling", &ipt, "--vehicle", "bnech"]);
    assert!(!ok && e.contains("did you mean `bench`?"), "{e}");
    let (ok, e) = dronecoil(&["coupling", &ipt, "--tilt-rad", "30"]);
    assert!(!ok && e.contains("past edge-on"), "{e}");
    let (ok, _) = dronecoil(&["coupling", &ipt, "--gap", "0.1", "--offset-m", "-0.1"]);
    assert!(ok, "a negative offset is a number");
}

#[test]
fn identify_takes_the_rotor_radius_from_the_runs_model_and_warns_of_a_narrow_span() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("fig7");
    let world = common::root().join("worlds/bench_hover_pitch.toml");
    let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["run", world.to_str().unwrap(), "--duration", "5", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert!(o.status.success());
    let csv = run.join("bench/timeseries.csv");
    let identify = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
            .arg("identify")
            .arg(&csv)
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.success(),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    // models/bench_2dof.toml: R = 0.34 m. The take-off climbs 0.1 → 0.3 m, less than R.
    let (ok, out, err) = identify(&[]);
    assert!(ok && out.contains("(R = 0.34 m"), "{out}{err}");
    assert!(
        err.contains("the heights span") && err.contains("barely separable"),
        "{err}"
    );
    let (ok, _, err) = identify(&["--radius-m", "0.5"]);
    assert!(
        ok && err.contains("--radius-m 0.5 m is not the rotor's 0.34 m"),
        "{err}"
    );
}
