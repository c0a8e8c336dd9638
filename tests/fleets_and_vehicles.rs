//! Many vehicles in one world: streams independent per vehicle, contacts as events, a
//! hexarotor against paper 001, the multirotor's metrics, worlds built in code.

mod common;

use dronecoil::config::entry::Grid;
use dronecoil::io::run::{RunOptions, run};
use dronecoil::{Simulation, VehicleSpec, World, WorldSpec};

/// `n` quadrotors hovering 30 m apart at 1 m (noise on), built in code.
fn hover_fleet(n: u32, duration_s: f64) -> World {
    let mut quad = VehicleSpec::new("quad", "models/quadrotor.urdf");
    quad.count = Some(n);
    quad.grid = Some(Grid {
        spacing_m: [30.0, 30.0],
        columns: 3,
    });
    quad.start.position_m = Some([0.0, 0.0, 1.0]);
    quad.sensor.noise_std_a = 0.2;
    quad.estimator.enabled = true;
    let mut spec = WorldSpec::new(duration_s).with_vehicle(quad);
    spec.seed = 5;
    spec.ground.half_extent_m = 100.0;
    World::from_spec(spec, &common::root()).unwrap()
}

#[test]
fn a_vehicle_flies_the_same_whatever_else_is_in_the_world() {
    let mut two = Simulation::new(&hover_fleet(2, 20.0)).unwrap();
    let mut three = Simulation::new(&hover_fleet(3, 20.0)).unwrap();
    // A disturbance that makes the noise matter: the vehicles climb 0.5 m.
    for sim in [&mut two, &mut three] {
        for (k, name) in ["quad1", "quad2"].iter().enumerate() {
            let p = [30.0 * k as f64, 0.0, 1.5];
            sim.set_multirotor_setpoint(
                name,
                dronecoil::sim::MultirotorSetpoint {
                    position_m: p,
                    yaw_rad: 0.0,
                },
            )
            .unwrap();
        }
    }
    let mut worst: f64 = 0.0;
    // Looked up once in each world (the third vehicle may come first in its order).
    let ids: Vec<_> = ["quad1", "quad2"]
        .iter()
        .map(|name| (common::id(&two, name), common::id(&three, name)))
        .collect();
    while two.time_s() < 20.0 {
        two.step().unwrap();
        three.step().unwrap();
        for &(in_two, in_three) in &ids {
            let (a, b) = (
                common::multirotor_by_id(&two, in_two),
                common::multirotor_by_id(&three, in_three),
            );
            for k in 0..3 {
                worst = worst.max((a.truth.position_m[k] - b.truth.position_m[k]).abs());
            }
        }
    }
    assert!(worst < 1e-3, "positions differ by {worst} m");
    for name in ["quad1", "quad2"] {
        let (a, b) = (
            common::multirotor(&two, name),
            common::multirotor(&three, name),
        );
        // The measured currents differ from the truth (noise on)…
        assert!(a.rotors[0].current_meas_a != a.rotors[0].current_a);
        // …and the same noise reaches the same vehicle in both worlds.
        assert_eq!(a.rotors[0].current_meas_a, b.rotors[0].current_meas_a);
        let (ea, eb) = (a.energy.power_draw_w, b.energy.power_draw_w);
        assert!((ea / eb - 1.0).abs() < 1e-6, "{name}: {ea} W vs {eb} W");
    }
    // quad1 and quad2 have streams of their own.
    let (q1, q2) = (
        common::multirotor(&two, "quad1"),
        common::multirotor(&two, "quad2"),
    );
    assert_ne!(q1.rotors[0].current_meas_a, q2.rotors[0].current_meas_a);
}

#[test]
fn two_quadrotors_flown_into_each_other_make_one_contact_event() {
    let mut spec = WorldSpec::new(6.0);
    for (name, x, to) in [("left", -1.0, 1.0), ("right", 1.0, -1.0)] {
        let mut q = VehicleSpec::new(name, "models/quadrotor.urdf");
        q.start.position_m = Some([x, 0.0, 1.0]);
        q.trajectory = Some(dronecoil::control::trajectory::TrajectorySpec {
            waypoints: vec![
                dronecoil::control::trajectory::Waypoint {
                    position_m: [x, 0.0, 1.0],
                    speed_m_s: 1.0,
                    hold_s: 0.0,
                },
                dronecoil::control::trajectory::Waypoint {
                    position_m: [to, 0.0, 1.0],
                    speed_m_s: 1.5,
                    hold_s: 5.0,
                },
            ],
            laps: 1,
            start_hold_s: 0.5,
        });
        spec = spec.with_vehicle(q);
    }
    let world = World::from_spec(spec, &common::root()).unwrap();
    let out = run(&world, &RunOptions::default()).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    assert!(out.metrics.completed && !out.metrics.nonfinite_seen);
    let between: Vec<_> = out
        .metrics
        .collisions
        .iter()
        .filter(|c| c.a != "ground" && c.b != "ground")
        .collect();
    assert_eq!(between.len(), 1, "{:?}", out.metrics.collisions);
    let c = between[0];
    let names = [c.a.as_str(), c.b.as_str()];
    assert!(names.contains(&"left") && names.contains(&"right"), "{c:?}");
    // They meet near the middle of the legs, after the start hold.
    assert!(c.t_s > 0.5 && c.t_s < 3.0, "{c:?}");
    assert!(c.impulse_n_s > 0.0 && c.max_force_n > 0.0, "{c:?}");
}

#[test]
fn the_hexarotor_hovers_on_paper_001s_predicted_power() {
    let world = common::load("hex_hover.toml", &[("duration_s", "12.0")]);
    assert_eq!(world.vehicles[0].model.rotors.len(), 6);
    let mut sim = Simulation::new(&world).unwrap();
    let hex = common::id(&sim, "hex");
    let (mut sum, mut n) = (0.0, 0);
    while sim.time_s() < 12.0 {
        sim.step().unwrap();
        if sim.time_s() > 6.0 {
            let s = common::multirotor_by_id(&sim, hex);
            assert!(s.rotors.iter().all(|r| r.ge_factor < 1.0001));
            sum += s.energy.power_draw_w;
            n += 1;
        }
    }
    let simulated = sum / n as f64;
    let v = dronecoil::power::vehicle_file::SizingVehicle::load(&common::path(
        "models/vehicles/mr8_dji_f550.toml",
    ))
    .unwrap();
    let predicted = dronecoil::power::sizing::report(&v).hover.battery_power_w;
    assert!(
        (simulated / predicted - 1.0).abs() < 0.05,
        "simulated {simulated:.1} W, paper 001 predicts {predicted:.1} W"
    );
}

#[test]
fn multirotor_metrics_score_the_noisy_estimate_and_carry_no_bench_key() {
    let world = common::load("hex_hover.toml", &[]);
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out_dir: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let out = run(&world, &opts).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    let m = common::multirotor_metrics(&out, "hex");
    assert!(m.ge_samples > 10_000);
    let (z, roll, pitch) = (
        m.z_est_rmsd_m.unwrap(),
        m.roll_est_rmsd_rad.unwrap(),
        m.pitch_est_rmsd_rad.unwrap(),
    );
    // Noise on: errors present and non-zero, and small (the paper's bounds: 3 mm, 0.04 rad).
    assert!(z > 0.0 && z < 3e-3, "z {z}");
    assert!(roll > 1e-5 && roll < 0.04, "roll {roll}");
    assert!(pitch > 1e-5 && pitch < 0.04, "pitch {pitch}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("hex/metrics.json")).unwrap(),
    )
    .unwrap();
    for k in [
        "position_track_rmse_m",
        "z_track_rmse_m",
        "z_est_rmsd_m",
        "roll_est_rmsd_rad",
        "pitch_est_rmsd_rad",
        "k_mean",
        "energy_received_total_j",
        "laps",
        "endurance_with_charging_min",
        "endurance_without_charging_min",
    ] {
        assert!(json.get(k).is_some(), "hex/metrics.json lacks {k}");
    }
    for k in [
        "pitch_track_rmse_rad",
        "pitch_track_max_abs_err_rad",
        "z_obs_m",
        "rotor1_current_mean_a",
    ] {
        assert!(
            json.get(k).is_none(),
            "hex/metrics.json has the bench's {k}"
        );
    }
    // Six rotors in the CSV, and a consistent first row: thrust and factor at t = 0.
    let csv = std::fs::read_to_string(dir.path().join("hex/timeseries.csv")).unwrap();
    assert!(
        !csv.to_lowercase().contains("nan") && !csv.contains("inf"),
        "a non-finite value in the CSV"
    );
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"rotor6_current_meas_a") && !header.contains(&"rotor7_height_m"));
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let at = |c: &str| first[header.iter().position(|h| *h == c).unwrap()];
    assert!((at("rotor1_thrust_n") - 2.7325 * 9.81 / 6.0).abs() < 0.01);
    assert_eq!(at("rotor1_ge_factor"), 1.0);
    // At t = 0 the pack delivers the hover draw at its nominal 14.8 V.
    assert!((at("battery_current_a") / (at("p_draw_w") / 14.8) - 1.0).abs() < 1e-5);
}

#[test]
fn landing_on_a_pad_is_a_contact_not_a_divergence() {
    let world = common::load("quad_hover_pad.toml", &[("duration_s", "12.0")]);
    let mut sim = Simulation::new(&world).unwrap();
    while sim.time_s() < 2.0 {
        sim.step().unwrap();
    }
    // Down onto the pad's slab (top at 0.03 m): the setpoint is below the surface.
    sim.set_multirotor_setpoint(
        "quad",
        dronecoil::sim::MultirotorSetpoint {
            position_m: [0.0, 0.0, 0.0],
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    while sim.time_s() < 12.0 {
        sim.step().unwrap();
    }
    let s = common::multirotor(&sim, "quad");
    // It rests on the slab: the collision box's bottom (1.5 cm under the origin) on its top.
    assert!(
        (s.truth.position_m[2] - 0.045).abs() < 0.01,
        "resting at z = {}",
        s.truth.position_m[2]
    );
    let c = sim.contacts();
    assert!(
        c.iter()
            .any(|c| (c.a == "quad" || c.b == "quad") && (c.a == "pad_slab" || c.b == "pad_slab")),
        "{c:?}"
    );
    assert!(c.iter().all(|c| c.impulse_n_s.is_finite()));
}

#[test]
fn two_threads_and_three_fly_the_fleet_exactly_as_one() {
    let world = hover_fleet(16, 1.0);
    let mut sims: Vec<Simulation> = [1, 2, 3]
        .iter()
        .map(|&t| {
            let mut s = Simulation::new(&world).unwrap();
            s.set_threads(t).unwrap();
            s
        })
        .collect();
    for _ in 0..500 {
        for s in &mut sims {
            s.step().unwrap();
        }
    }
    for k in 1..=16 {
        let name = format!("quad{k}");
        let a = common::multirotor(&sims[0], &name);
        for s in &sims[1..] {
            assert_eq!(a, common::multirotor(s, &name), "{name}");
        }
    }
}

#[test]
fn a_vehicle_is_commanded_by_its_handle_exactly_as_by_its_name() {
    let world = hover_fleet(2, 1.0);
    let (mut by_name, mut by_id) = (
        Simulation::new(&world).unwrap(),
        Simulation::new(&world).unwrap(),
    );
    let quad2 = by_id.vehicle_id("quad2").unwrap();
    assert_eq!(quad2.index(), 1);
    assert_eq!(by_id.vehicle_ids().collect::<Vec<_>>()[1], quad2);
    assert_eq!(by_id.vehicle_by_id(quad2).unwrap().name(), "quad2");
    let omega = [420.0, 400.0, 420.0, 400.0];
    for _ in 0..200 {
        by_name.command_rotor_speeds("quad2", &omega).unwrap();
        by_id.command_rotor_speeds(quad2, &omega).unwrap();
        by_name.step().unwrap();
        by_id.step().unwrap();
    }
    assert_eq!(
        common::multirotor(&by_name, "quad2"),
        common::multirotor_by_id(&by_id, quad2)
    );
    // A typo is refused with the known names and the closest one.
    let e = by_id.vehicle_id("qaud2").unwrap_err().to_string();
    assert!(
        e.contains("known: quad1, quad2") && e.contains("did you mean `quad2`?"),
        "{e}"
    );
    // A handle of a larger world names no vehicle of a smaller one.
    let one = Simulation::new(&hover_fleet(1, 1.0)).unwrap();
    assert!(one.vehicle_by_id(quad2).is_none());
    let mut one = one;
    let e = one.command_rotor_speeds(quad2, &omega).unwrap_err();
    assert!(e.to_string().contains("no vehicle at index 1 of 1"), "{e}");
}

#[test]
fn a_negative_or_non_finite_rotor_command_is_refused_naming_the_vehicle_and_rotor() {
    let mut sim = Simulation::new(&hover_fleet(1, 1.0)).unwrap();
    let quad = sim.vehicle_id("quad1").unwrap();
    for (omega, what) in [
        (
            [420.0, -400.0, 420.0, 400.0],
            "rotor 2 speed -400 rad/s is negative",
        ),
        (
            [420.0, 400.0, f64::NAN, 400.0],
            "rotor 3 speed is not finite",
        ),
    ] {
        let e = sim
            .command_rotor_speeds(quad, &omega)
            .unwrap_err()
            .to_string();
        assert!(e.contains("quad1") && e.contains(what), "{e}");
        sim.step().unwrap();
        let bad = omega.iter().position(|w| w.is_nan() || *w < 0.0).unwrap();
        let cmd = sim.vehicle_by_id(quad).unwrap().rotors()[bad].command;
        assert_eq!(cmd.omega_ref_rad_s, 0.0, "the refused rotor is set to 0");
    }
    let e = sim
        .command_rotor_thrusts(quad, &[3.0, 3.0, -1.0, 3.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("quad1") && e.contains("≥ 0"), "{e}");
}
