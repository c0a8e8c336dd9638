//! A recording made in a test holds the expected entities and one sample per logged step,
//! checked by decoding it with rerun's own decoder.
#![cfg(feature = "rerun")]

mod common;

use dronecoil::io::run::{RunOptions, run};

#[test]
fn recording_holds_scene_and_one_sample_per_logged_step() {
    let world = common::load(
        "bench_pad_offset.toml",
        &[("duration_s", "1.0"), ("output.record_decimation", "20")],
    );
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("bench.rrd");
    let opts = RunOptions {
        record: Some(rrd.clone()),
        ..Default::default()
    };
    let out = run(&world, &opts).unwrap();
    assert!(out.error.is_none());
    let counts = dronecoil::io::record::entity_row_counts(&rrd).unwrap();
    // 1000 steps, logged every 20 plus t = 0.
    let logged = 1000 / 20 + 1;
    for e in [
        "/signals/bench/z_m",
        "/signals/bench/pitch_rad",
        "/signals/bench/current_a",
        "/signals/bench/thrust_n",
        "/signals/bench/ge_factor",
        "/signals/bench/rotor_height_m",
        "/signals/bench/omega_rad_s",
        "/world/bench/beam",
        "/world/bench/thrust/rotor1",
        "/world/bench/thrust/rotor2",
    ] {
        assert_eq!(counts.get(e).copied(), Some(logged), "{e}: {counts:?}");
    }
    for e in [
        "/world",
        "/world/ground",
        "/world/static/raised_pad",
        "/world/bench/beam/visual0",
        "/world/bench/beam/visual1",
    ] {
        assert!(
            counts.contains_key(e),
            "static entity {e} missing: {counts:?}"
        );
    }
}

#[test]
fn recording_of_a_charging_world_holds_the_coils_and_the_link_signals() {
    let world = common::load(
        "bench_ipt.toml",
        &[("duration_s", "0.5"), ("coil.table.enabled", "false")],
    );
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("ipt.rrd");
    let opts = RunOptions {
        record: Some(rrd.clone()),
        ..Default::default()
    };
    run(&world, &opts).unwrap();
    let counts = dronecoil::io::record::entity_row_counts(&rrd).unwrap();
    let logged = 500 / 20 + 1;
    for e in [
        "/signals/bench/coupling_k",
        "/signals/bench/efficiency",
        "/signals/bench/power_w",
    ] {
        assert_eq!(counts.get(e).copied(), Some(logged), "{e}: {counts:?}");
    }
    for e in ["/world/coils/pad", "/world/bench/beam/receiver_coil"] {
        assert!(counts.contains_key(e), "{e} missing: {counts:?}");
    }
}

#[test]
fn recording_of_a_fleet_has_each_vehicle_under_its_name() {
    let world = common::load(
        "swarm_hover.toml",
        &[
            ("duration_s", "0.2"),
            ("vehicle.quad.count", "3"),
            ("output.record_decimation", "20"),
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("fleet.rrd");
    let opts = RunOptions {
        record: Some(rrd.clone()),
        ..Default::default()
    };
    run(&world, &opts).unwrap();
    let counts = dronecoil::io::record::entity_row_counts(&rrd).unwrap();
    let logged = 200 / 20 + 1;
    for q in ["quad1", "quad2", "quad3"] {
        for e in [
            format!("/world/{q}/base"),
            format!("/world/{q}/thrust/rotor4"),
            format!("/signals/{q}/z_m"),
            format!("/signals/{q}/roll_rad"),
            // The fleet overview's line of each vehicle.
            format!("/fleet/{q}/z_m"),
        ] {
            assert_eq!(counts.get(&e).copied(), Some(logged), "{e}: {counts:?}");
        }
    }
    assert!(!counts.contains_key("/world/quad4/base"));
    // A single vehicle has no overview lines.
    let single = common::load(
        "swarm_hover.toml",
        &[("duration_s", "0.02"), ("vehicle.quad.count", "1")],
    );
    let rrd1 = dir.path().join("one.rrd");
    let opts = RunOptions {
        record: Some(rrd1.clone()),
        ..Default::default()
    };
    run(&single, &opts).unwrap();
    let counts = dronecoil::io::record::entity_row_counts(&rrd1).unwrap();
    assert!(
        counts.keys().all(|k| !k.starts_with("/fleet/")),
        "{counts:?}"
    );
}

#[test]
fn the_recording_carries_a_blueprint_with_a_3d_view_and_grouped_series_per_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let views = |world: &str, overrides: &[(&str, &str)]| {
        let world = common::load(world, overrides);
        let rrd = dir.path().join("bp.rrd");
        let opts = RunOptions {
            record: Some(rrd.clone()),
            ..Default::default()
        };
        assert!(run(&world, &opts).unwrap().error.is_none());
        let bp = dronecoil::io::record::blueprint_entities(&rrd).unwrap();
        assert!(bp.iter().any(|e| e.contains("viewport")), "{bp:?}");
        // The recording's own entities are not in the blueprint, and vice versa.
        let data = dronecoil::io::record::entity_row_counts(&rrd).unwrap();
        assert!(
            data.keys()
                .all(|k| !k.contains("viewport") && !k.contains("/view/"))
        );
        // One view is `/view/<id>` and entities below it (its contents, its properties).
        let ids: std::collections::BTreeSet<String> = bp
            .iter()
            .filter_map(|e| e.strip_prefix("/view/"))
            .map(|rest| rest.split('/').next().unwrap_or(rest).to_string())
            .collect();
        let names = dronecoil::io::record::blueprint_view_names(&rrd).unwrap();
        (ids.len(), names)
    };
    let has = |names: &std::collections::BTreeSet<String>, want: &[&str]| {
        for w in want {
            assert!(names.contains(*w), "no view named {w:?} in {names:?}");
        }
    };
    // A bench: the 3D view and its legend, height and attitude, four rotor plots.
    let (n, names) = views("bench_pad_offset.toml", &[("duration_s", "0.05")]);
    assert_eq!(n, 2 + 2 + 4);
    has(
        &names,
        &[
            "world",
            "legend",
            "height z [m]",
            "attitude [rad]",
            "rotor current [A]",
            "rotor thrust [N]",
            "ground-effect factor",
            "rotor height [m]",
        ],
    );
    // A quadrotor with battery and a regulated link: plus power, state of charge, battery
    // current, position error, the wind, three link plots and three of the charger.
    let (n, names) = views("quad_hover_pad.toml", &[("duration_s", "0.05")]);
    assert_eq!(n, 2 + 2 + 4 + 8 + 3);
    has(
        &names,
        &[
            "power drawn [W]",
            "state of charge",
            "battery current [A]",
            "position error [m]",
            "wind at the vehicle [m/s]",
            "coupling k",
            "link efficiency",
            "link power [W]",
            "charger currents [A]",
            "charger voltages [V]",
            "pad state, charger mode",
        ],
    );
    // With navigation sensors: the height from the truth, the filter and the sensors too.
    let (n_nav, names) = views("quad_patrol_wind.toml", &[("duration_s", "0.05")]);
    assert_eq!(n_nav, n + 1);
    has(&names, &["height: truth, filter, sensors [m]"]);
    // A fleet of three: an overview (every height, every state of charge, the contacts) and a
    // tab each.
    let (n, names) = views(
        "quad_hover_pad.toml",
        &[
            ("duration_s", "0.05"),
            ("vehicle.quad.count", "3"),
            ("coil.table.enabled", "false"),
        ],
    );
    assert_eq!(n, 2 + 3 + 3 * (2 + 4 + 8 + 3));
    has(
        &names,
        &[
            "every vehicle's height z [m]",
            "every vehicle's state of charge",
            "contacts",
        ],
    );
}

#[test]
fn the_recording_draws_windings_meshes_trails_and_a_coupling_map_per_pad() {
    use dronecoil::io::record::{COUPLING_MAP_POINTS, component_instance_counts};
    let world = common::load(
        "quad_patrol.toml",
        &[
            ("duration_s", "8.0"),
            ("output.record_decimation", "20"),
            ("coil.table.enabled", "false"),
        ],
    );
    let pads = world.spec.coil.as_ref().unwrap().transmitter.len();
    assert!(pads >= 2);
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("patrol.rrd");
    let opts = RunOptions {
        record: Some(rrd.clone()),
        ..Default::default()
    };
    assert!(run(&world, &opts).unwrap().error.is_none());
    let c = component_instance_counts(&rrd).unwrap();
    let get = |e: &str, comp: &str| c.get(e).and_then(|m| m.get(comp)).copied();
    // Each pad: its windings (one closed strip per turn) and its coupling map, a grid of
    // COUPLING_MAP_POINTS² coloured vertices in two triangles per cell.
    let turns = |file: &str| {
        let coil = dronecoil::wpt::coil::Coil::load(&common::root().join(file)).unwrap();
        coil.turns.len()
    };
    let n = COUPLING_MAP_POINTS;
    for pad in &world.spec.coil.as_ref().unwrap().transmitter {
        let w = format!("/world/coils/{}", pad.name);
        assert_eq!(
            get(&w, "LineStrips3D:strips"),
            Some(turns("models/coils/paper_tx.toml")),
            "{w}"
        );
        let m = format!("{w}/coupling_map");
        assert_eq!(get(&m, "Mesh3D:vertex_positions"), Some(n * n), "{m}");
        assert_eq!(get(&m, "Mesh3D:vertex_colors"), Some(n * n), "{m}");
        assert_eq!(
            get(&m, "Mesh3D:triangle_indices"),
            Some(2 * (n - 1) * (n - 1)),
            "{m}"
        );
    }
    // The receiver's windings ride on the body.
    assert_eq!(
        get("/world/quad/base/receiver_coil", "LineStrips3D:strips"),
        Some(turns("models/coils/paper_rx.toml"))
    );
    // Four propeller meshes (one per rotor, lumped into the body).
    let meshes = c
        .iter()
        .filter(|(e, m)| e.starts_with("/world/quad/base/visual") && m.contains_key("Asset3D:blob"))
        .count();
    assert_eq!(meshes, 4);
    // The trail: one strip per logged step (8 s every 20 ms, and t = 0).
    let logged = 8000 / 20 + 1;
    assert_eq!(
        get("/world/quad/trail", "LineStrips3D:strips"),
        Some(logged)
    );
    let rows = dronecoil::io::record::entity_row_counts(&rrd).unwrap();
    assert_eq!(rows.get("/world/quad/trail").copied(), Some(logged));
    // The legend says what the colours mean.
    assert_eq!(get("/legend", "TextDocument:text"), Some(1));
}
