//! Rotor heights come from rays against the world: a 5 cm pad under rotor 2 lowers rotor 2's
//! ray height by 5 cm and leaves rotor 1's as it was.

mod common;

use dronecoil::sim::Simulation;

#[test]
fn pad_under_one_rotor_changes_that_rotor_alone() {
    let with_pad = common::load(
        "bench_pad_offset.toml",
        &[("vehicle.bench.start.z_m", "0.3")],
    );
    let without = common::load(
        "bench_pad_offset.toml",
        &[("vehicle.bench.start.z_m", "0.3"), ("static_box", "[]")],
    );
    assert_eq!(with_pad.spec.static_boxes[0].size_m[2], 0.05);
    let mut a = Simulation::new(&with_pad).unwrap();
    let mut b = Simulation::new(&without).unwrap();
    for sim in [&mut a, &mut b] {
        sim.prescribe_thrusts("bench", Some(&[7.0 * 9.81 / 2.0; 2]))
            .unwrap();
    }
    for _ in 0..3 {
        let (sa, sb) = (common::bench(&a), common::bench(&b));
        let d2 = sb.rotors[1].height_m - sa.rotors[1].height_m;
        let d1 = sb.rotors[0].height_m - sa.rotors[0].height_m;
        assert!((d2 - 0.05).abs() < 1e-3, "rotor 2 changed by {d2}");
        assert!(d1.abs() < 1e-6, "rotor 1 changed by {d1}");
        assert!((sa.rotors[0].height_m - 0.3).abs() < 1e-3);
        // The midpoint is over the floor: z is unchanged.
        assert!((sa.truth.z_m - sb.truth.z_m).abs() < 1e-6);
        a.step().unwrap();
        b.step().unwrap();
    }
}

#[test]
fn pad_world_hovers_level_with_unequal_ground_effect() {
    let world = common::load("bench_pad_offset.toml", &[("duration_s", "12.0")]);
    let out = dronecoil::io::run::run(&world, &Default::default()).unwrap();
    assert!(out.error.is_none());
    let m = common::bench_metrics(&out);
    assert!(m.z_track_max_abs_err_m.unwrap() < 2e-3);
    assert!(m.pitch_track_max_abs_err_rad.unwrap() < 2e-3);
    // Rotor 2 over the pad is 5 cm closer to a surface: more ground effect, less current.
    let i1 = m.rotor_current_means["rotor1_current_mean_a"][0].unwrap();
    let i2 = m.rotor_current_means["rotor2_current_mean_a"][0].unwrap();
    assert!(
        i2 < i1,
        "rotor 2 ({i2} A) should draw less than rotor 1 ({i1} A)"
    );
}
