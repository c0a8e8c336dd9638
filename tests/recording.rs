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
        ] {
            assert_eq!(counts.get(&e).copied(), Some(logged), "{e}: {counts:?}");
        }
    }
    assert!(!counts.contains_key("/world/quad4/base"));
}

#[test]
fn the_recording_carries_a_blueprint_with_a_3d_view_and_grouped_series_per_vehicle() {
    let dir = tempfile::tempdir().unwrap();
    let count_views = |world: &str, overrides: &[(&str, &str)]| {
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
        let ids: std::collections::BTreeSet<&str> = bp
            .iter()
            .filter_map(|e| e.strip_prefix("/view/"))
            .map(|rest| rest.split('/').next().unwrap_or(rest))
            .collect();
        ids.len()
    };
    // A bench: the 3D view, height and attitude, four rotor plots.
    assert_eq!(
        count_views("bench_pad_offset.toml", &[("duration_s", "0.05")]),
        1 + 2 + 4
    );
    // A quadrotor with battery and link: plus power, battery, position error and three link plots.
    assert_eq!(
        count_views("quad_hover_pad.toml", &[("duration_s", "0.05")]),
        1 + 2 + 4 + 6
    );
    // A fleet of three: an overview (every height, the contacts) and a tab each.
    let fleet = count_views(
        "quad_hover_pad.toml",
        &[
            ("duration_s", "0.05"),
            ("vehicle.quad.count", "3"),
            ("coil.table.enabled", "false"),
        ],
    );
    assert_eq!(fleet, 1 + 2 + 3 * (2 + 4 + 6));
}
