//! Ground effect seen through the motor model: hovering at a fixed thrust (each rotor carries
//! m·g/2 in steady level hover), the steady current of each rotor divided by its out-of-ground-
//! effect current I∞ = C_Q/(K_τ·C_F)·F (eq. 10) must match 1/(1 + Ca·e^(−Cb·z/R)) (eq. 14), with
//! D_ω and T_C set to zero so that eq. (7) is exact.

mod common;

use dronecoil::sim::Simulation;

#[test]
fn steady_current_ratio_matches_eq14_at_three_heights() {
    for z in [0.1, 0.3, 0.5] {
        let zs = z.to_string();
        let mut world = common::load(
            "bench_hover_pitch.toml",
            &[
                ("vehicle.bench.start.z_m", zs.as_str()),
                (
                    "vehicle.bench.reference.z",
                    &format!("[{{ t_s = 0.0, value = {z} }}]"),
                ),
                ("vehicle.bench.reference.pitch", "[]"),
            ],
        );
        let model = std::sync::Arc::make_mut(&mut world.vehicles[0].model);
        for r in &mut model.rotors {
            r.motor.viscous_nm_s_rad = 0.0;
            r.motor.coulomb_nm = 0.0;
        }
        let mut sim = Simulation::new(&world).unwrap();
        let bench = common::id(&sim, "bench");
        let (mut sums, mut count) = ([0.0f64; 2], 0usize);
        let mut heights = [0.0f64; 2];
        while sim.time_s() < 8.0 {
            sim.step().unwrap();
            if sim.time_s() > 6.0 {
                for i in 0..2 {
                    let s = common::bench_by_id(&sim, bench);
                    sums[i] += s.rotors[i].current_a;
                    heights[i] += s.rotors[i].height_m;
                }
                count += 1;
            }
        }
        let weight = 7.0 * 9.81;
        for (i, r) in world.vehicles[0].model.rotors.iter().enumerate() {
            let i_mean = sums[i] / count as f64;
            let h = heights[i] / count as f64;
            let i_inf = r.propeller.c_q / (r.motor.k_tau_nm_a * r.propeller.c_f) * weight / 2.0;
            let dronecoil::aero::GroundEffect::He { ca, cb } = r.ground_effect else {
                panic!("model uses He's model")
            };
            let expect = 1.0 / (1.0 + ca * (-cb * h / r.propeller.radius_m).exp());
            let got = i_mean / i_inf;
            assert!(
                (h - z).abs() < 2e-3,
                "rotor {} hovers at {h}, not {z}",
                i + 1
            );
            assert!(
                (got / expect - 1.0).abs() < 0.01,
                "z = {z}, rotor {}: I/I∞ = {got:.5}, eq. (14) gives {expect:.5}",
                i + 1
            );
        }
    }
}
